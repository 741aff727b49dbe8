#include "imualign/geometry/anatomical_frame.h"

#include "imualign/core/error.h"

namespace imualign {
namespace {

/// Landmark separations below this (metres) are treated as coincident: 1 mm is far below any
/// condyle width or bone length, and far above CT digitisation rounding.
constexpr double kMinLandmarkDistanceM = 1e-3;
/// |K x I_raw| below this (sine of the angle between the long axis and the condyle line) is degenerate.
constexpr double kMinAxisSine = 1e-3;

Eigen::Isometry3d frame_from(const Eigen::Vector3d& origin, const Eigen::Vector3d& k_raw, const Eigen::Vector3d& i_raw,
                             const std::string& bone) {
  require(k_raw.allFinite() && i_raw.allFinite(), bone + " landmarks are not finite");
  require(k_raw.norm() > kMinLandmarkDistanceM, bone + ": the long-axis landmark coincides with the condyle midpoint");
  require(i_raw.norm() > kMinLandmarkDistanceM, bone + ": the medial and lateral condyle centres coincide");
  const Eigen::Vector3d k = k_raw.normalized();
  const Eigen::Vector3d j_raw = k.cross(i_raw.normalized());
  require(j_raw.norm() > kMinAxisSine, bone + ": the condyle line is parallel to the long axis");
  const Eigen::Vector3d j = j_raw.normalized();
  const Eigen::Vector3d i = j.cross(k);
  Eigen::Matrix3d r;
  r.row(0) = i.transpose();
  r.row(1) = j.transpose();
  r.row(2) = k.transpose();
  Eigen::Isometry3d anat_from_ct = Eigen::Isometry3d::Identity();
  anat_from_ct.linear() = r;
  anat_from_ct.translation() = -r * origin;
  return anat_from_ct;
}

/// Direction (not normalised) to the specimen's right from the medial and lateral condyle centres.
Eigen::Vector3d to_right(const Eigen::Vector3d& medial, const Eigen::Vector3d& lateral, Side side) {
  return side == Side::left ? Eigen::Vector3d(medial - lateral) : Eigen::Vector3d(lateral - medial);
}

}  // namespace

Eigen::Isometry3d femur_anat_from_ct(const BoneSpecimen& femur, Side side) {
  const Eigen::Vector3d& fhc = femur.landmark("FHC");
  const Eigen::Vector3d& fmcc = femur.landmark("FMCC");
  const Eigen::Vector3d& flcc = femur.landmark("FLCC");
  const Eigen::Vector3d origin = 0.5 * (fmcc + flcc);
  return frame_from(origin, fhc - origin, to_right(fmcc, flcc, side), "femur");
}

Eigen::Isometry3d tibia_anat_from_ct(const BoneSpecimen& tibia, Side side) {
  const Eigen::Vector3d& tmcc = tibia.landmark("TMCC");
  const Eigen::Vector3d& tlcc = tibia.landmark("TLCC");
  const Eigen::Vector3d& tac = tibia.landmark("TAC");
  const Eigen::Vector3d origin = 0.5 * (tmcc + tlcc);
  return frame_from(origin, origin - tac, to_right(tmcc, tlcc, side), "tibia");
}

AnatomicalFrames anatomical_frames(const Specimen& specimen) {
  AnatomicalFrames frames;
  frames.femur_anat_from_ct = femur_anat_from_ct(specimen.femur, specimen.side);
  frames.tibia_anat_from_ct = tibia_anat_from_ct(specimen.tibia, specimen.side);
  return frames;
}

}  // namespace imualign
