#include "imualign/pipeline/pipeline.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <thread>

#include "imualign/core/butterworth.h"
#include "imualign/core/error.h"
#include "imualign/core/numeric_constants.h"
#include "imualign/core/summed_rows.h"
#include "imualign/calibration/clock_offset.h"
#include "imualign/geometry/anatomical_frame.h"
#include "imualign/geometry/joint_angles.h"
#include "imualign/geometry/rotation.h"
#include "imualign/models/axis_uncertainty.h"
#include "imualign/models/two_axes_uncertainty.h"
#include "imualign/pipeline/imu_only.h"
#include "imualign/pipeline/knee_angles.h"
#include "imualign/pipeline/knee_orientation.h"
#include "imualign/pipeline/model_lowpass.h"
#include "imualign/pipeline/window_selection.h"
#include "imualign/pipeline/window_trust.h"

namespace imualign {

std::string to_string(AnatomicalAxis axis) {
  return axis == AnatomicalAxis::femur_flexion ? "femur_flexion" : "tibia_rotation";
}

namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// A window whose valid frames are fewer than this fraction of its length is not fitted at all.
constexpr double kMinValidFraction = 0.5;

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

struct TrackedTrial {
  ClusterTrack femur;
  ClusterTrack tibia;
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

TrackedTrial track_trial(const Trial& trial, const Specimen& specimen, const PipelineOptions& options) {
  TrackedTrial t;
  t.femur = track_cluster(trial.markers, specimen.femur.cluster, options.tracking);
  t.tibia = track_cluster(trial.markers, specimen.tibia.cluster, options.tracking);
  return t;
}

// The sensor-to-cluster alignment is a rotation: it fits a gyroscope in the wrong unit as well as in the right one
// (deg/s read as rad/s is the true rate times 57.3, and a rotation of a scaled rate series is the same rotation),
// and the models' axes are scale-invariant too, so a unit mistake would pass as windows "without motion" or as
// implausibly fast ones. A rigidly mounted IMU turns with its bone: over a lag of kRateCheckLag_s, the norm of its
// summed rate times dt matches the angle the cluster turned through (for the knee's near-fixed-axis motion), and
// beyond kMaxImuToClusterRateRatio either way the trial is an error. Angles over a lag rather than rates per
// sample, because the optical rate (a central difference of marker-based orientations) carries the marker noise
// differentiated (estimated for 2 mm of marker noise on a 40 mm cluster: ~3 rad/s RMS per sample, more than the
// motion's, against ~0.07 rad over 0.5 s for 0.35-1 rad of motion). Measured on the sample study: 0.993-1.005.
constexpr double kMaxImuToClusterRateRatio = 3.0;
constexpr double kRateCheckLag_s = 0.5;

// The alignment residual (gyroscope against the optical rate after the fit) is much the same in every trial of a
// study: optical differentiation noise and mounting, 0.153-0.168 rad/s over the sample study's femur fits. A trial
// beyond this multiple of the study's median is flagged: IMU and marker recordings 0.1 s out of step give 2.8 times.
constexpr double kMaxAlignmentResidualToMedian = 2.0;
// Less motion than this RMS angle over the lag (rad), or fewer lags than kRateCheckMinLags: no ratio (a trial
// without motion says so in its windows).
constexpr double kRateCheckMinAngle_rad = 0.05;
constexpr long kRateCheckMinLags = 10;

// RMS over lags of |sum omega_imu dt| over RMS of the cluster's rotation angle over the same lags (half-overlapping),
// or NaN without enough motion.
double imu_to_cluster_rate_ratio(const Series3& gyr_rad_s, const RotationSeries& lab_from_ct, const ValidMask& valid,
                                 double sample_rate_hz) {
  const auto lag = static_cast<Eigen::Index>(std::max(1.0, std::round(kRateCheckLag_s * sample_rate_hz)));
  const Eigen::Index n = std::min<Eigen::Index>(gyr_rad_s.rows(), static_cast<Eigen::Index>(lab_from_ct.size()));
  double imu = 0.0, optical = 0.0;
  long lags = 0;
  for (Eigen::Index t = 0; t + lag < n; t += std::max<Eigen::Index>(1, lag / 2)) {
    if (!valid[static_cast<std::size_t>(t)] || !valid[static_cast<std::size_t>(t + lag)]) continue;
    const std::optional<Eigen::Vector3d> sum = summed_rows(gyr_rad_s, t, t + lag);
    if (!sum) continue;
    const Eigen::AngleAxisd turned(lab_from_ct[static_cast<std::size_t>(t)].conjugate() *
                                   lab_from_ct[static_cast<std::size_t>(t + lag)]);
    imu += (*sum / sample_rate_hz).squaredNorm();
    optical += turned.angle() * turned.angle();
    ++lags;
  }
  if (lags < kRateCheckMinLags || std::sqrt(optical / static_cast<double>(lags)) < kRateCheckMinAngle_rad)
    return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt(imu / optical);
}

// Once the declared sync is applied (hardware: frame i is sample i; or the given or estimated offset), the IMU and
// marker clocks agree, so the clock-offset estimate of `sync: estimate` (calibration/clock_offset.h: the lag that
// best correlates each bone's gyroscope rate norm with its cluster's), run again on the tracked trial, finds about 0:
// within 0.73 ms on the sample study, and the shift itself (to 0.7 ms) when its IMUs are moved by 2-10 samples. A
// trial whose data put the clocks further apart than kMaxResidualClockOffset_s (1.5 samples at 100 Hz, 20 times the
// sample study's largest) is flagged: a latency the hardware sync does not remove, or a wrong offset_s. 0.03 s out
// of step raises the alignment residual by only 1.25 times, too little for the residual flag, and a latency shared
// by every trial moves no trial's residual away from the study's median. Lags within kResidualClockOffsetRange_s are
// searched: a shared 0.15 s already fails the mounting check (179 deg), so the range covers the offsets nothing else
// sees. Cost: ~0.36 ms CPU per 3000-sample trial (bench/clock_offset_bench.cpp). The same estimate tells IMU and
// marker files of different recordings: their rate norms do not correlate (a single-trial study with another
// trial's IMU files: no peak above 0.5, where the trial's own give 0.93-0.99; a study of one trial has no other
// trial for the mounting check or the residual flag to compare with), and such a trial is flagged.
constexpr double kMaxResidualClockOffset_s = 0.015;
constexpr double kResidualClockOffsetRange_s = 0.2;

ClockOffsetResult residual_clock_offset(const Trial& trial, const TrackedTrial& tracked, double sample_rate_hz) {
  ClockOffsetOptions o;
  o.max_offset_s = kResidualClockOffsetRange_s;
  const Eigen::Index n = trial.imu_femur.gyr_rad_s.rows();
  // The study's common time base (the tracked poses are on the IMU samples), from the rate: the files' own time
  // columns were checked against it when the study was read.
  const Eigen::VectorXd time_s = Eigen::VectorXd::LinSpaced(n, 0.0, static_cast<double>(n - 1)) / sample_rate_hz;
  std::vector<Eigen::VectorXd> inertial, optical;
  for (const auto& [imu, track] : {std::pair{&trial.imu_femur, &tracked.femur}, std::pair{&trial.imu_tibia, &tracked.tibia}}) {
    inertial.push_back(rate_norm_from_gyroscope(imu->gyr_rad_s, time_s, o.baseline_s).rate_rad_s);
    optical.push_back(
        rate_norm_from_orientations(track->lab_from_ct_rotation, track->valid, time_s, o.baseline_s).rate_rad_s);
  }
  return estimate_clock_offset_on_grid(inertial, optical, 1.0 / sample_rate_hz, o);
}

// The knee's optical angles of a tracked trial, every kKneeCheckStep-th frame with both poses valid, judged by
// pipeline/knee_orientation.h (side: and the condyle labels).
constexpr std::size_t kKneeCheckStep = 10;

std::string knee_orientation_problem(const TrackedTrial& tracked, const AnatomicalFrames& frames, Side side) {
  const std::size_t n = std::min(tracked.femur.lab_from_ct_rotation.size(), tracked.tibia.lab_from_ct_rotation.size());
  std::vector<double> flexion, rotation;
  for (std::size_t k = 0; k < n; k += kKneeCheckStep) {
    if (!tracked.femur.valid[k] || !tracked.tibia.valid[k]) continue;
    const KneeAnglesDeg a = grood_suntay_angles(
        femur_anat_from_tibia_anat(frames, tracked.femur.lab_from_ct_rotation[k], tracked.tibia.lab_from_ct_rotation[k]),
        side);
    flexion.push_back(a.flexion_deg);
    rotation.push_back(a.internal_rotation_deg);
  }
  return knee_orientation_problem(flexion, rotation, side);
}

struct BoneAlignment {
  AlignmentResult pooled;
  std::vector<AlignmentResult> per_trial;
};

// One bone's alignment over all trials. The optical body rates (from the tracked rotations) are computed here, for
// this bone only, and freed on return: one bone's rates and filtered copies are alive at a time (memory per trial).
BoneAlignment align_bone(const Study& study, const std::vector<TrackedTrial>& tracked, Bone bone,
                         const PipelineOptions& options, int jobs) {
  const bool femur = bone == Bone::femur;
  std::vector<Series3> omega_in_ct(study.trials.size());
  std::vector<ValidMask> rate_valid(study.trials.size());
  parallel_for(study.trials.size(), jobs, [&](std::size_t i) {
    const ClusterTrack& track = femur ? tracked[i].femur : tracked[i].tibia;
    omega_in_ct[i] =
        body_rate_from_orientations(track.lab_from_ct_rotation, track.valid, study.sample_rate_hz, &rate_valid[i]);
  });
  std::vector<AlignmentSegmentRef> segments;
  segments.reserve(study.trials.size());
  for (std::size_t i = 0; i < study.trials.size(); ++i)
    segments.push_back({femur ? study.trials[i].imu_femur.gyr_rad_s : study.trials[i].imu_tibia.gyr_rad_s,
                        omega_in_ct[i], rate_valid[i]});
  PooledAndEachAlignment fits =
      estimate_sensor_alignment_pooled_and_each(segments, study.sample_rate_hz, options.alignment);
  return {std::move(fits.pooled), std::move(fits.each)};
}

// Sensors that stay mounted have one sensor-to-cluster rotation for the whole study: each trial's own fit lies within
// a fraction of a degree of the pooled one (at most 0.37 deg over the sample study's 36 fits, also with rates
// spread as little as sigma_2 / sigma_1 = 0.008). A trial whose own fit lies further than
// `max_spread_deg` (limits.alignment_spread_deg) from the pooled rotation holds an IMU file of another bone or
// trial (the femur and tibia files of one trial swapped: 172 deg on the sample study), IMU and marker recordings out
// of step (0.3 s: 174 deg; 0.1 s moves the fit only 3 deg but triples its residual), or sensors that were
// remounted, which `alignment: pooled` cannot describe; in every case the pooled rotation of every trial would take
// it in.
// So under `alignment: pooled` a trial beyond it is an InputError naming the trial furthest from the pooled rotation.
// Trials whose own fit is not identifiable (too little motion to place it) are not judged.
void check_mounting(const Study& study, const BoneAlignment& alignment, Bone bone, double max_spread_deg) {
  if (study.trials.size() < 2) return;
  std::size_t worst = 0;
  double worst_deg = -1.0;
  std::vector<double> angles;
  for (std::size_t i = 0; i < study.trials.size(); ++i) {
    const AlignmentResult& a = alignment.per_trial[i];
    if (!a.converged || !a.identifiable) continue;
    const double deg = rotation_angle_between_deg(a.ct_from_sensor, alignment.pooled.ct_from_sensor);
    angles.push_back(deg);
    if (deg > worst_deg) worst_deg = deg, worst = i;
  }
  if (!(worst_deg > max_spread_deg)) return;
  std::nth_element(angles.begin(), angles.begin() + static_cast<long>(angles.size() / 2), angles.end());
  throw InputError(fmt::format(
      "trial {}: the {} IMU's own sensor-to-cluster rotation is {:.1f} deg from the pooled one of the study's {} "
      "trials (median over the trials {:.2f} deg), more than the {:g} deg of sensors that stay mounted "
      "(limits.alignment_spread_deg): check that the trial's IMU files are this trial's and this bone's (the femur "
      "and tibia files swapped give about 170 deg) and that they are synchronised with its markers (0.3 s apart give "
      "about 170 deg too), or, if the sensors were remounted between trials, use `alignment: per_trial` in "
      "study.yaml",
      study.trials[worst].info.id, to_string(bone), worst_deg, study.trials.size(), angles[angles.size() / 2],
      max_spread_deg));
}

// Flags each trial whose own fit leaves more than kMaxAlignmentResidualToMedian times the study's median residual
// (over at least 3 trials with an identifiable fit).
void flag_alignment_residuals(const Study& study, const BoneAlignment& alignment, Bone bone,
                              std::vector<FlaggedWindow>& flagged) {
  std::vector<double> residuals;
  for (const AlignmentResult& a : alignment.per_trial)
    if (a.converged && a.identifiable) residuals.push_back(a.residual_rms_rad_s);
  if (residuals.size() < 3) return;
  std::nth_element(residuals.begin(), residuals.begin() + static_cast<long>(residuals.size() / 2), residuals.end());
  const double median = residuals[residuals.size() / 2];
  for (std::size_t i = 0; i < study.trials.size(); ++i) {
    const AlignmentResult& a = alignment.per_trial[i];
    if (!a.converged || !a.identifiable || !(a.residual_rms_rad_s > kMaxAlignmentResidualToMedian * median)) continue;
    flagged.push_back({study.trials[i].info.id, 0, "", to_string(bone),
                       fmt::format("the {} IMU's own sensor-to-cluster fit leaves {:.3g} rad/s RMS, {:.2g} times the "
                                   "study's median ({:.3g} rad/s): its IMU and marker recordings may be out of step "
                                   "(0.1 s gives about 3 times), or the IMU file may not be this trial's",
                                   to_string(bone), a.residual_rms_rad_s, a.residual_rms_rad_s / median, median)});
  }
}

// Both IMUs of a trial measure the same gravity, so in the lab frame (each sample turned by its cluster's pose and
// the bone's sensor-to-cluster alignment) their mean specific forces point the same way: gravity, plus the mean of
// each IMU's linear acceleration, which a bounded motion keeps near zero. Over the sample study's trials they lie
// within 0.22 deg of each other. An accelerometer of the opposite sign (x, y and z negated: gravity's direction
// reported instead of the specific force) puts them 180 deg apart, and nothing else sees that mistake: gravity turned
// by the gyroscope lands where the negated accelerometer says (the reader's check), the paper's models use no
// accelerometer, and the IMU-only knee angles move (0.3-0.5 deg more RMSE on the sample study), silently. The bound
// is the half-space (90 deg): the sign is what is judged, and alignment errors or skin motion of tens of degrees do
// not reach it (the real-data example's markers and IMUs of two labs' subjects give 32 deg; a trial whose IMU files
// are swapped, run with the pooled alignment anyway, gives 51-102 deg on the sample study). A consistent sign over
// both IMUs cannot be told without knowing which lab axis is up, and changes nothing (both filters see the same
// flipped vertical). The angle is judged over at least kMinGravitySamples_s of valid poses with finite samples per
// IMU.
constexpr double kMaxGravityAngle_deg = 90.0;
constexpr double kMinGravitySamples_s = 1.0;

// The mean specific force of one IMU in the lab frame (m/s^2) over the frames with a valid pose and a finite
// accelerometer sample, and how many there were; NaN when the accelerometer is all zeros (not recorded).
std::pair<Eigen::Vector3d, long> mean_specific_force_in_lab(const Series3& acc_m_s2, const ClusterTrack& track,
                                                            const Eigen::Quaterniond& ct_from_sensor) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  long n = 0;
  bool any_nonzero = false;
  const Eigen::Index rows =
      std::min<Eigen::Index>(acc_m_s2.rows(), static_cast<Eigen::Index>(track.lab_from_ct_rotation.size()));
  const Eigen::Matrix3d ct_from_sensor_m = ct_from_sensor.toRotationMatrix();
  for (Eigen::Index k = 0; k < rows; ++k) {
    const auto ku = static_cast<std::size_t>(k);
    if (!track.valid[ku] || !acc_m_s2.row(k).allFinite()) continue;
    const Eigen::Vector3d a = acc_m_s2.row(k).transpose();
    any_nonzero |= a.squaredNorm() > 0.0;
    sum += track.lab_from_ct_rotation[ku] * (ct_from_sensor_m * a);
    ++n;
  }
  if (!any_nonzero) return {Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()), 0};
  return {sum / static_cast<double>(std::max<long>(n, 1)), n};
}

