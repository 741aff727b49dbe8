#pragma once
// The input checks the orientation stage's functions share: axes that normalise to a unit vector, orientations
// that are rotations. Each throws std::invalid_argument naming the function, the argument and the sample.
#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <string_view>

#include "imualign/core/series.h"

namespace imualign {

/// An axis must be finite and non-zero with a squared norm that neither overflows (1e200: normalised, the zero
/// vector) nor underflows (1e-200: left as it is, a near-zero "unit" axis): either would silently zero the angle.
inline void require_usable_axis(const Eigen::Vector3d& axis, std::string_view function, std::string_view argument) {
  const double squared = axis.squaredNorm();
  if (!(std::isfinite(squared) && squared > 0.0))
    throw std::invalid_argument(fmt::format("{}: {} must be finite and non-zero with a squared norm that neither "
                                            "overflows nor underflows, got ({:g}, {:g}, {:g})",
                                            function, argument, axis.x(), axis.y(), axis.z()));
}

/// Where valid[k] is set, q[k] must be a unit quaternion (|q|^2 within 2e-6 of 1, as the models require): a NaN
/// one would make every later angle NaN, a scaled one rotates vectors by the wrong length. Samples not valid are
/// not read.
inline void require_unit_orientations(const RotationSeries& q, const ValidMask& valid, std::string_view function,
                                      std::string_view argument) {
  for (std::size_t k = 0; k < q.size() && k < valid.size(); ++k)
    if (valid[k] && !(std::abs(q[k].squaredNorm() - 1.0) <= 2e-6))
      throw std::invalid_argument(fmt::format("{}: {} sample {} (0-based) is marked valid but is not a unit "
                                              "quaternion (w, x, y, z) = ({:g}, {:g}, {:g}, {:g})",
                                              function, argument, k, q[k].w(), q[k].x(), q[k].y(), q[k].z()));
}

}  // namespace imualign
