#pragma once
// Knee angles of the Grood & Suntay (1983) joint coordinate system from the two anatomical frames
// (geometry/anatomical_frame.h): e1 = femur I (flexion axis), e3 = tibia K (long axis), e2 = e3 x e1 (floating).
// With R = femur_anat_from_tibia_anat = Rx(-flexion) * Ry(s * adduction) * Rz(s * internal_rotation), s = +1 for a
// right and -1 for a left knee (the phantom's kinematic chain, simulation/phantom_motion.cpp), so
//   adduction = s * asin(R02), flexion = atan2(R12, R22), internal_rotation = s * atan2(-R01, R00).
// Clinical signs for either side: flexion, adduction (varus) and internal tibial rotation positive.
#include <Eigen/Core>

#include "imualign/core/study.h"

namespace imualign {

struct KneeAnglesDeg {
  double flexion_deg = 0.0;
  double adduction_deg = 0.0;          ///< varus positive; abduction = -adduction
  double internal_rotation_deg = 0.0;  ///< internal tibial rotation positive; external = -internal
};

/// Grood & Suntay angles of the rotation femur_anat_from_tibia_anat (the translation does not enter).
KneeAnglesDeg grood_suntay_angles(const Eigen::Matrix3d& femur_anat_from_tibia_anat, Side side);

}  // namespace imualign