// The angle between the femur and tibia IMUs' mean specific forces in the lab frame, degrees; NaN when either has
// fewer than kMinGravitySamples_s of samples, no accelerometer, or a mean of less than a tenth of gravity.
double gravity_angle_femur_to_tibia_deg(const Trial& trial, const TrackedTrial& tracked,
                                        const Eigen::Quaterniond& femur_ct_from_sensor,
                                        const Eigen::Quaterniond& tibia_ct_from_sensor, double sample_rate_hz) {
  const auto [femur, n_femur] =
      mean_specific_force_in_lab(trial.imu_femur.acc_m_s2, tracked.femur, femur_ct_from_sensor);
  const auto [tibia, n_tibia] =
      mean_specific_force_in_lab(trial.imu_tibia.acc_m_s2, tracked.tibia, tibia_ct_from_sensor);
  const double min_samples = kMinGravitySamples_s * sample_rate_hz;
  if (static_cast<double>(std::min(n_femur, n_tibia)) < min_samples || !femur.allFinite() || !tibia.allFinite() ||
      femur.norm() < 0.1 * kStandardGravity_m_s2 || tibia.norm() < 0.1 * kStandardGravity_m_s2)
    return std::numeric_limits<double>::quiet_NaN();
  return std::atan2(femur.cross(tibia).norm(), femur.dot(tibia)) / kDegToRad;
}

