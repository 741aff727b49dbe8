#include "imualign/geometry/cluster_tracking.h"

#include <cmath>
#include <limits>
#include <optional>

#include "imualign/core/error.h"
#include "imualign/geometry/rigid_registration.h"
#include "imualign/geometry/rigid_registration_quat.h"
#include "imualign/geometry/rotation.h"
#include "imualign/core/numeric_constants.h"

namespace imualign {
namespace {

/// Cubic through (t_k, y_k), k = 0..3, evaluated at t (Lagrange form); exact for polynomials up to degree 3.
Eigen::RowVector3d lagrange_cubic(const double (&t)[4], const Eigen::RowVector3d (&y)[4], double at) {
  Eigen::RowVector3d value = Eigen::RowVector3d::Zero();
  for (int k = 0; k < 4; ++k) {
    double w = 1.0;
    for (int m = 0; m < 4; ++m)
      if (m != k) w *= (at - t[m]) / (t[k] - t[m]);
    value += w * y[k];
  }
  return value;
}

struct GapFill {
  Eigen::Index row;
  Eigen::RowVector3d value;
};

/// The rows interpolate_gaps fills and their values, in row order. Fills use only originally seen samples, so applying
/// them in any order (or reading them beside the untouched trajectory) gives the same result.
std::vector<GapFill> gap_fills(const Series3& trajectory, const TrackingOptions& options) {
  std::vector<GapFill> fills;
  if (options.max_gap_samples == 0 || options.interpolation == GapInterpolation::none) return fills;
  const Eigen::Index n = trajectory.rows();
  std::vector<bool> seen(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) seen[i] = trajectory.row(i).allFinite();
  Eigen::Index i = 0;
  while (i < n) {
    if (seen[i]) {
      ++i;
      continue;
    }
    const Eigen::Index first = i;
    while (i < n && !seen[i]) ++i;
    const Eigen::Index last = i - 1;  // gap is [first, last]
    const Eigen::Index length = last - first + 1;
    if (first == 0 || last == n - 1 || length > options.max_gap_samples) continue;  // never extrapolate
    const Eigen::Index before = first - 1, after = last + 1;
    const bool cubic = options.interpolation == GapInterpolation::cubic && before >= 1 && seen[before - 1] &&
                       after + 1 < n && seen[after + 1];
    if (cubic) {
      const double t[4] = {double(before - 1), double(before), double(after), double(after + 1)};
      const Eigen::RowVector3d y[4] = {trajectory.row(before - 1), trajectory.row(before), trajectory.row(after),
                                       trajectory.row(after + 1)};
      for (Eigen::Index k = first; k <= last; ++k) fills.push_back({k, lagrange_cubic(t, y, double(k))});
    } else {
      const Eigen::RowVector3d a = trajectory.row(before), b = trajectory.row(after);
      for (Eigen::Index k = first; k <= last; ++k) {
        const double s = double(k - before) / double(after - before);
        fills.push_back({k, (1.0 - s) * a + s * b});
      }
    }
  }
  return fills;
}

}  // namespace

void TrackingOptions::validate() const {
  require(max_gap_samples >= 0, "tracking: max_gap_samples must be >= 0, got " + std::to_string(max_gap_samples));
  require(std::isfinite(max_fit_rms_mm) && max_fit_rms_mm >= 0.0,
          "tracking: max_fit_rms_mm must be >= 0 (0 disables), got " + std::to_string(max_fit_rms_mm));
}

int interpolate_gaps(Series3& trajectory, const TrackingOptions& options) {
  options.validate();
  const std::vector<GapFill> fills = gap_fills(trajectory, options);
  for (const GapFill& f : fills) trajectory.row(f.row) = f.value;
  return static_cast<int>(fills.size());
}

ClusterTrack track_cluster(const MarkerRecording& markers, const std::vector<NamedPoint>& cluster,
                           const TrackingOptions& options) {
  options.validate();
  require(cluster.size() >= 3,
          "track_cluster: a cluster needs at least 3 markers, got " + std::to_string(cluster.size()));
  require(markers.names.size() == markers.positions_in_lab.size(),
          "track_cluster: marker recording has " + std::to_string(markers.names.size()) + " names but " +
              std::to_string(markers.positions_in_lab.size()) + " trajectories");
  std::vector<const Series3*> trajectories;  // not copied: gaps are filled from a side list while gathering
  Eigen::Matrix3Xd source(3, static_cast<Eigen::Index>(cluster.size()));
  Eigen::Index n = -1;
  for (std::size_t m = 0; m < cluster.size(); ++m) {
    const int index = markers.index_of(cluster[m].name);
    if (index < 0) throw InputError("marker recording has no trajectory for cluster marker '" + cluster[m].name + "'");
    const Series3& p = markers.positions_in_lab[static_cast<std::size_t>(index)];
    if (n < 0) n = p.rows();
    require(p.rows() == n, "track_cluster: marker '" + cluster[m].name + "' has " + std::to_string(p.rows()) +
                               " samples, expected " + std::to_string(n));
    trajectories.push_back(&p);
    source.col(static_cast<Eigen::Index>(m)) = cluster[m].position_in_ct;
  }
  require(markers.time_s.size() == 0 || markers.time_s.size() == n, "track_cluster: marker time has " +
                                                                        std::to_string(markers.time_s.size()) +
                                                                        " samples, trajectories " + std::to_string(n));

  ClusterTrack track;
  std::vector<std::vector<GapFill>> fills;
  for (const Series3* p : trajectories) {
    fills.push_back(gap_fills(*p, options));
    track.interpolated_samples.push_back(static_cast<int>(fills.back().size()));
  }
  std::vector<std::size_t> next_fill(trajectories.size(), 0);  // frames are gathered in order: one cursor per marker
  track.lab_from_ct_rotation.assign(static_cast<std::size_t>(n), Eigen::Quaterniond::Identity());
  track.lab_from_ct_translation = Series3::Constant(n, 3, kNaN);
  track.valid.assign(static_cast<std::size_t>(n), 0);
  track.fit_rms_m = Eigen::VectorXd::Constant(n, kNaN);
  Eigen::Matrix3Xd target(3, source.cols());
  const std::size_t markers_used = trajectories.size();
  auto gather = [&](Eigen::Index t) {
    for (std::size_t m = 0; m < markers_used; ++m) {
      const double* p = trajectories[m]->data() + 3 * t;  // Series3 is row-major: frame t is 3 contiguous values
      Eigen::Vector3d x(p[0], p[1], p[2]);
      if (!x.allFinite()) {
        const std::vector<GapFill>& f = fills[m];
        std::size_t& k = next_fill[m];
        while (k < f.size() && f[k].row < t) ++k;
        if (k < f.size() && f[k].row == t) x = f[k].value.transpose();
      }
      target.col(static_cast<Eigen::Index>(m)) = x;
    }
  };
  // One frame's fit by the chosen solver, as rotation, translation and RMS.
  struct FrameFit {
    bool ok = false;
    Eigen::Quaterniond rotation = Eigen::Quaterniond::Identity();
    Eigen::Vector3d translation = Eigen::Vector3d::Zero();
    double rms_m = kNaN;
  };
  std::optional<ClusterRegistration> registration;  // centred CT cluster once per trial; Newton warm-started
  if (options.solver == RigidSolver::quaternion) registration.emplace(source);
  auto fit_frame = [&]() {
    FrameFit f;
    if (registration) {
      const QuatRigidFit fit = registration->fit(target);
      f = {fit.ok, fit.target_from_source_rotation, fit.target_from_source_translation_m, fit.rms_m};
    } else {
      const RigidFit fit = fit_rigid_svd(source, target);
      f = {fit.ok, Eigen::Quaterniond(fit.target_from_source.linear()).normalized(),
           fit.target_from_source.translation(), fit.rms_m};
    }
    return f;
  };
  const double max_rms_m = options.max_fit_rms_mm * 1e-3;
  track.outlier_samples.assign(markers_used, 0);
  for (Eigen::Index t = 0; t < n; ++t) {
    gather(t);
    FrameFit fit = fit_frame();
    if (!fit.ok) continue;
    if (max_rms_m > 0.0 && fit.rms_m > max_rms_m) {
      // Not a rigid pose: without the marker that fits worst, if 3 or more usable markers remain.
      Eigen::Index worst = -1, usable = 0;
      double worst_residual = -1.0;
      for (Eigen::Index m = 0; m < target.cols(); ++m) {
        if (!target.col(m).allFinite()) continue;
        ++usable;
        const double r = (fit.rotation * source.col(m) + fit.translation - target.col(m)).norm();
        if (r > worst_residual) worst_residual = r, worst = m;
      }
      fit = FrameFit{};
      if (usable >= 4) {
        target.col(worst).setConstant(kNaN);
        fit = fit_frame();
      }
      if (!fit.ok || !(fit.rms_m <= max_rms_m)) {
        ++track.rejected_frames;
        continue;
      }
      ++track.outlier_samples[static_cast<std::size_t>(worst)];
    }
    track.lab_from_ct_rotation[t] = fit.rotation;
    track.lab_from_ct_translation.row(t) = fit.translation.transpose();
    track.fit_rms_m[t] = fit.rms_m;
    track.valid[t] = 1;
  }
  return track;
}

Series3 body_rate_from_orientations(const RotationSeries& lab_from_body, const ValidMask& valid, double sample_rate_hz,
                                    ValidMask* rate_valid) {
  require(std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0,
          "body_rate_from_orientations: sample rate must be positive");
  const auto n = static_cast<Eigen::Index>(lab_from_body.size());
  require(valid.empty() || static_cast<Eigen::Index>(valid.size()) == n,
          "body_rate_from_orientations: valid mask has " + std::to_string(valid.size()) + " entries for " +
              std::to_string(n) + " orientations");
  auto ok = [&](Eigen::Index t) { return t >= 0 && t < n && (valid.empty() || valid[t]); };
  // omega = log(R_a^T R_b) / ((b - a) dt), the body-frame rate over [a, b].
  auto rate = [&](Eigen::Index a, Eigen::Index b) -> Eigen::Vector3d {
    const Eigen::Quaterniond delta = lab_from_body[a].conjugate() * lab_from_body[b];
    return rotation_vector_from_quaternion(delta) * (sample_rate_hz / double(b - a));
  };
  Series3 omega = Series3::Constant(n, 3, kNaN);
  if (rate_valid) rate_valid->assign(static_cast<std::size_t>(n), 0);
  for (Eigen::Index t = 0; t < n; ++t) {
    if (!ok(t)) continue;
    Eigen::Vector3d w;
    if (ok(t - 1) && ok(t + 1))
      w = rate(t - 1, t + 1);
    else if (ok(t + 1))
      w = rate(t, t + 1);
    else if (ok(t - 1))
      w = rate(t - 1, t);
    else
      continue;  // an isolated valid frame has no rate
    omega.row(t) = w.transpose();
    if (rate_valid) (*rate_valid)[t] = 1;
  }
  return omega;
}

}  // namespace imualign
