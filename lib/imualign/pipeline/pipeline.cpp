#include "imualign/pipeline/pipeline.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "imualign/calibration/gyro_noise.h"
#include "imualign/core/error.h"
#include "imualign/geometry/anatomical_frame.h"
#include "imualign/geometry/rotation.h"
#include "imualign/models/axis_uncertainty.h"
#include "imualign/models/two_axes_uncertainty.h"

namespace imualign {

std::string to_string(AnatomicalAxis axis) {
  return axis == AnatomicalAxis::femur_flexion ? "femur_flexion" : "tibia_rotation";
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// A window whose valid frames are fewer than this fraction of its length is not fitted at all.
constexpr double kMinValidFraction = 0.5;

struct TrackedTrial {
  ClusterTrack femur;
  ClusterTrack tibia;
  Series3 omega_femur_in_ct;
  Series3 omega_tibia_in_ct;
  ValidMask rate_valid_femur;
  ValidMask rate_valid_tibia;
};

double median_mm(const Eigen::VectorXd& rms_m) {
  std::vector<double> v;
  for (Eigen::Index i = 0; i < rms_m.size(); ++i)
    if (std::isfinite(rms_m[i])) v.push_back(rms_m[i] * 1000.0);
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

int count_invalid(const ValidMask& m) {
  return static_cast<int>(std::count(m.begin(), m.end(), std::uint8_t{0}));
}

TrackedTrial track_trial(const Trial& trial, const Specimen& specimen, const PipelineOptions& options,
                         double sample_rate_hz) {
  TrackedTrial t;
  t.femur = track_cluster(trial.markers, specimen.femur.cluster, options.tracking);
  t.tibia = track_cluster(trial.markers, specimen.tibia.cluster, options.tracking);
  t.omega_femur_in_ct =
      body_rate_from_orientations(t.femur.lab_from_ct_rotation, t.femur.valid, sample_rate_hz, &t.rate_valid_femur);
  t.omega_tibia_in_ct =
      body_rate_from_orientations(t.tibia.lab_from_ct_rotation, t.tibia.valid, sample_rate_hz, &t.rate_valid_tibia);
  return t;
}

struct BoneAlignment {
  AlignmentResult pooled;
  std::vector<AlignmentResult> per_trial;
};

BoneAlignment align_bone(const Study& study, const std::vector<TrackedTrial>& tracked, Bone bone,
                         const PipelineOptions& options) {
  const bool femur = bone == Bone::femur;
  std::vector<AlignmentSegmentRef> segments;
  segments.reserve(study.trials.size());
  for (std::size_t i = 0; i < study.trials.size(); ++i)
    segments.push_back({femur ? study.trials[i].imu_femur.gyr_rad_s : study.trials[i].imu_tibia.gyr_rad_s,
                        femur ? tracked[i].omega_femur_in_ct : tracked[i].omega_tibia_in_ct,
                        femur ? tracked[i].rate_valid_femur : tracked[i].rate_valid_tibia});
  PooledAndEachAlignment fits =
      estimate_sensor_alignment_pooled_and_each(segments, study.sample_rate_hz, options.alignment);
  return {std::move(fits.pooled), std::move(fits.each)};
}

// Everything the models need for one trial, after alignment.
struct AlignedTrial {
  Eigen::Quaterniond femur_ct_from_sensor;
  Eigen::Quaterniond tibia_ct_from_sensor;
  Eigen::Vector3d femur_bias;
  Eigen::Vector3d tibia_bias;
  double gyro_noise_rad_s = 0.0;  ///< per-axis white-noise sd of one gyroscope (RMS of the two IMUs' estimates)
};

struct GyroNoise {
  double sd_rad_s = 0.0;
  std::string source;
};

// The trial's gyroscope noise from its still periods, else the stated density; floored (TrustOptions).
GyroNoise trial_gyro_noise(const Series3& gyr, double rate_hz, const TrustOptions& options) {
  GyroNoise n;
  if (const auto still = gyro_noise_from_still_periods(gyr, rate_hz)) {
    n.sd_rad_s = still->sd_rad_s;
    n.source = "still";
  } else {
    n.sd_rad_s = options.gyro_noise_density_rad_s_sqrt_hz * std::sqrt(rate_hz);
    n.source = "stated";
  }
  n.sd_rad_s = std::max(n.sd_rad_s, options.min_gyro_noise_rad_s);
  return n;
}

struct WindowTask {
  std::size_t trial = 0;
  int window = 0;
  int start = 0;
};

struct WindowOutput {
  std::vector<WindowRecord> records;
  std::vector<FlaggedWindow> flags;
};

WindowRecord make_record(const WindowTask& task, const Trial& trial, ModelKind model, AnatomicalAxis axis,
                         const Eigen::Vector3d& axis_in_sensor, const Eigen::Matrix3d& anat_from_sensor) {
  WindowRecord r;
  r.trial_index = task.trial;
  r.trial = trial.info;
  r.window = task.window;
  r.start = task.start;
  r.model = model;
  r.axis = axis;
  const Eigen::Vector3d raw_in_anat = anat_from_sensor * axis_in_sensor.normalized();
  r.error = axis_error(axis, raw_in_anat);
  const double sign = raw_in_anat.dot(truth_axis_in_anat(axis)) < 0.0 ? -1.0 : 1.0;
  r.axis_in_sensor = sign * axis_in_sensor.normalized();
  return r;
}

// Angular acceleration at sample k of a whole-trial gyroscope series: central difference where both neighbours are
// finite samples, one-sided where only one is, zero where neither is (rad/s^2). The trial's series, not the window's
// valid samples, so that a gap never joins two samples that are not neighbours in time.
Eigen::Vector3d angular_acceleration_at(const Series3& omega, int k, double sample_rate_hz) {
  const auto finite = [&](int i) { return i >= 0 && i < omega.rows() && omega.row(i).allFinite(); };
  const int lo = finite(k - 1) ? k - 1 : k;
  const int hi = finite(k + 1) ? k + 1 : k;
  if (hi == lo) return Eigen::Vector3d::Zero();
  return ((omega.row(hi) - omega.row(lo)) * (sample_rate_hz / (hi - lo))).transpose();
}

WindowOutput run_window(const WindowTask& task, const Study& study, const TrackedTrial& tracked,
                        const AlignedTrial& aligned, const AnatomicalFrames& frames, const PipelineOptions& options) {
  WindowOutput out;
  const Trial& trial = study.trials[task.trial];
  const int length = study.windows.length;

  const bool use_accelerometers = options.hinge.accelerometer_weight > 0.0 &&
                                  std::any_of(study.models.begin(), study.models.end(), [](ModelKind m) {
                                    return m == ModelKind::hinge_norm || m == ModelKind::hinge_rotation;
                                  });
  std::vector<int> samples;
  samples.reserve(static_cast<std::size_t>(length));
  int optical_invalid = 0, imu_invalid = 0;
  for (int k = task.start; k < task.start + length; ++k) {
    const bool optical = tracked.femur.valid[static_cast<std::size_t>(k)] && tracked.tibia.valid[static_cast<std::size_t>(k)];
    // A non-finite IMU sample is a gap the reader made of an implausible value (limits.on_implausible: gap).
    // With the accelerometer term, a non-finite accelerometer sample is a gap as well.
    const bool imu = trial.imu_femur.gyr_rad_s.row(k).allFinite() && trial.imu_tibia.gyr_rad_s.row(k).allFinite() &&
                     (!use_accelerometers || (trial.imu_femur.acc_m_s2.row(k).allFinite() &&
                                              trial.imu_tibia.acc_m_s2.row(k).allFinite()));
    optical_invalid += optical ? 0 : 1;
    imu_invalid += optical && !imu ? 1 : 0;
    if (optical && imu) samples.push_back(k);
  }
  const int invalid = length - static_cast<int>(samples.size());
  if (invalid > 0) {
    std::string reason;
    if (optical_invalid > 0)
      reason = fmt::format("{} of {} frames without a valid optical pose of femur or tibia", optical_invalid, length);
    if (imu_invalid > 0)
      reason += fmt::format("{}{} of {} frames without a valid {} sample", reason.empty() ? "" : "; ", imu_invalid,
                            length, use_accelerometers ? "gyroscope or accelerometer" : "gyroscope");
    out.flags.push_back({trial.info.id, task.window, "", "", reason});
  }
  if (static_cast<double>(samples.size()) < kMinValidFraction * length) {
    out.flags.back().reason += "; window not fitted";
    return out;
  }

  const auto n = static_cast<Eigen::Index>(samples.size());
  Series3 omega_femur(n, 3), omega_tibia(n, 3);
  RotationSeries tibia_sensor_from_femur_sensor(static_cast<std::size_t>(n));
  const Eigen::Vector3d bias_f = options.remove_bias ? aligned.femur_bias : Eigen::Vector3d::Zero();
  const Eigen::Vector3d bias_t = options.remove_bias ? aligned.tibia_bias : Eigen::Vector3d::Zero();
  const Eigen::Quaterniond tibia_sensor_from_ct = aligned.tibia_ct_from_sensor.conjugate();
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(samples[static_cast<std::size_t>(i)]);
    omega_femur.row(i) = trial.imu_femur.gyr_rad_s.row(static_cast<Eigen::Index>(k)) - bias_f.transpose();
    omega_tibia.row(i) = trial.imu_tibia.gyr_rad_s.row(static_cast<Eigen::Index>(k)) - bias_t.transpose();
    // tibia_sensor_from_femur_sensor = sensor_from_ct_T * ct_from_lab_T * lab_from_ct_F * ct_from_sensor_F
    tibia_sensor_from_femur_sensor[static_cast<std::size_t>(i)] =
        (tibia_sensor_from_ct * tracked.tibia.lab_from_ct_rotation[k].conjugate() *
         tracked.femur.lab_from_ct_rotation[k] * aligned.femur_ct_from_sensor)
            .normalized();
  }

  HingeAccelerometers acc;
  if (use_accelerometers) {
    acc.acc_femur_in_sensor.resize(n, 3);
    acc.acc_tibia_in_sensor.resize(n, 3);
    acc.omega_dot_femur_in_sensor.resize(n, 3);
    acc.omega_dot_tibia_in_sensor.resize(n, 3);
    for (Eigen::Index i = 0; i < n; ++i) {
      const int k = samples[static_cast<std::size_t>(i)];
      acc.acc_femur_in_sensor.row(i) = trial.imu_femur.acc_m_s2.row(k);
      acc.acc_tibia_in_sensor.row(i) = trial.imu_tibia.acc_m_s2.row(k);
      acc.omega_dot_femur_in_sensor.row(i) =
          angular_acceleration_at(trial.imu_femur.gyr_rad_s, k, study.sample_rate_hz).transpose();
      acc.omega_dot_tibia_in_sensor.row(i) =
          angular_acceleration_at(trial.imu_tibia.gyr_rad_s, k, study.sample_rate_hz).transpose();
    }
  }

  const Eigen::Matrix3d femur_anat_from_sensor =
      frames.femur_anat_from_ct.rotation() * aligned.femur_ct_from_sensor.toRotationMatrix();
  const Eigen::Matrix3d tibia_anat_from_sensor =
      frames.tibia_anat_from_ct.rotation() * aligned.tibia_ct_from_sensor.toRotationMatrix();

  // The window's relative rate omega_T - R omega_F (tibia sensor frame): no_motion below the trust threshold.
  double relative_sq = 0.0;
  for (Eigen::Index i = 0; i < n; ++i)
    relative_sq += (omega_tibia.row(i).transpose() -
                    tibia_sensor_from_femur_sensor[static_cast<std::size_t>(i)] * omega_femur.row(i).transpose())
                       .squaredNorm();
  const double relative_rate = std::sqrt(relative_sq / static_cast<double>(n));
  const TrustOptions& trust = options.trust;
  auto judge = [&](WindowRecord& r, double sd_deg, double residual_rms, double second_minimum_cost,
                   double second_minimum_angle_deg) {
    if (!std::isfinite(sd_deg)) sd_deg = kMaxAxisSdDeg;  // a window without motion has no residual variance
    r.axis_sd_deg = sd_deg;
    r.residual_ratio = residual_rms / (residual_noise_gain(r.model) * aligned.gyro_noise_rad_s);
    TrustEvidence e;
    e.relative_rate_rad_s = relative_rate;
    e.identifiable = r.identifiable;
    e.axis_sd_deg = sd_deg;
    e.residual_ratio = r.residual_ratio;
    e.second_minimum_cost_ratio = r.cost > 0.0 ? second_minimum_cost / r.cost - 1.0 : std::nan("");
    r.second_minimum_ratio = e.second_minimum_cost_ratio;
    r.second_minimum_angle_deg = second_minimum_angle_deg;
    e.second_minimum_angle_deg = second_minimum_angle_deg;
    r.trust = assess_trust(e, trust.thresholds(r.model, r.axis == AnatomicalAxis::femur_flexion), trust);
  };
  // knee_2dof finds k jointly with l, and a free l lets k settle on the hinge (l arbitrary, k = j_T fits a pure
  // hinge exactly): its tibia row is no better than its window's femur row.
  auto inherit_femur_verdict = [](WindowRecord& tibia_row, Trust femur_verdict) {
    if (tibia_row.trust == Trust::ok && femur_verdict != Trust::ok) tibia_row.trust = femur_verdict;
  };
  // The 2-DoF residual omega_r . n at the two-axes models' axes: their residual ratio (they have no residual of
  // their own that noise alone would explain).
  auto two_dof_residual_rms = [&](const Eigen::Vector3d& l, const Eigen::Vector3d& k) {
    Eigen::Matrix4d jtj;
    Eigen::Vector4d jte;
    const double cost = knee_2dof_normal_equations(omega_femur, omega_tibia, tibia_sensor_from_femur_sensor, l, k,
                                                   jtj, jte, options.knee_2dof.parallel_guard);
    return std::sqrt(2.0 * cost / static_cast<double>(n));
  };
  BlockBootstrapOptions bootstrap;
  bootstrap.block_size = options.two_axes.block_size;
  bootstrap.replicates = trust.bootstrap_replicates;
  bootstrap.seed = static_cast<std::uint64_t>(trust.bootstrap_seed);

  // converged/identifiable are per row: a two-axes fit of a pure hinge identifies l but not k.
  auto fill_diagnostics = [&](WindowRecord& r, const auto& result, bool converged, bool identifiable) {
    r.cost = result.final_cost;
    r.iterations = result.iterations;
    r.converged = converged;
    r.identifiable = identifiable;
    r.termination = result.termination;
    r.samples_used = result.samples_used;
    r.invalid_frames = invalid;
    if (!converged || !identifiable)
      out.flags.push_back({trial.info.id, task.window, to_string(r.model), to_string(r.axis),
                           fmt::format("{}{}", converged ? "" : "not converged; ", result.termination)});
  };

  for (ModelKind model : study.models) {
    if (model == ModelKind::hinge_norm || model == ModelKind::hinge_rotation) {
      HingeResult h;
      if (!use_accelerometers) {
        h = model == ModelKind::hinge_norm ? estimate_hinge_norm(omega_femur, omega_tibia, options.hinge)
                                           : estimate_hinge_rotation(omega_femur, omega_tibia,
                                                                     tibia_sensor_from_femur_sensor, options.hinge);
      } else {
        h = model == ModelKind::hinge_norm ? estimate_hinge_norm(omega_femur, omega_tibia, acc, options.hinge)
                                           : estimate_hinge_rotation(omega_femur, omega_tibia,
                                                                     tibia_sensor_from_femur_sensor, acc,
                                                                     options.hinge);
      }
      WindowRecord r = make_record(task, trial, model, AnatomicalAxis::femur_flexion, h.axis_femur_in_sensor,
                                   femur_anat_from_sensor);
      fill_diagnostics(r, h, h.converged, h.identifiable);
      r.joint_femur_in_sensor = h.joint_femur_in_sensor;
      r.joint_tibia_in_sensor = h.joint_tibia_in_sensor;
      const double variance = residual_variance(h.final_cost, h.residual_rows);
      judge(r, axis_sd_deg(h.normal_matrix, true, variance), h.residual_rms, h.second_minimum_cost,
            h.second_minimum_angle_deg);
      out.records.push_back(std::move(r));
    } else if (model == ModelKind::knee_2dof) {
      // Relative orientation from the optical clusters, as for the two-axes models; the model inverts it to
      // R^{S_F S_T} itself.
      const Knee2DofResult k =
          estimate_knee_2dof(omega_femur, omega_tibia, tibia_sensor_from_femur_sensor, options.knee_2dof);
      WindowRecord rf = make_record(task, trial, model, AnatomicalAxis::femur_flexion, k.axis_femur_in_sensor,
                                    femur_anat_from_sensor);
      fill_diagnostics(rf, k, k.converged, k.femur_axis_identifiable);
      const double variance = residual_variance(k.final_cost, k.samples_used);
      judge(rf, axis_sd_deg(k.normal_matrix, true, variance), k.residual_rms, k.second_minimum_cost,
            k.second_minimum_angle_deg);
      out.records.push_back(std::move(rf));
      WindowRecord rt = make_record(task, trial, model, AnatomicalAxis::tibia_rotation, k.axis_tibia_in_sensor,
                                    tibia_anat_from_sensor);
      fill_diagnostics(rt, k, k.converged, k.tibia_axis_identifiable);
      judge(rt, axis_sd_deg(k.normal_matrix, false, variance), k.residual_rms, k.second_minimum_cost,
            k.second_minimum_tibia_angle_deg);
      inherit_femur_verdict(rt, rf.trust);
      out.records.push_back(std::move(rt));
    } else {
      const TwoAxesResult a =
          model == ModelKind::two_axes
              ? estimate_two_axes(omega_femur, omega_tibia, tibia_sensor_from_femur_sensor, options.two_axes)
              : estimate_two_axes_pca(omega_femur, omega_tibia, tibia_sensor_from_femur_sensor, options.two_axes);
      // The batch (PCA) estimate is closed-form: it has converged wherever its axis is identifiable.
      const bool closed_form = model == ModelKind::two_axes_pca;
      const TwoAxesSpread spread = two_axes_bootstrap_spread(omega_femur, omega_tibia, tibia_sensor_from_femur_sensor,
                                                             a, closed_form, options.two_axes, bootstrap);
      const double two_dof_rms = two_dof_residual_rms(a.axis_femur_in_sensor, a.axis_tibia_in_sensor);
      WindowRecord rf = make_record(task, trial, model, AnatomicalAxis::femur_flexion, a.axis_femur_in_sensor,
                                    femur_anat_from_sensor);
      fill_diagnostics(rf, a, closed_form ? a.femur_axis_identifiable : a.converged, a.femur_axis_identifiable);
      judge(rf, spread.femur_sd_deg, two_dof_rms, std::nan(""), std::nan(""));
      out.records.push_back(std::move(rf));
      WindowRecord rt = make_record(task, trial, model, AnatomicalAxis::tibia_rotation, a.axis_tibia_in_sensor,
                                    tibia_anat_from_sensor);
      fill_diagnostics(rt, a, closed_form ? a.tibia_axis_identifiable : a.converged, a.tibia_axis_identifiable);
      judge(rt, spread.tibia_sd_deg, two_dof_rms, std::nan(""), std::nan(""));
      out.records.push_back(std::move(rt));
    }
  }
  return out;
}

// Runs fn(i) for i in [0, count) on `jobs` threads; each i writes only its own slot, so the outcome does not
// depend on the number of threads. The first exception is rethrown after all workers stop.
template <typename Fn>
void parallel_for(std::size_t count, int jobs, Fn fn) {
  const auto workers = static_cast<std::size_t>(std::max(1, jobs));
  if (workers == 1 || count < 2) {
    for (std::size_t i = 0; i < count; ++i) fn(i);
    return;
  }
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::atomic<bool> failed{false};
  std::vector<std::thread> pool;
  for (std::size_t w = 0; w < std::min(workers, count); ++w) {
    pool.emplace_back([&] {
      for (std::size_t i = next++; i < count && !failed; i = next++) {
        try {
          fn(i);
        } catch (...) {
          if (!failed.exchange(true)) error = std::current_exception();
        }
      }
    });
  }
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
}

}  // namespace

PipelineResult run_pipeline(const Study& study, const PipelineOptions& options, const PipelineRunOptions& run) {
  options.validate();
  require(!study.trials.empty(), "study has no trials");
  require(study.windows.length > 0 && study.windows.count > 0 && study.windows.offset >= 0,
          "windows need length > 0, count > 0 and offset >= 0");
  const int needed = study.windows.offset + study.windows.count * study.windows.length;
  for (const Trial& trial : study.trials) {
    const auto n = trial.imu_femur.gyr_rad_s.rows();
    if (n < needed)
      throw InputError(fmt::format("trial {}: {} samples, but {} windows of {} from sample {} need {}", trial.info.id,
                                   n, study.windows.count, study.windows.length, study.windows.offset, needed));
    require(trial.imu_tibia.gyr_rad_s.rows() == n && trial.markers.time_s.size() == n,
            fmt::format("trial {}: IMU and marker recordings differ in length", trial.info.id));
    // The hinge models' accelerometer term needs an accelerometer sample for every gyroscope sample.
    if (options.hinge.accelerometer_weight > 0.0)
      require(trial.imu_femur.acc_m_s2.rows() == n && trial.imu_tibia.acc_m_s2.rows() == n,
              fmt::format("trial {}: pipeline.hinge.accelerometer_weight > 0 needs accelerometer samples for every "
                          "gyroscope sample ({} femur and {} tibia accelerometer samples for {})",
                          trial.info.id, trial.imu_femur.acc_m_s2.rows(), trial.imu_tibia.acc_m_s2.rows(), n));
  }

  PipelineResult result;
  auto t0 = Clock::now();
  const AnatomicalFrames frames = anatomical_frames(study.specimen);
  result.timings.push_back({"anatomical_frames", seconds_since(t0)});

  t0 = Clock::now();
  std::vector<TrackedTrial> tracked(study.trials.size());
  parallel_for(study.trials.size(), run.jobs, [&](std::size_t i) {
    tracked[i] = track_trial(study.trials[i], study.specimen, options, study.sample_rate_hz);
  });
  for (std::size_t i = 0; i < study.trials.size(); ++i) {
    TrialTracking tt;
    tt.trial = study.trials[i].info.id;
    tt.samples = static_cast<int>(tracked[i].femur.valid.size());
    tt.invalid_femur = count_invalid(tracked[i].femur.valid);
    tt.invalid_tibia = count_invalid(tracked[i].tibia.valid);
    tt.fit_rms_femur_mm = median_mm(tracked[i].femur.fit_rms_m);
    tt.fit_rms_tibia_mm = median_mm(tracked[i].tibia.fit_rms_m);
    for (int c : tracked[i].femur.interpolated_samples) tt.interpolated_samples += c;
    for (int c : tracked[i].tibia.interpolated_samples) tt.interpolated_samples += c;
    result.tracking.push_back(tt);
    // The later stages need only each track's rotations and validity (memory per trial).
    for (ClusterTrack* track : {&tracked[i].femur, &tracked[i].tibia}) {
      Series3().swap(track->lab_from_ct_translation);
      Eigen::VectorXd().swap(track->fit_rms_m);
    }
  }
  result.timings.push_back({"cluster_tracking", seconds_since(t0)});

  t0 = Clock::now();
  BoneAlignment femur_alignment, tibia_alignment;
  parallel_for(2, run.jobs, [&](std::size_t b) {
    if (b == 0)
      femur_alignment = align_bone(study, tracked, Bone::femur, options);
    else
      tibia_alignment = align_bone(study, tracked, Bone::tibia, options);
  });
  for (const auto* bone_alignment : {&femur_alignment, &tibia_alignment}) {
    const Bone bone = bone_alignment == &femur_alignment ? Bone::femur : Bone::tibia;
    const AlignmentResult& p = bone_alignment->pooled;
    AlignmentRecord pooled{"pooled", bone, p.ct_from_sensor, Eigen::Vector3d::Constant(std::nan("")),
                           p.residual_rms_rad_s, 0.0, p.samples_used, p.converged, p.identifiable};
    result.alignments.push_back(pooled);
    if (!p.converged || !p.identifiable)
      result.flagged.push_back({"pooled", 0, "", to_string(bone),
                                "pooled sensor-to-cluster alignment: " + p.termination});
  }
  for (std::size_t i = 0; i < study.trials.size(); ++i) {
    for (const auto* bone_alignment : {&femur_alignment, &tibia_alignment}) {
      const Bone bone = bone_alignment == &femur_alignment ? Bone::femur : Bone::tibia;
      const AlignmentResult& a = bone_alignment->per_trial[i];
      const Eigen::Vector3d bias = options.alignment_mode == AlignmentMode::pooled
                                       ? bone_alignment->pooled.bias_in_sensor[i]
                                       : a.bias_in_sensor.front();
      result.alignments.push_back({study.trials[i].info.id, bone, a.ct_from_sensor, bias, a.residual_rms_rad_s,
                                   rotation_angle_between_deg(a.ct_from_sensor, bone_alignment->pooled.ct_from_sensor),
                                   a.samples_used, a.converged, a.identifiable});
      if (options.alignment_mode == AlignmentMode::per_trial && (!a.converged || !a.identifiable))
        result.flagged.push_back({study.trials[i].info.id, 0, "", to_string(bone),
                                  "per-trial sensor-to-cluster alignment: " + a.termination});
    }
  }
  std::vector<AlignedTrial> aligned(study.trials.size());
  for (std::size_t i = 0; i < study.trials.size(); ++i) {
    const bool pooled = options.alignment_mode == AlignmentMode::pooled;
    aligned[i].femur_ct_from_sensor =
        pooled ? femur_alignment.pooled.ct_from_sensor : femur_alignment.per_trial[i].ct_from_sensor;
    aligned[i].tibia_ct_from_sensor =
        pooled ? tibia_alignment.pooled.ct_from_sensor : tibia_alignment.per_trial[i].ct_from_sensor;
    aligned[i].femur_bias =
        pooled ? femur_alignment.pooled.bias_in_sensor[i] : femur_alignment.per_trial[i].bias_in_sensor.front();
    aligned[i].tibia_bias =
        pooled ? tibia_alignment.pooled.bias_in_sensor[i] : tibia_alignment.per_trial[i].bias_in_sensor.front();
    const GyroNoise femur_noise = trial_gyro_noise(study.trials[i].imu_femur.gyr_rad_s, study.sample_rate_hz, options.trust);
    const GyroNoise tibia_noise = trial_gyro_noise(study.trials[i].imu_tibia.gyr_rad_s, study.sample_rate_hz, options.trust);
    aligned[i].gyro_noise_rad_s =
        std::sqrt(0.5 * (femur_noise.sd_rad_s * femur_noise.sd_rad_s + tibia_noise.sd_rad_s * tibia_noise.sd_rad_s));
    result.tracking[i].gyro_noise_femur_rad_s = femur_noise.sd_rad_s;
    result.tracking[i].gyro_noise_tibia_rad_s = tibia_noise.sd_rad_s;
    result.tracking[i].gyro_noise_source_femur = femur_noise.source;
    result.tracking[i].gyro_noise_source_tibia = tibia_noise.source;
  }
  for (TrackedTrial& t : tracked) {  // the body rates served only the alignment
    Series3().swap(t.omega_femur_in_ct);
    Series3().swap(t.omega_tibia_in_ct);
    ValidMask().swap(t.rate_valid_femur);
    ValidMask().swap(t.rate_valid_tibia);
  }
  result.timings.push_back({"sensor_alignment", seconds_since(t0)});

  t0 = Clock::now();
  std::vector<WindowTask> tasks;
  for (std::size_t i = 0; i < study.trials.size(); ++i)
    for (int w = 0; w < study.windows.count; ++w)
      tasks.push_back({i, w + 1, study.windows.offset + w * study.windows.length});
  std::vector<WindowOutput> outputs(tasks.size());
  parallel_for(tasks.size(), run.jobs, [&](std::size_t k) {
    const WindowTask& task = tasks[k];
    outputs[k] = run_window(task, study, tracked[task.trial], aligned[task.trial], frames, options);
  });
  for (auto& o : outputs) {
    for (auto& r : o.records) result.windows.push_back(std::move(r));
    for (auto& f : o.flags) result.flagged.push_back(std::move(f));
  }
  result.timings.push_back({"models_and_evaluation", seconds_since(t0)});

  // Knee angles per sample: optical Grood & Suntay from the tracked rotations, and the IMU-only path on the raw IMUs.
  if (options.angles.enabled) {
    t0 = Clock::now();
    KneeAngleOptions angle_options;
    angle_options.window_length = study.windows.length;  // lowpass_hz: off, until pipeline.models.lowpass_hz exists
    result.knee_angles.resize(study.trials.size());
    parallel_for(study.trials.size(), run.jobs, [&](std::size_t i) {
      const TrackedTrial& t = tracked[i];
      result.knee_angles[i] = trial_knee_angles(study.trials[i], t.femur.lab_from_ct_rotation, t.femur.valid,
                                                t.tibia.lab_from_ct_rotation, t.tibia.valid, frames,
                                                study.specimen.side, study.sample_rate_hz, angle_options);
    });
    result.timings.push_back({"knee_angles", seconds_since(t0)});
  }
  return result;
}

}  // namespace imualign