// Everything the models need for one trial, after alignment.
struct AlignedTrial {
  Eigen::Quaterniond femur_ct_from_sensor;
  Eigen::Quaterniond tibia_ct_from_sensor;
  Eigen::Vector3d femur_bias;
  Eigen::Vector3d tibia_bias;
  double gyro_noise_rad_s = 0.0;  ///< per-axis white-noise sd of one gyroscope (RMS of the two IMUs' estimates)
};

// The IMU signals as the models see them: the recordings themselves, or their low-pass (pipeline.models) when one
// is asked for. A filtered copy is held only then.
class ModelSignals {
 public:
  ModelSignals() = default;
  ModelSignals(const Trial& trial, double sample_rate_hz, const ModelSignalOptions& options, bool accelerometers)
      : trial_(&trial) {
    if (options.lowpass_hz <= 0.0) return;
    const LowPassOptions lp{options.lowpass_hz, options.lowpass_order};
    const auto filtered = [&](const Series3& x) { return lowpass_finite_runs(x, sample_rate_hz, lp); };
    gyr_femur_ = filtered(trial.imu_femur.gyr_rad_s);
    gyr_tibia_ = filtered(trial.imu_tibia.gyr_rad_s);
    if (accelerometers) {
      acc_femur_ = filtered(trial.imu_femur.acc_m_s2);
      acc_tibia_ = filtered(trial.imu_tibia.acc_m_s2);
    }
    filtered_ = true;
    filtered_acc_ = accelerometers;
  }
  const Series3& gyr_femur() const { return filtered_ ? gyr_femur_ : trial_->imu_femur.gyr_rad_s; }
  const Series3& gyr_tibia() const { return filtered_ ? gyr_tibia_ : trial_->imu_tibia.gyr_rad_s; }
  const Series3& acc_femur() const { return filtered_acc_ ? acc_femur_ : trial_->imu_femur.acc_m_s2; }
  const Series3& acc_tibia() const { return filtered_acc_ ? acc_tibia_ : trial_->imu_tibia.acc_m_s2; }

