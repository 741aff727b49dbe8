#include "imualign/pipeline/knee_orientation.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace imualign {

std::string knee_orientation_problem(const std::vector<double>& flexion_deg,
                                     const std::vector<double>& internal_rotation_deg, Side side) {
  if (flexion_deg.size() != internal_rotation_deg.size())
    throw std::invalid_argument(fmt::format("knee_orientation_problem: {} flexion and {} rotation samples",
                                            flexion_deg.size(), internal_rotation_deg.size()));
  if (flexion_deg.size() < kKneeCheckMinFrames) return "";
  const auto quantile = [](std::vector<double> v, double q) {
    const auto at = v.begin() + static_cast<long>(q * static_cast<double>(v.size() - 1));
    std::nth_element(v.begin(), at, v.end());
    return *at;
  };
  const double p5 = quantile(flexion_deg, 0.05), p95 = quantile(flexion_deg, 0.95);
  const double median = quantile(flexion_deg, 0.5), rot = quantile(internal_rotation_deg, 0.5);
  const bool backwards =
      (p95 - p5 >= kKneeCheckMinRange_deg && -p5 > p95) || median < -kKneeCheckMaxHyperextension_deg;
  const bool turned = std::abs(rot) > kKneeCheckMaxRotation_deg;
  if (!backwards && !turned) return "";
  const std::string figures =
      fmt::format("the knee's flexion from the markers (Grood & Suntay, through the specimen's landmarks) runs from "
                  "{:.0f} to {:.0f} deg (5th to 95th percentile) and its axial rotation is {:.0f} deg (median)",
                  p5, p95, rot);
  if (backwards && turned)
    return figures + ": the femur's frame is turned half a turn about its long axis, so flexion runs backwards; "
                     "check that the femur's medial and lateral condyle centres (FMCC, FLCC) are not swapped";
  if (turned)
    return figures + ": the tibia's frame is turned half a turn about its long axis against the femur's; check that "
                     "the tibia's medial and lateral condyle centres (TMCC, TLCC) are not swapped";
  return figures + fmt::format(": a knee flexes the other way; check `side:` ({} here) and that the condyle "
                               "centres of both bones are not swapped medial for lateral",
                               to_string(side));
}

}  // namespace imualign
