#pragma once
// Errors of an estimated axis against its anatomical truth (Weygers et al. 2021, Eq. 5 and Sect. 2.6).
// v_hat^A = anat_from_ct * ct_from_sensor * v_hat^S, flipped to a non-negative component along the truth axis.
// Signed plane errors, degrees, with (x, y, z) = v_hat^A:
//   femur flexion axis (truth e_x): transverse (normal K) = atan2(y, x), frontal (normal J) = atan2(z, x)
//   tibia rotation axis (truth e_z): sagittal (normal I) = atan2(y, z), frontal (normal J) = atan2(x, z)
#include <optional>

#include <Eigen/Core>

namespace imualign {

enum class AnatomicalAxis { femur_flexion, tibia_rotation };

struct AxisError {
  Eigen::Vector3d axis_in_anat = Eigen::Vector3d::Zero();  ///< unit, sign-corrected
  double err_deg = 0.0;                                     ///< angle to the truth axis, [0, 90]
  std::optional<double> transverse_deg;
  std::optional<double> frontal_deg;
  std::optional<double> sagittal_deg;
};

/// Truth axis in anatomical coordinates: e_x for femur_flexion, e_z for tibia_rotation.
Eigen::Vector3d truth_axis_in_anat(AnatomicalAxis axis);

/// Errors of an estimate already expressed in anatomical coordinates (any sign, any non-zero length).
AxisError axis_error(AnatomicalAxis axis, const Eigen::Vector3d& estimate_in_anat);

}  // namespace imualign
