#include "imualign/geometry/joint_angles.h"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace imualign {

KneeAnglesDeg grood_suntay_angles(const Eigen::Matrix3d& r, Side side) {
  constexpr double kDegPerRad = 180.0 / std::numbers::pi;
  const double s = side == Side::right ? 1.0 : -1.0;
  KneeAnglesDeg a;
  a.flexion_deg = kDegPerRad * std::atan2(r(1, 2), r(2, 2));
  a.adduction_deg = s * kDegPerRad * std::asin(std::clamp(r(0, 2), -1.0, 1.0));
  a.internal_rotation_deg = s * kDegPerRad * std::atan2(-r(0, 1), r(0, 0));
  return a;
}

}  // namespace imualign