 private:
  const Trial* trial_ = nullptr;
  bool filtered_ = false, filtered_acc_ = false;
  Series3 gyr_femur_, gyr_tibia_, acc_femur_, acc_tibia_;
};

struct WindowTask {
  std::size_t trial = 0;
  int window = 0;
  int start = 0;
};

struct WindowOutput {
  std::vector<WindowRecord> records;
  std::vector<FlaggedWindow> flags;
};

// A row's identity: which trial, window, model and axis.
WindowRecord record_of(std::size_t trial_index, const Trial& trial, int window, int start, ModelKind model,
                       AnatomicalAxis axis) {
  WindowRecord r;
  r.trial_index = trial_index;
  r.trial = trial.info;
  r.window = window;
  r.start = start;
  r.model = model;
  r.axis = axis;
  return r;
}

WindowRecord make_record(const WindowTask& task, const Trial& trial, ModelKind model, AnatomicalAxis axis,
                         const Eigen::Vector3d& axis_in_sensor, const Eigen::Matrix3d& anat_from_sensor) {
  WindowRecord r = record_of(task.trial, trial, task.window, task.start, model, axis);
  const Eigen::Vector3d raw_in_anat = anat_from_sensor * axis_in_sensor.normalized();
  r.error = axis_error(axis, raw_in_anat);
  const double sign = raw_in_anat.dot(truth_axis_in_anat(axis)) < 0.0 ? -1.0 : 1.0;
  r.axis_in_sensor = sign * axis_in_sensor.normalized();
  return r;
}

// A row without an axis: the window had no motion or was not fitted. Its axis and errors are NaN (empty in
// windows.csv), never a placeholder, and the statistics leave it out.
void clear_axis(WindowRecord& r) {
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  r.axis_in_sensor = Eigen::Vector3d::Constant(nan);
  r.error = AxisError{};
  r.error.axis_in_anat = Eigen::Vector3d::Constant(nan);
  r.error.err_deg = nan;
}

