#pragma once
// Per-frame pose of a bone from its optical marker cluster: lab_from_ct by rigid registration of the
// CT pin-marker coordinates onto the measured marker positions.
#include <string>
#include <vector>

#include "imualign/core/study.h"

namespace imualign {

enum class GapInterpolation { none, linear, cubic };

/// Per-frame rigid fit: Horn's quaternion eigenproblem with a warm-started Newton step (ClusterRegistration,
/// the default), or the 3x3 SVD (fit_rigid_svd, Kabsch), kept as the reference.
enum class RigidSolver { quaternion, svd };

struct TrackingOptions {
  int max_gap_samples = 10;  ///< longest gap (samples) bridged by interpolation; default 10; 0 disables
  /// default cubic: the cubic polynomial through 2 seen samples each side of a gap (linear where fewer are seen)
  GapInterpolation interpolation = GapInterpolation::cubic;
  RigidSolver solver = RigidSolver::quaternion;  ///< per-frame fit; default quaternion (same least-squares problem)
  /// A frame whose rigid-fit RMS residual exceeds this (mm) is not a rigid pose of the cluster: a marker swapped with
  /// another, a ghost marker, a mislabelled or jumping trajectory. It is fitted again without the marker of the
  /// largest residual when 4 or more markers are usable, and kept if that fit is within the limit; otherwise the
  /// frame is invalid (a counted gap, like a frame with fewer than 3 markers). Default 10 mm: twice the per-trial
  /// median a study allows (`limits.cluster_fit_mm`) and ~30 times the fit of pin clusters (0.3 mm), so a trial
  /// within that limit loses only frames that stand out. One marker of three moved by d fits at about 0.42 d RMS
  /// (tests/geometry/cluster_tracking_test.cpp), so a marker 24 mm or more off its place, and any swap of markers
  /// some centimetres apart, is caught. 0 disables.
  double max_fit_rms_mm = 10.0;
  void validate() const;
};

struct ClusterTrack {
  RotationSeries lab_from_ct_rotation;  ///< per frame; identity where invalid
  Series3 lab_from_ct_translation;      ///< metres; NaN where invalid
  ValidMask valid;                      ///< 1 where >= 3 usable markers gave a proper fit
  Eigen::VectorXd fit_rms_m;            ///< per-frame RMS residual; NaN where invalid
  std::vector<int> interpolated_samples;  ///< per marker: number of samples filled by interpolation
  /// per marker: frames fitted without it because the fit with it exceeded TrackingOptions::max_fit_rms_mm
  std::vector<int> outlier_samples;
  int rejected_frames = 0;  ///< frames made invalid by max_fit_rms_mm (no fit within it, even without one marker)
};

/// Tracks one bone. Markers of `cluster` are looked up by name in `markers`; throws InputError when absent.
ClusterTrack track_cluster(const MarkerRecording& markers, const std::vector<NamedPoint>& cluster,
                           const TrackingOptions& options = {});

/// Fills gaps of at most max_gap_samples in one trajectory (NaN rows) in place; returns samples filled.
/// Gaps touching either end of the recording are never extrapolated.
int interpolate_gaps(Series3& trajectory, const TrackingOptions& options);

/// Body-frame angular velocity omega_in_body from orientations lab_from_body sampled at sample_rate_hz,
/// by central rotation differences: omega_t = log(R_{t-1}^T R_{t+1}) / (2 dt) (one-sided at the ends and
/// next to invalid frames). A sample is valid only when the frames it uses are valid.
Series3 body_rate_from_orientations(const RotationSeries& lab_from_body, const ValidMask& valid,
                                    double sample_rate_hz, ValidMask* rate_valid);

}  // namespace imualign
