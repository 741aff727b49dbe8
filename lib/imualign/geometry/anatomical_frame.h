#pragma once
// Grood & Suntay (1983) anatomical frames of femur and tibia, built from CT landmarks.
//  Femur: origin O = (FMCC + FLCC)/2; K = unit(FHC - O) (superior); I_raw to the specimen's right
//         (left leg: FMCC - FLCC; right leg: FLCC - FMCC); J = unit(K x I_raw) (anterior); I = J x K.
//  Tibia: origin O = (TMCC + TLCC)/2; K = unit(O - TAC); I_raw as for the femur from TMCC/TLCC;
//         J = unit(K x I_raw); I = J x K.
// Truth axes: femur flexion axis = e_x of femur anatomical coordinates; tibia rotation axis = e_z of tibia.
#include <Eigen/Geometry>

#include "imualign/core/study.h"

namespace imualign {

struct AnatomicalFrames {
  Eigen::Isometry3d femur_anat_from_ct = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d tibia_anat_from_ct = Eigen::Isometry3d::Identity();
};

/// Frames of both bones; throws InputError naming a missing or degenerate landmark set.
AnatomicalFrames anatomical_frames(const Specimen& specimen);

/// One bone's anat_from_ct (rotation rows I, J, K; translation -R*O).
Eigen::Isometry3d femur_anat_from_ct(const BoneSpecimen& femur, Side side);
Eigen::Isometry3d tibia_anat_from_ct(const BoneSpecimen& tibia, Side side);

}  // namespace imualign