// Every model returns before fitting, with a termination of one of these two forms, when its window has no motion
// or no relative rotation (models/hinge.cpp, two_axes.cpp, knee_2dof.cpp): its axes are then placeholders.
bool model_found_no_motion(const std::string& termination) {
  return termination.rfind("not identifiable: no motion", 0) == 0 ||
         termination.rfind("not identifiable: no relative rotation", 0) == 0;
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

// The rows of a window that was not fitted: one per model and axis, without an axis.
void not_fitted_rows(const WindowTask& task, const Study& study, int invalid, const std::string& reason,
                     std::vector<WindowRecord>& rows) {
  const Trial& trial = study.trials[task.trial];
  for (ModelKind model : study.models) {
    const bool two_axes_of = model != ModelKind::hinge_norm && model != ModelKind::hinge_rotation;
    for (AnatomicalAxis axis : {AnatomicalAxis::femur_flexion, AnatomicalAxis::tibia_rotation}) {
      if (axis == AnatomicalAxis::tibia_rotation && !two_axes_of) continue;
      WindowRecord r = record_of(task.trial, trial, task.window, task.start, model, axis);
      clear_axis(r);
      r.termination = "not fitted: " + reason;
      r.samples_used = 0;
      r.invalid_frames = invalid;
      r.axis_sd_deg = std::numeric_limits<double>::quiet_NaN();
      r.residual_ratio = std::numeric_limits<double>::quiet_NaN();
      r.trust = Trust::not_fitted;
      rows.push_back(std::move(r));
    }
  }
}

WindowOutput run_window(const WindowTask& task, const Study& study, const TrackedTrial& tracked,
                        const AlignedTrial& aligned, const ModelSignals& signals, const AnatomicalFrames& frames,
                        const PipelineOptions& options) {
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
    not_fitted_rows(task, study, invalid, out.flags.back().reason, out.records);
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
    omega_femur.row(i) = signals.gyr_femur().row(static_cast<Eigen::Index>(k)) - bias_f.transpose();
    omega_tibia.row(i) = signals.gyr_tibia().row(static_cast<Eigen::Index>(k)) - bias_t.transpose();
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
      acc.acc_femur_in_sensor.row(i) = signals.acc_femur().row(k);
      acc.acc_tibia_in_sensor.row(i) = signals.acc_tibia().row(k);
      acc.omega_dot_femur_in_sensor.row(i) =
          angular_acceleration_at(signals.gyr_femur(), k, study.sample_rate_hz).transpose();
      acc.omega_dot_tibia_in_sensor.row(i) =
          angular_acceleration_at(signals.gyr_tibia(), k, study.sample_rate_hz).transpose();
    }
  }

  const Eigen::Matrix3d femur_anat_from_sensor =
      frames.femur_anat_from_ct.rotation() * aligned.femur_ct_from_sensor.toRotationMatrix();
  const Eigen::Matrix3d tibia_anat_from_sensor =
      frames.tibia_anat_from_ct.rotation() * aligned.tibia_ct_from_sensor.toRotationMatrix();

  // The window's relative rate omega_T - R omega_F (tibia sensor frame): no_motion below the trust threshold.
  const double relative_rate = relative_rate_rms(omega_femur, omega_tibia, tibia_sensor_from_femur_sensor);
  const TrustOptions& trust = options.trust;
  auto judge = [&](WindowRecord& r, double sd_deg, double residual_rms, double second_minimum_cost,
                   double second_minimum_angle_deg) {
    const AxisTrust t = judge_axis(r.model, r.axis == AnatomicalAxis::femur_flexion, relative_rate, r.identifiable,
                                   sd_deg, residual_rms, aligned.gyro_noise_rad_s, r.cost, second_minimum_cost,
                                   second_minimum_angle_deg, trust);
    r.axis_sd_deg = t.axis_sd_deg;
    r.residual_ratio = t.residual_ratio;
    r.second_minimum_ratio = t.second_minimum_ratio;
    r.second_minimum_angle_deg = second_minimum_angle_deg;
    r.trust = t.trust;
    // Without motion there is nothing to estimate: the row has no axis. That is the window's verdict, or the
    // model's own finding that it had no (relative) motion to fit.
    if (r.trust == Trust::no_motion || model_found_no_motion(r.termination)) {
      r.trust = Trust::no_motion;
      clear_axis(r);
    }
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


// A marker-free study (Study::optical false): per trial, the IMU-only path (pipeline/imu_only.h) at the study's
// windows, with its models, low-pass, model and trust options. Eq. (2) always runs: the relative orientation the
// other models need is built from its axes. There is no truth: the rows carry axes in sensor frames, no errors.
PipelineResult run_marker_free(const Study& study, const PipelineOptions& options, const PipelineRunOptions& run) {
  PipelineResult result;
  result.truth = false;
  std::vector<ModelKind> relative;
  for (ModelKind m : study.models) {
    if (m == ModelKind::knee_2dof)
      throw InputError(
          "models: knee_2dof is not available in a marker-free study: the IMU-only relative orientation comes from "
          "the hinge constraint (orientation/hinge_heading.h), which a 2-DoF fit on it would only repeat");
    if (m != ModelKind::hinge_norm) relative.push_back(m);
  }
  if (options.hinge.accelerometer_weight > 0.0)
    throw InputError("pipeline.hinge.accelerometer_weight: the accelerometer term is not used by the marker-free "
                     "path; set it to 0");
  const auto t0 = Clock::now();
  std::vector<std::vector<int>> starts(study.trials.size());
  for (std::size_t i = 0; i < study.trials.size(); ++i) {
    const Trial& trial = study.trials[i];
    require(trial.imu_tibia.gyr_rad_s.rows() == trial.imu_femur.gyr_rad_s.rows() &&
                trial.imu_femur.acc_m_s2.rows() == trial.imu_femur.gyr_rad_s.rows() &&
                trial.imu_tibia.acc_m_s2.rows() == trial.imu_femur.gyr_rad_s.rows(),
            fmt::format("trial {}: the two IMU recordings differ in length (the orientation filter needs both "
                        "gyroscope and accelerometer at every sample)",
                        trial.info.id));
    starts[i] = model_window_starts(study.windows, trial, study.sample_rate_hz, options.models.lowpass_hz,
                                    options.models.lowpass_order);
  }
  std::vector<ImuOnlyResult> per_trial(study.trials.size());
  parallel_for(study.trials.size(), run.jobs, [&](std::size_t i) {
    const Trial& trial = study.trials[i];
    ImuOnlyOptions o;
    o.window_length = study.windows.length;
    o.windows = ImuOnlyWindows::given;
    o.starts = starts[i];
    o.lowpass_hz = options.models.lowpass_hz;
    o.lowpass_order = options.models.lowpass_order;
    o.hinge = options.hinge;
    o.two_axes = options.two_axes;
    o.relative_models = relative;
    o.trust = options.trust;
    o.tibia_sign = options.angles.tibia_sign;
    o.flexion_sign = options.angles.flexion_sign;
    o.flexion_fusion = false;  // the cross-check is estimate's (results/angles.csv has a fixed header)
    try {
      per_trial[i] = estimate_imu_only(trial.imu_femur, trial.imu_tibia, study.sample_rate_hz, o);
    } catch (const std::invalid_argument& e) {
      throw InputError(fmt::format("trial {}: {}", trial.info.id, e.what()));
    }
  });

  for (std::size_t i = 0; i < study.trials.size(); ++i) {
    const Trial& trial = study.trials[i];
    ImuOnlyResult& r = per_trial[i];
    if (starts[i].empty())
      result.flagged.push_back({trial.info.id, 0, "", "",
                                fmt::format("no active window: no {} samples with both gyroscopes at {} rad/s or more "
                                            "for {:.0f} % of them",
                                            study.windows.length, study.windows.active_min_rate_rad_s,
                                            100.0 * study.windows.active_fraction)});
    TrialTracking tt;
    tt.trial = trial.info.id;
    tt.samples = static_cast<int>(trial.imu_femur.gyr_rad_s.rows());
    tt.gyro_noise_femur_rad_s = tt.gyro_noise_tibia_rad_s = r.gyro_noise_rad_s;
    tt.gyro_noise_source_femur = tt.gyro_noise_source_tibia = r.gyro_noise_source;
    result.tracking.push_back(tt);

    for (const ImuOnlyModel& m : r.models) {
      const bool two_axes_of = m.model == ModelKind::two_axes || m.model == ModelKind::two_axes_pca;
      for (const ImuOnlyWindow& w : m.windows) {
        for (AnatomicalAxis axis : {AnatomicalAxis::femur_flexion, AnatomicalAxis::tibia_rotation}) {
          if (axis == AnatomicalAxis::tibia_rotation && !two_axes_of) continue;  // as in the marker-based rows
          const bool femur = axis == AnatomicalAxis::femur_flexion;
          WindowRecord rec = record_of(i, trial, w.window, static_cast<int>(w.start), m.model, axis);
          clear_axis(rec);  // no truth: no errors
          rec.axis_in_sensor = femur ? w.axis_femur_in_sensor : w.axis_tibia_in_sensor;
          rec.cost = w.cost;
          rec.iterations = w.iterations;
          rec.converged = w.converged;
          rec.identifiable = femur ? w.identifiable : w.tibia_identifiable;
          rec.termination = w.termination;
          rec.samples_used = w.samples_used;
          const AxisTrust& t = femur ? w.femur_trust : w.tibia_trust;
          rec.axis_sd_deg = t.axis_sd_deg;
          rec.residual_ratio = t.residual_ratio;
          rec.second_minimum_ratio = t.second_minimum_ratio;
          // Eq. (2) without motion; a relative model where the heading was not known: not fitted.
          rec.trust = w.moving ? t.trust : (m.model == ModelKind::hinge_norm ? Trust::no_motion : Trust::not_fitted);
          if (rec.trust == Trust::no_motion || rec.trust == Trust::not_fitted)
            rec.axis_in_sensor.setConstant(std::numeric_limits<double>::quiet_NaN());
          if (w.moving && (!rec.converged || !rec.identifiable))
            result.flagged.push_back({trial.info.id, w.window, to_string(m.model), to_string(axis),
                                      fmt::format("{}{}", rec.converged ? "" : "not converged; ", w.termination)});
          result.windows.push_back(std::move(rec));
        }
      }
      for (AnatomicalAxis axis : {AnatomicalAxis::femur_flexion, AnatomicalAxis::tibia_rotation}) {
        const bool femur = axis == AnatomicalAxis::femur_flexion;
        const AxisConsensusResult& c = femur ? m.femur : m.tibia;
        ConsensusRecord cr;
        cr.trial = trial.info.id;
        cr.model = m.model;
        cr.axis = axis;
        cr.axis_in_sensor = c.axis;
        cr.windows_used = c.windows_used;
        cr.windows_ok = femur ? m.windows_ok_femur : m.windows_ok_tibia;
        cr.trusted = femur ? m.femur_trusted : m.tibia_trusted;
        cr.spread_median_deg = c.median_angle_deg;
        cr.spread_p90_deg = c.p90_angle_deg;
        cr.agreement_deg = femur ? m.agreement_femur_deg : m.agreement_tibia_deg;
        if (!c.found)
          result.flagged.push_back({trial.info.id, 0, to_string(m.model), to_string(axis),
                                    "no consensus axis: no window gave an axis"});
        result.consensus.push_back(cr);
      }
    }
    TrialImuOnly s;
    s.trial = trial.info.id;
    s.tibia_sign = r.consensus_sign;
    s.sign_ambiguous = r.sign_ambiguous;
    s.sign_rule = r.sign_rule;
    s.sign_residual_plus_rad_s = r.sign_residual_rad_s[0];
    s.sign_residual_minus_rad_s = r.sign_residual_rad_s[1];
    s.flexion_sign = r.flexion_sign;
    s.windows_without_motion = r.windows_without_motion;
    s.gyro_noise_rad_s = r.gyro_noise_rad_s;
    s.gyro_noise_source = r.gyro_noise_source;
    for (double v : r.flexion_deg)
      if (std::isfinite(v)) {
        s.flexion_min_deg = std::isfinite(s.flexion_min_deg) ? std::min(s.flexion_min_deg, v) : v;
        s.flexion_max_deg = std::isfinite(s.flexion_max_deg) ? std::max(s.flexion_max_deg, v) : v;
      }
    if (s.sign_ambiguous)
      result.flagged.push_back({trial.info.id, 0, "", "",
                                fmt::format("tibia axis sign ambiguous (off-axis residuals {:.3g} and {:.3g} rad/s): the "
                                            "relative heading and the flexion angle may be mirrored",
                                            s.sign_residual_plus_rad_s, s.sign_residual_minus_rad_s)});
    if (options.angles.enabled) {
      // angles.csv of a marker-free study: the IMU-only flexion; no optical angles, no comparison.
      TrialKneeAngles a;
      a.trial = trial.info.id;
      a.time_s.assign(trial.imu_femur.time_s.data(), trial.imu_femur.time_s.data() + trial.imu_femur.time_s.size());
      a.imu_flexion_deg = r.flexion_deg;
      const std::vector<double> none(r.flexion_deg.size(), std::numeric_limits<double>::quiet_NaN());
      a.optical = {none, none, none};
      a.imu_flexion_sign = r.flexion_sign;
      a.imu_tibia_sign_ambiguous = r.sign_ambiguous;
      a.imu_windows_used = r.hinge_norm().femur.windows_used;
      a.imu_note = "no markers: no optical angles to compare with";
      result.knee_angles.push_back(std::move(a));
    }
    s.flexion_deg = std::move(r.flexion_deg);
    result.imu_only.push_back(std::move(s));
  }
  if (result.windows.empty())
    throw InputError(fmt::format("no trial of the study has a window ({} active samples needed per window)",
                                 study.windows.length));
  result.timings.push_back({"imu_only", seconds_since(t0)});
  return result;
}

// run_pipeline's body; `release` (the same object as `study`, or null) has each trial's markers emptied once the
// trial is tracked. Nothing after the tracking reads study.trials[i].markers.
PipelineResult run_pipeline_impl(const Study& study, const PipelineOptions& options, const PipelineRunOptions& run,
                                 Study* release) {
  options.validate();
  if (options.models.lowpass_hz > 0.0)
    LowPassOptions{options.models.lowpass_hz, options.models.lowpass_order}.validate(study.sample_rate_hz);
  if (!study.optical) {
    require(!study.trials.empty(), "study has no trials");
    return run_marker_free(study, options, run);
  }
  require(!study.trials.empty(), "study has no trials");
  const WindowSpec& windows = study.windows;
  require(windows.length > 0 && windows.offset >= 0 &&
              (windows.count > 0 || (windows.placement == WindowPlacement::active && windows.count == 0)),
          "windows need length > 0, count > 0 (0 allowed for active windows: no limit) and offset >= 0");
  const int needed = windows.offset + windows.count * windows.length;
  for (const Trial& trial : study.trials) {
    const auto n = trial.imu_femur.gyr_rad_s.rows();
    if (windows.placement == WindowPlacement::consecutive && n < needed)
      throw InputError(fmt::format("trial {}: {} samples, but {} windows of {} from sample {} need {}", trial.info.id,
                                   n, windows.count, windows.length, windows.offset, needed));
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
  std::vector<ClockOffsetResult> clock_offsets(study.trials.size());
  parallel_for(study.trials.size(), run.jobs, [&](std::size_t i) {
    tracked[i] = track_trial(study.trials[i], study.specimen, options);
    if (release) release->trials[i].markers = MarkerRecording();  // move-assigned: the old arrays are freed
    if (run.check_plausibility && study.trials[i].imu_femur.gyr_rad_s.rows() >= 2)
      clock_offsets[i] = residual_clock_offset(study.trials[i], tracked[i], study.sample_rate_hz);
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
    for (int c : tracked[i].femur.outlier_samples) tt.outlier_marker_samples += c;
    for (int c : tracked[i].tibia.outlier_samples) tt.outlier_marker_samples += c;
    tt.rejected_frames_femur = tracked[i].femur.rejected_frames;
    tt.rejected_frames_tibia = tracked[i].tibia.rejected_frames;
    if (tt.outlier_marker_samples > 0 || tt.rejected_frames_femur > 0 || tt.rejected_frames_tibia > 0)
      result.flagged.push_back(
          {tt.trial, 0, "", "",
           fmt::format("cluster fits beyond tracking.max_fit_rms_mm ({:g} mm): {} femur and {} tibia frames left out "
                       "(invalid), {} marker samples left out of frames fitted without them (a swapped, ghost or "
                       "jumping marker)",
                       options.tracking.max_fit_rms_mm, tt.rejected_frames_femur, tt.rejected_frames_tibia,
                       tt.outlier_marker_samples)});
    tt.turn_ratio_femur = imu_to_cluster_rate_ratio(study.trials[i].imu_femur.gyr_rad_s,
                                                    tracked[i].femur.lab_from_ct_rotation, tracked[i].femur.valid,
                                                    study.sample_rate_hz);
    tt.turn_ratio_tibia = imu_to_cluster_rate_ratio(study.trials[i].imu_tibia.gyr_rad_s,
                                                    tracked[i].tibia.lab_from_ct_rotation, tracked[i].tibia.valid,
                                                    study.sample_rate_hz);
    for (const auto& [bone, ratio] : {std::pair{"femur", tt.turn_ratio_femur}, std::pair{"tibia", tt.turn_ratio_tibia}})
      if (run.check_plausibility && std::isfinite(ratio) &&
          !(ratio <= kMaxImuToClusterRateRatio && ratio >= 1.0 / kMaxImuToClusterRateRatio))
        throw InputError(fmt::format(
            "trial {}: the {} IMU turns {:.3g} times as far as its cluster (RMS over {:g}-s lags of its rate times "
            "dt against the markers' rotation), expected about 1 for an IMU on that bone, at most {:g} times either "
            "way: check the gyroscope's unit (units.gyroscope in study.yaml, or the file's own; deg/s read as rad/s "
            "gives 57.3, rad/s read as deg/s 0.0175) and that the IMU file is this bone's",
            tt.trial, bone, ratio, kRateCheckLag_s, kMaxImuToClusterRateRatio));
    if (run.check_plausibility) {
      const std::string knee = knee_orientation_problem(tracked[i], frames, study.specimen.side);
      if (!knee.empty()) throw InputError(fmt::format("trial {}: {} in specimen.yaml", tt.trial, knee));
    }
    if (run.check_plausibility && clock_offsets[i].lags_evaluated > 0 &&
        std::isfinite(clock_offsets[i].peak_correlation)) {
      tt.clock_offset_peak_correlation = clock_offsets[i].peak_correlation;
      if (tt.clock_offset_peak_correlation < ClockOffsetOptions{}.min_peak_correlation)
        result.flagged.push_back(
            {tt.trial, 0, "", "",
             fmt::format("IMU and marker recordings do not show the same motion: the gyroscopes' rate norms "
                         "correlate with the clusters' at most {:.2f} within +-{:g} s of the declared sync (a "
                         "trial's own recordings: 0.93-0.99 on the sample study; below {:g}): check that the IMU and "
                         "marker files are this trial's, and the sync",
                         tt.clock_offset_peak_correlation, kResidualClockOffsetRange_s,
                         ClockOffsetOptions{}.min_peak_correlation)});
    }
    if (clock_offsets[i].found) {
      tt.clock_offset_in_data_s = clock_offsets[i].offset_s;
      if (std::abs(tt.clock_offset_in_data_s) > kMaxResidualClockOffset_s)
        result.flagged.push_back(
            {tt.trial, 0, "", "",
             fmt::format("IMU and marker recordings {:.3f} s out of step after the declared sync (the markers' "
                         "rotation rate matches the gyroscopes' best {:.3f} s {}, correlation {:.2f}; more than "
                         "{:g} s): a latency the sync does not remove, or a wrong sync offset_s; `sync: estimate` "
                         "in study.yaml finds it from the data",
                         std::abs(tt.clock_offset_in_data_s), std::abs(tt.clock_offset_in_data_s),
                         tt.clock_offset_in_data_s > 0.0 ? "later" : "earlier", tt.clock_offset_peak_correlation,
                         kMaxResidualClockOffset_s)});
    }
    result.tracking.push_back(tt);
    // The later stages need only each track's rotations and validity (memory per trial).
    for (ClusterTrack* track : {&tracked[i].femur, &tracked[i].tibia}) {
      Series3().swap(track->lab_from_ct_translation);
      Eigen::VectorXd().swap(track->fit_rms_m);
    }
  }
  result.timings.push_back({"cluster_tracking", seconds_since(t0)});

  t0 = Clock::now();
  // One bone after the other (not in parallel): half the memory at the alignment's peak.
  const BoneAlignment femur_alignment = align_bone(study, tracked, Bone::femur, options, run.jobs);
  const BoneAlignment tibia_alignment = align_bone(study, tracked, Bone::tibia, options, run.jobs);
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
  for (const auto* bone_alignment : {&femur_alignment, &tibia_alignment}) {
    const Bone bone = bone_alignment == &femur_alignment ? Bone::femur : Bone::tibia;
    if (run.check_plausibility && options.alignment_mode == AlignmentMode::pooled)
      check_mounting(study, *bone_alignment, bone, run.max_trial_alignment_spread_deg);
    flag_alignment_residuals(study, *bone_alignment, bone, result.flagged);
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
    const GyroNoiseLevel femur_noise =
        gyro_noise_level(study.trials[i].imu_femur.gyr_rad_s, study.sample_rate_hz, options.trust);
    const GyroNoiseLevel tibia_noise =
        gyro_noise_level(study.trials[i].imu_tibia.gyr_rad_s, study.sample_rate_hz, options.trust);
    aligned[i].gyro_noise_rad_s =
        std::sqrt(0.5 * (femur_noise.sd_rad_s * femur_noise.sd_rad_s + tibia_noise.sd_rad_s * tibia_noise.sd_rad_s));
    result.tracking[i].gyro_noise_femur_rad_s = femur_noise.sd_rad_s;
    result.tracking[i].gyro_noise_tibia_rad_s = tibia_noise.sd_rad_s;
    result.tracking[i].gyro_noise_source_femur = femur_noise.source;
    result.tracking[i].gyro_noise_source_tibia = tibia_noise.source;
    const double gravity_deg =
        gravity_angle_femur_to_tibia_deg(study.trials[i], tracked[i], aligned[i].femur_ct_from_sensor,
                                         aligned[i].tibia_ct_from_sensor, study.sample_rate_hz);
    result.tracking[i].gravity_angle_femur_to_tibia_deg = gravity_deg;
    if (run.check_plausibility && gravity_deg > kMaxGravityAngle_deg)
      throw InputError(fmt::format(
          "trial {}: in the lab frame (each sample turned by its cluster's pose and the sensor-to-cluster "
          "alignment), the femur and tibia accelerometers find gravity {:.1f} deg apart (their mean specific "
          "forces), where both IMUs measure the same gravity (expected within {:g} deg): one accelerometer has the "
          "opposite sign (x, y and z negated, gravity's direction instead of the specific force; check the device's "
          "convention or the export), or its axes are not its gyroscope's",
          study.trials[i].info.id, gravity_deg, kMaxGravityAngle_deg));
  }
  result.timings.push_back({"sensor_alignment", seconds_since(t0)});

  t0 = Clock::now();
  std::vector<WindowTask> tasks;
  std::vector<std::vector<int>> trial_starts(study.trials.size());
  for (std::size_t i = 0; i < study.trials.size(); ++i) {
    trial_starts[i] = model_window_starts(windows, study.trials[i], study.sample_rate_hz, options.models.lowpass_hz,
                                          options.models.lowpass_order);
    const std::vector<int>& starts = trial_starts[i];
    if (starts.empty())
      result.flagged.push_back({study.trials[i].info.id, 0, "", "",
                                fmt::format("no active window: no {} samples with both gyroscopes at {} rad/s or more "
                                            "for {:.0f} % of them",
                                            windows.length, windows.active_min_rate_rad_s,
                                            100.0 * windows.active_fraction)});
    for (std::size_t w = 0; w < starts.size(); ++w) tasks.push_back({i, static_cast<int>(w) + 1, starts[w]});
  }
  if (tasks.empty())
    throw InputError(fmt::format("no trial of the study has a window ({} active samples needed per window)",
                                 windows.length));
  const bool use_accelerometers = options.hinge.accelerometer_weight > 0.0;
  std::vector<ModelSignals> signals(study.trials.size());
  parallel_for(study.trials.size(), run.jobs, [&](std::size_t i) {
    signals[i] = ModelSignals(study.trials[i], study.sample_rate_hz, options.models, use_accelerometers);
  });
  std::vector<WindowOutput> outputs(tasks.size());
  parallel_for(tasks.size(), run.jobs, [&](std::size_t k) {
    const WindowTask& task = tasks[k];
    outputs[k] = run_window(task, study, tracked[task.trial], aligned[task.trial], signals[task.trial], frames,
                            options);
  });
  for (auto& o : outputs) {
    for (auto& r : o.records) result.windows.push_back(std::move(r));
    for (auto& f : o.flags) result.flagged.push_back(std::move(f));
  }
  // The study-level consistency of each model's axes (the sensors stay mounted for the whole study). A marker-free
  // study has its per-trial consensus instead (pipeline/imu_only.h), built from the windows' own verdicts.
  apply_consensus_check(result.windows, options.trust);
  result.timings.push_back({"models_and_evaluation", seconds_since(t0)});

  // Knee angles per sample: optical Grood & Suntay from the tracked rotations, and the IMU-only path on the raw IMUs.
  if (options.angles.enabled) {
    t0 = Clock::now();
    result.knee_angles.resize(study.trials.size());
    parallel_for(study.trials.size(), run.jobs, [&](std::size_t i) {
      // The IMU-only path in the study's windows, with the models' low-pass: what a marker-free study would do.
      KneeAngleOptions angle_options;
      angle_options.window_length = study.windows.length;
      angle_options.lowpass_hz = options.models.lowpass_hz;
      angle_options.lowpass_order = options.models.lowpass_order;
      angle_options.tibia_sign = options.angles.tibia_sign;
      angle_options.flexion_sign = options.angles.flexion_sign;
      angle_options.window_starts = trial_starts[i];
      const TrackedTrial& t = tracked[i];
      result.knee_angles[i] = trial_knee_angles(study.trials[i], t.femur.lab_from_ct_rotation, t.femur.valid,
                                                t.tibia.lab_from_ct_rotation, t.tibia.valid, frames,
                                                study.specimen.side, study.sample_rate_hz, angle_options);
    });
    result.timings.push_back({"knee_angles", seconds_since(t0)});
  }
  return result;
}

}  // namespace

PipelineResult run_pipeline(const Study& study, const PipelineOptions& options, const PipelineRunOptions& run) {
  return run_pipeline_impl(study, options, run, nullptr);
}

PipelineResult run_pipeline_releasing_markers(Study& study, const PipelineOptions& options,
                                              const PipelineRunOptions& run) {
  return run_pipeline_impl(study, options, run, &study);
}

}  // namespace imualign
