#include "imualign/io/study/plausibility.h"

#include <cmath>

#include "imualign/core/error.h"

namespace imualign {

void PlausibilityLimits::validate() const {
  for (double v : {gyroscope_rad_s, accelerometer_m_s2, marker_m, specimen_m})
    require(std::isfinite(v) && v > 0.0, "limits: every limit must be a positive number");
  require(std::isfinite(rate_tolerance) && rate_tolerance > 0.0 && rate_tolerance < 0.5,
          "limits: rate_tolerance must be in (0, 0.5)");
}

std::string to_string(OnImplausible v) { return v == OnImplausible::error ? "error" : "gap"; }

}  // namespace imualign
