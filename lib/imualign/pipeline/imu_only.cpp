#include "imualign/pipeline/imu_only.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <tuple>

#include "imualign/core/butterworth.h"
#include "imualign/core/physical_limits.h"
#include "imualign/models/axis_uncertainty.h"
#include "imualign/models/block_bootstrap.h"
#include "imualign/models/hinge_accelerometer.h"
#include "imualign/models/knee_2dof.h"
#include "imualign/models/two_axes_uncertainty.h"
#include "imualign/pipeline/model_lowpass.h"
#include "imualign/core/numeric_constants.h"

namespace imualign {
namespace {

/// A window's relative models need the relative orientation on at least this fraction of its samples (as the
/// marker-based path needs valid optical frames on half a window, pipeline.cpp kMinValidFraction).
constexpr double kMinRelativeFraction = 0.5;

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

/// Sign-free angle between two axes, deg.
double line_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::min(angle_deg(a, b), angle_deg(-a, b));
}

/// RMS of |omega| over the rows: a window below min_rate_rad_s on both bones has no motion to fit.
double rate_rms(const Series3& w) {
  return w.rows() > 0 ? std::sqrt(w.rowwise().squaredNorm().sum() / static_cast<double>(w.rows())) : 0.0;
}

Series3 rows_of(const Series3& w, const std::vector<Eigen::Index>& rows) {
  Series3 out(static_cast<Eigen::Index>(rows.size()), 3);
  for (std::size_t i = 0; i < rows.size(); ++i) out.row(static_cast<Eigen::Index>(i)) = w.row(rows[i]);
  return out;
}

/// The relative orientation of the whole recording, R^{S_T S_F} per sample, from one heading estimate.
struct RelativeOrientation {
  RotationSeries tibia_sensor_from_femur_sensor;
  ValidMask valid;
};

RelativeOrientation relative_of(const HingeHeadingResult& h) {
  RelativeOrientation r;
  r.tibia_sensor_from_femur_sensor.resize(h.femur_from_tibia.size());
  for (std::size_t i = 0; i < h.femur_from_tibia.size(); ++i)
    r.tibia_sensor_from_femur_sensor[i] = h.femur_from_tibia[i].conjugate();
  r.valid = h.valid;
  return r;
}

/// The samples of [start, start + length) that the relative models can use: both gyroscopes finite and R known.
std::vector<Eigen::Index> relative_rows(const std::vector<Eigen::Index>& finite, const RelativeOrientation& rel) {
  std::vector<Eigen::Index> out;
  out.reserve(finite.size());
  for (Eigen::Index k : finite)
    if (rel.valid[static_cast<std::size_t>(k)]) out.push_back(k);
  return out;
}

RotationSeries rotations_of(const RelativeOrientation& rel, const std::vector<Eigen::Index>& rows) {
  RotationSeries out(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) out[i] = rel.tibia_sensor_from_femur_sensor[static_cast<std::size_t>(rows[i])];
  return out;
}

/// Combines the windows' axes: of those whose verdict is ok, else (trusted = false) of the identifiable ones.
void combine(ImuOnlyModel& m, const AxisConsensusOptions& options) {
  for (bool femur : {true, false}) {
    std::vector<Eigen::Vector3d> ok, identifiable;
    for (const ImuOnlyWindow& w : m.windows) {
      const bool id = femur ? w.identifiable : w.tibia_identifiable;
      const Trust t = femur ? w.femur_trust.trust : w.tibia_trust.trust;
      const Eigen::Vector3d& a = femur ? w.axis_femur_in_sensor : w.axis_tibia_in_sensor;
      if (!id || !a.allFinite()) continue;
      identifiable.push_back(a);
      if (t == Trust::ok) ok.push_back(a);
    }
    const bool trusted = !ok.empty();
    AxisConsensusResult c = axis_consensus(trusted ? ok : identifiable, options);
    (femur ? m.femur : m.tibia) = c;
    (femur ? m.femur_trusted : m.tibia_trusted) = trusted;
    (femur ? m.windows_ok_femur : m.windows_ok_tibia) = static_cast<int>(ok.size());
    for (ImuOnlyWindow& w : m.windows) {
      const bool id = femur ? w.identifiable : w.tibia_identifiable;
      const Trust t = femur ? w.femur_trust.trust : w.tibia_trust.trust;
      const Eigen::Vector3d& a = femur ? w.axis_femur_in_sensor : w.axis_tibia_in_sensor;
      const bool used = id && a.allFinite() && (!trusted || t == Trust::ok);
      (femur ? w.used_femur : w.used_tibia) = used;
      (femur ? w.angle_to_consensus_femur_deg : w.angle_to_consensus_tibia_deg) =
          c.found && id && a.allFinite() ? line_angle_deg(a, c.axis) : kNaN;
    }
  }
}

/// How far a flexion series (rad, relative to its reference sample) goes each way from it: the 99th percentile
/// above and the 1st percentile below (robust to a few spikes), both >= 0; NaN when there is no finite sample.
struct Excursions {
  double up_rad = kNaN, down_rad = kNaN;
  double minor() const { return std::min(up_rad, down_rad); }
};
Excursions excursions_of(const std::vector<double>& angle_rad) {
  std::vector<double> v;
  for (double a : angle_rad)
    if (std::isfinite(a)) v.push_back(a);
  Excursions e;
  if (v.empty()) return e;
  // The two order statistics by selection, not a sort of the whole trial (the same values: nth_element places
  // exactly the element a sort would put there).
  const auto order_statistic = [&v](std::size_t k) {
    std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(k), v.end());
    return v[k];
  };
  e.up_rad = std::max(0.0, order_statistic((v.size() - 1) * 99 / 100));
  e.down_rad = std::max(0.0, -order_statistic((v.size() - 1) / 100));
  return e;
}

/// A knee bends one way from extension. With the wrong tibia sign the relative orientation is mirrored (the heading
/// turned by pi) and the angle about j_F swings both ways by similar amounts: on the real walking recording of
/// docs/imu-only.md, -59 to +76 deg against -4 to +69 deg for the other sign. The sign whose smaller excursion is
/// below this fraction of the other's is taken when the residual rule cannot tell.
constexpr double kOneSidedRatio = 0.5;
/// Off-axis residuals this factor apart decide the sign even against the one-sided range: the mirrored relative
/// orientation is then plainly inconsistent with a hinge (on the phantom hinge the factor is about 200; on real
/// gait the two are within 3-11 % of each other).
constexpr double kDecisiveResidualRatio = 2.0;

/// A hinge model's own diagnostics into its window row.
void take_hinge_fit(ImuOnlyWindow& win, const HingeResult& h) {
  win.identifiable = win.tibia_identifiable = h.identifiable;
  win.termination = h.termination;
  win.cost = h.final_cost;
  win.iterations = h.iterations;
  win.converged = h.converged;
  win.samples_used = h.samples_used;
}

/// Everything a window needs, fixed before the models run.
struct WindowSamples {
  long start = 0;
  std::vector<Eigen::Index> finite;  ///< samples where both model gyroscopes are finite
};

/// One relative model (Eq. 3, two_axes, two_axes_pca) in every window, on one relative orientation.
ImuOnlyModel run_relative_model(ModelKind model, const std::vector<WindowSamples>& windows, const Series3& w_f,
                                const Series3& w_t, const RelativeOrientation& rel, double gyro_noise_rad_s,
                                int window_length, const ImuOnlyOptions& options) {
  ImuOnlyModel m;
  m.model = model;
  BlockBootstrapOptions bootstrap;
  bootstrap.block_size = options.two_axes.block_size;
  bootstrap.replicates = options.trust.bootstrap_replicates;
  bootstrap.seed = static_cast<std::uint64_t>(options.trust.bootstrap_seed);
  for (std::size_t i = 0; i < windows.size(); ++i) {
    ImuOnlyWindow win;
    win.window = static_cast<int>(i) + 1;
    win.start = windows[i].start;
    const std::vector<Eigen::Index> rows = relative_rows(windows[i].finite, rel);
    win.moving = static_cast<double>(rows.size()) >= kMinRelativeFraction * window_length;
    if (!win.moving) {
      win.termination = "no relative orientation over half the window (heading not known): not fitted";
      win.relative_rate_rad_s = kNaN;
      m.windows.push_back(win);
      continue;
    }
    const Series3 a = rows_of(w_f, rows), b = rows_of(w_t, rows);
    const RotationSeries r = rotations_of(rel, rows);
    win.relative_rate_rad_s = relative_rate_rms(a, b, r);
    if (model == ModelKind::hinge_rotation) {
      const HingeResult h = estimate_hinge_rotation(a, b, r, options.hinge);
      take_hinge_fit(win, h);
      win.axis_femur_in_sensor = h.axis_femur_in_sensor;
      win.axis_tibia_in_sensor = h.axis_tibia_in_sensor;
      const double variance = residual_variance(h.final_cost, h.residual_rows);
      win.femur_trust = judge_axis(model, true, win.relative_rate_rad_s, h.identifiable,
                                   axis_sd_deg(h.normal_matrix, true, variance), h.residual_rms, gyro_noise_rad_s,
                                   h.final_cost, h.second_minimum_cost, h.second_minimum_angle_deg, options.trust);
      win.tibia_trust = win.femur_trust;
      win.tibia_trust.axis_sd_deg = axis_sd_deg(h.normal_matrix, false, variance);
      if (!std::isfinite(win.tibia_trust.axis_sd_deg)) win.tibia_trust.axis_sd_deg = kMaxAxisSdDeg;
    } else {
      const bool batch = model == ModelKind::two_axes_pca;
      const TwoAxesResult t = batch ? estimate_two_axes_pca(a, b, r, options.two_axes)
                                    : estimate_two_axes(a, b, r, options.two_axes);
      win.identifiable = t.femur_axis_identifiable;
      win.tibia_identifiable = t.tibia_axis_identifiable;
      win.termination = t.termination;
      win.cost = t.final_cost;
      win.iterations = t.iterations;
      win.converged = batch ? t.femur_axis_identifiable : t.converged;  // the batch estimate is closed-form
      win.samples_used = t.samples_used;
      win.axis_femur_in_sensor = t.axis_femur_in_sensor;
      win.axis_tibia_in_sensor = t.axis_tibia_in_sensor;
      const TwoAxesSpread spread = two_axes_bootstrap_spread(a, b, r, t, batch, options.two_axes, bootstrap);
      // The 2-DoF residual omega_r . n at the model's own l and k: its residual ratio (pipeline.cpp does the same).
      Eigen::Matrix4d jtj;
      Eigen::Vector4d jte;
      const double cost = knee_2dof_normal_equations(a, b, r, t.axis_femur_in_sensor, t.axis_tibia_in_sensor, jtj,
                                                     jte);
      const double rms = std::sqrt(2.0 * cost / static_cast<double>(rows.size()));
      win.femur_trust = judge_axis(model, true, win.relative_rate_rad_s, win.identifiable, spread.femur_sd_deg, rms,
                                   gyro_noise_rad_s, 0.0, kNaN, kNaN, options.trust);
      win.tibia_trust = judge_axis(model, false, win.relative_rate_rad_s, win.tibia_identifiable, spread.tibia_sd_deg,
                                   rms, gyro_noise_rad_s, 0.0, kNaN, kNaN, options.trust);
    }
    if (!win.identifiable) win.axis_femur_in_sensor.setConstant(kNaN);
    if (!win.tibia_identifiable) win.axis_tibia_in_sensor.setConstant(kNaN);
    m.windows.push_back(win);
  }
  combine(m, options.consensus);
  return m;
}

}  // namespace

std::string to_string(ImuOnlyWindows v) {
  switch (v) {
    case ImuOnlyWindows::consecutive: return "consecutive";
    case ImuOnlyWindows::active: return "active";
    case ImuOnlyWindows::given: return "given";
  }
  return "?";
}

const ImuOnlyModel* ImuOnlyResult::find(ModelKind model) const {
  for (const ImuOnlyModel& m : models)
    if (m.model == model) return &m;
  return nullptr;
}

void ImuOnlyOptions::validate(double sample_rate_hz) const {
  if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz))
    throw std::invalid_argument(
        fmt::format("estimate_imu_only: sample_rate_hz must be positive and finite, got {}", sample_rate_hz));
  if (windows != ImuOnlyWindows::consecutive && windows != ImuOnlyWindows::active && windows != ImuOnlyWindows::given)
    throw std::invalid_argument(fmt::format("ImuOnlyOptions: windows must be consecutive, active or given, got {}",
                                            static_cast<int>(windows)));
  if (window_length < 10)
    throw std::invalid_argument(fmt::format("ImuOnlyOptions: window_length must be at least 10, got {}", window_length));
  if (lowpass_hz < 0.0 || !std::isfinite(lowpass_hz) || (lowpass_hz > 0.0 && !(lowpass_hz < 0.5 * sample_rate_hz)))
    throw std::invalid_argument(
        fmt::format("ImuOnlyOptions: lowpass_hz must be 0 (off) or below fs/2 = {} Hz, got {}", 0.5 * sample_rate_hz,
                    lowpass_hz));
  if (lowpass_hz > 0.0 && (lowpass_order < 1 || lowpass_order > 8))  // butterworth.h's range
    throw std::invalid_argument(
        fmt::format("ImuOnlyOptions: lowpass_order must be in [1, 8] with the low-pass on, got {}", lowpass_order));
  if (tibia_sign < -1 || tibia_sign > 1)
    throw std::invalid_argument(fmt::format("ImuOnlyOptions: tibia_sign must be -1, 0 or +1, got {}", tibia_sign));
  if (!(sign_margin >= 0.0 && sign_margin < 1.0))
    throw std::invalid_argument(fmt::format("ImuOnlyOptions: sign_margin must be in [0, 1), got {}", sign_margin));
  if (flexion_sign < -1 || flexion_sign > 1)
    throw std::invalid_argument(fmt::format("ImuOnlyOptions: flexion_sign must be -1, 0 or +1, got {}", flexion_sign));
  if (heading_passes < 1 || heading_passes > 2)
    throw std::invalid_argument(fmt::format("ImuOnlyOptions: heading_passes must be 1 or 2, got {}", heading_passes));
  for (ModelKind m : relative_models)
    if (m != ModelKind::hinge_rotation && m != ModelKind::two_axes && m != ModelKind::two_axes_pca)
      throw std::invalid_argument(fmt::format(
          "ImuOnlyOptions: relative_models may hold hinge_rotation, two_axes and two_axes_pca, got {}", to_string(m)));
  if (!(fusion_accelerometer_weight > 0.0) || !std::isfinite(fusion_accelerometer_weight))
    throw std::invalid_argument(fmt::format("ImuOnlyOptions: fusion_accelerometer_weight must be positive, got {}",
                                            fusion_accelerometer_weight));
  fusion.validate();
  ActiveWindowOptions a = active;
  a.length = window_length;
  a.validate();
  hinge.validate();
  two_axes.validate();
  trust.validate();
  consensus.validate();
  orientation.validate(sample_rate_hz);
  heading.validate(sample_rate_hz);
}

ImuOnlyResult estimate_imu_only(const ImuRecording& femur, const ImuRecording& tibia, double sample_rate_hz,
                                const ImuOnlyOptions& options) {
  options.validate(sample_rate_hz);
  const Eigen::Index n = femur.gyr_rad_s.rows();
  if (tibia.gyr_rad_s.rows() != n || femur.acc_m_s2.rows() != n || tibia.acc_m_s2.rows() != n)
    throw std::invalid_argument(fmt::format(
        "estimate_imu_only: the two recordings must have the same samples, got femur gyr_rad_s {}, acc_m_s2 {}; "
        "tibia gyr_rad_s {}, acc_m_s2 {} rows",
        n, femur.acc_m_s2.rows(), tibia.gyr_rad_s.rows(), tibia.acc_m_s2.rows()));
  // NaN samples are gaps; a reading no IMU records (+-Inf, a corrupt 1e150) is refused here, by its recording's
  // name, before it moves an axis, the orientation or the flexion.
  for (const auto& [series, quantity, name] :
       {std::tuple{&femur.gyr_rad_s, ImuQuantity::gyroscope, "femur.gyr_rad_s"},
        std::tuple{&femur.acc_m_s2, ImuQuantity::accelerometer, "femur.acc_m_s2"},
        std::tuple{&tibia.gyr_rad_s, ImuQuantity::gyroscope, "tibia.gyr_rad_s"},
        std::tuple{&tibia.acc_m_s2, ImuQuantity::accelerometer, "tibia.acc_m_s2"}})
    if (const std::string problem = implausible_imu_sample(*series, quantity, name); !problem.empty())
      throw std::invalid_argument("estimate_imu_only: " + problem);
  ImuOnlyResult out;
  out.samples = static_cast<int>(n);
  out.flexion_deg.assign(static_cast<std::size_t>(n), kNaN);  // per input sample, also when the path stops early
  out.models.reserve(1 + options.relative_models.size());  // eq2 below refers into it
  out.models.emplace_back();
  ImuOnlyModel& eq2 = out.models.front();

  // 1. The models' gyroscopes, low-passed where asked (dropped samples stay out of the filter's runs).
  Series3 w_f = femur.gyr_rad_s, w_t = tibia.gyr_rad_s;
  if (options.lowpass_hz > 0.0) {
    const LowPassOptions lp{options.lowpass_hz, options.lowpass_order};
    w_f = lowpass_finite_runs(femur.gyr_rad_s, sample_rate_hz, lp);
    w_t = lowpass_finite_runs(tibia.gyr_rad_s, sample_rate_hz, lp);
  }
  // The residual ratio's unit: the noise of what the models see (the low-pass lowers it with the residuals).
  const GyroNoiseLevel noise_f = gyro_noise_level(w_f, sample_rate_hz, options.trust);
  const GyroNoiseLevel noise_t = gyro_noise_level(w_t, sample_rate_hz, options.trust);
  out.gyro_noise_rad_s = std::sqrt(0.5 * (noise_f.sd_rad_s * noise_f.sd_rad_s + noise_t.sd_rad_s * noise_t.sd_rad_s));
  out.gyro_noise_source = noise_f.source == noise_t.source ? noise_f.source : noise_f.source + "+" + noise_t.source;

  // 2. The windows.
  std::vector<int> starts;
  if (options.windows == ImuOnlyWindows::active) {
    ActiveWindowOptions a = options.active;
    a.length = options.window_length;
    starts = select_active_windows(w_f, w_t, a);
  } else if (options.windows == ImuOnlyWindows::given) {
    for (std::size_t i = 0; i < options.starts.size(); ++i)
      if (options.starts[i] < 0 || options.starts[i] + static_cast<Eigen::Index>(options.window_length) > n ||
          (i > 0 && options.starts[i] <= options.starts[i - 1]))
        throw std::invalid_argument(fmt::format(
            "estimate_imu_only: window {} from sample {} does not fit in {} samples after the previous one", i + 1,
            options.starts[i], n));
    starts = options.starts;
  } else {
    for (Eigen::Index s = 0; s + options.window_length <= n; s += options.window_length)
      starts.push_back(static_cast<int>(s));
  }
  std::vector<WindowSamples> windows;
  for (int s : starts) {
    WindowSamples ws;
    ws.start = s;
    for (Eigen::Index k = s; k < s + options.window_length; ++k)
      if (w_f.row(k).allFinite() && w_t.row(k).allFinite()) ws.finite.push_back(k);
    windows.push_back(std::move(ws));
  }

  // 3. Eq. (2) per window; the verdicts wait for the relative rate, which needs the relative orientation.
  struct Eq2Fit {
    HingeResult h;
    double variance = kNaN;
  };
  std::vector<Eq2Fit> fits(windows.size());
  for (std::size_t i = 0; i < windows.size(); ++i) {
    ImuOnlyWindow win;
    win.window = static_cast<int>(i) + 1;
    win.start = windows[i].start;
    const Series3 a = rows_of(w_f, windows[i].finite), b = rows_of(w_t, windows[i].finite);
    win.relative_rate_rad_s = std::max(rate_rms(a), rate_rms(b));  // until the relative orientation is known
    win.moving = a.rows() >= 10 && win.relative_rate_rad_s >= options.hinge.min_rate_rad_s;
    if (win.moving) {
      fits[i].h = estimate_hinge_norm(a, b, options.hinge);
      const HingeResult& h = fits[i].h;
      fits[i].variance = residual_variance(h.final_cost, h.residual_rows);
      take_hinge_fit(win, h);
      if (h.identifiable) {
        win.axis_femur_in_sensor = h.axis_femur_in_sensor;
        win.axis_tibia_in_sensor = h.axis_tibia_in_sensor;
      } else {
        ++out.windows_not_identifiable;
      }
    } else {
      win.termination = "no motion: no axis (both gyroscopes below min_rate_rad_s RMS)";
      ++out.windows_without_motion;
    }
    eq2.windows.push_back(win);
  }
  const auto judge_eq2 = [&] {
    for (std::size_t i = 0; i < windows.size(); ++i) {
      ImuOnlyWindow& win = eq2.windows[i];
      const HingeResult& h = fits[i].h;
      win.femur_trust = judge_axis(ModelKind::hinge_norm, true, win.relative_rate_rad_s, win.identifiable,
                                   win.moving ? axis_sd_deg(h.normal_matrix, true, fits[i].variance) : kNaN,
                                   win.moving ? h.residual_rms : kNaN, out.gyro_noise_rad_s, h.final_cost,
                                   h.second_minimum_cost, h.second_minimum_angle_deg, options.trust);
      win.tibia_trust = win.femur_trust;
      const double sd_t = win.moving ? axis_sd_deg(h.normal_matrix, false, fits[i].variance) : kNaN;
      win.tibia_trust.axis_sd_deg = std::isfinite(sd_t) ? sd_t : kMaxAxisSdDeg;
    }
    combine(eq2, options.consensus);
  };
  // A first consensus with the bone rate in place of the relative rate: the axes the heading starts from.
  judge_eq2();
  if (!eq2.femur.found || !eq2.tibia.found) {
    out.fusion_note = "not computed: no consensus axes (no window ok for Eq. (2))";
    return out;
  }

  // 4. Orientation and relative heading from the raw signals (the filters need the full bandwidth). Eq. (2) gives
  // each axis up to its sign, and the hinge constraint holds for (j_F, -j_T) too, with the heading turned by pi;
  // the relative orientation of the wrong pair does not make the relative angular velocity parallel to j_F. So
  // the tibia sign is the one whose relative orientation leaves the smaller mean |(omega_F - R omega_T) x j_F|.
  const VqfBasicResult qf = estimate_orientation_vqf_basic(femur.gyr_rad_s, femur.acc_m_s2, sample_rate_hz,
                                                           options.orientation);
  const VqfBasicResult qt = estimate_orientation_vqf_basic(tibia.gyr_rad_s, tibia.acc_m_s2, sample_rate_hz,
                                                           options.orientation);
  const auto heading_of = [&](const Eigen::Vector3d& j_f, const Eigen::Vector3d& j_t) {
    return estimate_hinge_heading(qf.earth_from_sensor, qf.valid, qt.earth_from_sensor, qt.valid, j_f, j_t,
                                  sample_rate_hz, options.heading);
  };
  HingeHeadingResult heading;
  HingeHeadingResult candidates[2];  // +1, -1
  Excursions candidate_excursions[2];
  double best = std::numeric_limits<double>::infinity();
  for (int sign : {1, -1}) {
    if (options.tibia_sign != 0 && sign != options.tibia_sign) continue;
    HingeHeadingResult h = heading_of(eq2.femur.axis, sign * eq2.tibia.axis);
    if (std::any_of(h.valid.begin(), h.valid.end(), [](std::uint8_t v) { return v != 0; }))
      candidate_excursions[sign > 0 ? 0 : 1] =
          excursions_of(hinge_flexion_angle(h.femur_from_tibia, h.valid, eq2.femur.axis, sign * eq2.tibia.axis)
                            .flexion_rad);
    double sum = 0.0;
    long used = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!h.valid[static_cast<std::size_t>(i)] || !w_f.row(i).allFinite() || !w_t.row(i).allFinite()) continue;
      const Eigen::Vector3d rel =
          w_f.row(i).transpose() - h.femur_from_tibia[static_cast<std::size_t>(i)] * w_t.row(i).transpose();
      sum += rel.cross(eq2.femur.axis).norm();
      ++used;
    }
    const double residual = used > 0 ? sum / static_cast<double>(used) : std::numeric_limits<double>::infinity();
    (sign > 0 ? out.sign_residual_rad_s[0] : out.sign_residual_rad_s[1]) = residual;
    if (residual < best) {
      best = residual;
      out.consensus_sign = sign;
    }
    candidates[sign > 0 ? 0 : 1] = std::move(h);
  }
  // The two rules (the residual's ratio, the one-sided range's choice) and how they combine: the one-sided range
  // decides unless the residuals are decisive (a factor kDecisiveResidualRatio apart) and disagree, which is said.
  const double larger = std::max(out.sign_residual_rad_s[0], out.sign_residual_rad_s[1]);
  const double smaller = std::min(out.sign_residual_rad_s[0], out.sign_residual_rad_s[1]);
  const bool residual_clear = larger - smaller >= options.sign_margin * larger;
  const bool residual_decisive = larger >= kDecisiveResidualRatio * smaller;
  for (int k = 0; k < 2; ++k) out.sign_minor_excursion_deg[k] = candidate_excursions[k].minor() * 180.0 / M_PI;
  const double plus = candidate_excursions[0].minor(), minus = candidate_excursions[1].minor();
  const bool one_sided = std::isfinite(plus) && std::isfinite(minus) &&
                         std::min(plus, minus) < kOneSidedRatio * std::max(plus, minus);
  const int one_sided_sign = plus <= minus ? 1 : -1;
  out.sign_ambiguous = false;
  if (options.tibia_sign != 0) {
    out.sign_rule = "given";
  } else if (one_sided && one_sided_sign == out.consensus_sign) {
    out.sign_rule = residual_clear ? "residual and one-sided range" : "one-sided range";
  } else if (one_sided && !residual_decisive) {
    // Residuals a few per cent apart are no evidence against the knee's one-sided range.
    out.consensus_sign = one_sided_sign;
    out.sign_rule = "one-sided range";
  } else if (one_sided) {
    out.sign_rule = "conflict";  // the residual's choice is kept, and the sign is not to be trusted
    out.sign_ambiguous = true;
  } else if (residual_clear) {
    out.sign_rule = "residual";
  } else {
    out.sign_rule = "ambiguous";
    out.sign_ambiguous = true;
  }
  heading = std::move(candidates[out.consensus_sign > 0 ? 0 : 1]);
  // The tibia axes of every window take the consensus sign, so that each window's pair is one hinge axis.
  const auto apply_sign = [&] {
    eq2.tibia.axis *= out.consensus_sign;
    for (ImuOnlyWindow& w : eq2.windows) w.axis_tibia_in_sensor *= out.consensus_sign;
  };

  // 5. The verdicts with the relative rate of that relative orientation, and the consensus of the ok windows; the
  // heading again if the trusted axes moved (the same sign).
  RelativeOrientation rel = relative_of(heading);
  for (std::size_t i = 0; i < windows.size(); ++i) {
    const std::vector<Eigen::Index> rows = relative_rows(windows[i].finite, rel);
    if (static_cast<double>(rows.size()) >= kMinRelativeFraction * options.window_length)
      eq2.windows[i].relative_rate_rad_s = relative_rate_rms(rows_of(w_f, rows), rows_of(w_t, rows), rotations_of(rel, rows));
  }
  const Eigen::Vector3d first_femur = eq2.femur.axis, first_tibia = eq2.tibia.axis;
  judge_eq2();
  if (!eq2.femur.found || !eq2.tibia.found) {
    out.fusion_note = "not computed: no consensus axes (no window ok for Eq. (2))";
    return out;
  }
  // combine() keeps the first usable window's sign; align with the axes the sign was chosen for.
  if (eq2.femur.axis.dot(first_femur) < 0.0) eq2.femur.axis = -eq2.femur.axis;
  if (eq2.tibia.axis.dot(first_tibia) < 0.0) eq2.tibia.axis = -eq2.tibia.axis;
  apply_sign();
  if (line_angle_deg(eq2.femur.axis, first_femur) > 0.0 || line_angle_deg(eq2.tibia.axis, first_tibia) > 0.0) {
    heading = heading_of(eq2.femur.axis, eq2.tibia.axis);
    rel = relative_of(heading);
  }

  // 6. The relative models on the IMU-only relative orientation.
  const auto run_relative = [&](const RelativeOrientation& r) {
    out.models.resize(1);
    for (ModelKind m : options.relative_models)
      out.models.push_back(run_relative_model(m, windows, w_f, w_t, r, out.gyro_noise_rad_s, options.window_length,
                                              options));
    out.heading_passes += 1;
  };
  run_relative(rel);
  if (options.heading_passes == 2) {
    const ImuOnlyModel* eq3 = out.find(ModelKind::hinge_rotation);
    if (eq3 != nullptr && eq3->femur.found && eq3->tibia.found) {
      // Eq. (3)'s axes come with the sign pairing of R: j_T = R j_F, so they go into the heading as they are.
      Eigen::Vector3d j_f = eq3->femur.axis, j_t = eq3->tibia.axis;
      if (j_f.dot(eq2.femur.axis) < 0.0) j_f = -j_f, j_t = -j_t;
      rel = relative_of(heading_of(j_f, j_t));
      run_relative(rel);
    }
  }
  for (std::size_t k = 1; k < out.models.size(); ++k) {
    ImuOnlyModel& m = out.models[k];
    if (m.femur.found) m.agreement_femur_deg = line_angle_deg(m.femur.axis, eq2.femur.axis);
    if (m.model == ModelKind::hinge_rotation && m.tibia.found)
      m.agreement_tibia_deg = line_angle_deg(m.tibia.axis, eq2.tibia.axis);
  }

  // 7. Flexion about Eq. (2)'s consensus axes.
  bool any = false;
  for (std::uint8_t v : heading.valid) any = any || v;
  if (!any) {
    out.fusion_note = "not computed: no relative orientation, so no flexion_deg to cross-check";
    return out;
  }
  const HingeAngleResult angle = hinge_flexion_angle(heading.femur_from_tibia, heading.valid, eq2.femur.axis,
                                                     eq2.tibia.axis);
  // Which way is flexion: the recording starts near extension (standing, or the in-vitro rest at extension), a
  // hard stop the knee bends away from, so the larger excursion from the first sample is flexion.
  const Excursions e = excursions_of(angle.flexion_rad);
  out.flexion_sign = options.flexion_sign != 0 ? options.flexion_sign : (e.up_rad >= e.down_rad ? 1 : -1);
  for (std::size_t i = 0; i < angle.flexion_rad.size(); ++i)
    out.flexion_deg[i] = out.flexion_sign * angle.flexion_rad[i] * 180.0 / M_PI;

  // 8. The cross-check from gyroscopes and accelerometers alone, about the same axes.
  if (!options.flexion_fusion) {
    out.fusion_note = "off (flexion_fusion: false)";
    return out;
  }
  if (!femur.acc_m_s2.allFinite() || !tibia.acc_m_s2.allFinite()) {
    out.fusion_note = "not computed: an accelerometer series has non-finite samples";
    return out;
  }
  const Series3 dot_f = angular_acceleration(femur.gyr_rad_s, sample_rate_hz);
  const Series3 dot_t = angular_acceleration(tibia.gyr_rad_s, sample_rate_hz);
  HingeOptions joint_options = options.hinge;
  joint_options.accelerometer_weight = options.fusion_accelerometer_weight;
  std::vector<Eigen::Vector3d> joints_f, joints_t;
  for (std::size_t i = 0; i < windows.size(); ++i) {
    if (!fits[i].h.identifiable) continue;
    // The accelerometer term needs the angular acceleration too: a central difference is unknown beside a dropped
    // gyroscope sample, which the window's finite rows include.
    std::vector<Eigen::Index> rows;
    for (Eigen::Index k : windows[i].finite)
      if (dot_f.row(k).allFinite() && dot_t.row(k).allFinite()) rows.push_back(k);
    const HingeAccelerometers acc{rows_of(femur.acc_m_s2, rows), rows_of(tibia.acc_m_s2, rows), rows_of(dot_f, rows),
                                  rows_of(dot_t, rows)};
    const HingeResult h = estimate_hinge_norm(rows_of(w_f, rows), rows_of(w_t, rows), acc, joint_options);
    if (!h.joint_femur_in_sensor || !h.joint_tibia_in_sensor || !h.joint_femur_in_sensor->allFinite() ||
        !h.joint_tibia_in_sensor->allFinite())
      continue;
    joints_f.push_back(*h.joint_femur_in_sensor);
    joints_t.push_back(*h.joint_tibia_in_sensor);
  }
  if (joints_f.empty()) {
    out.fusion_note = "not computed: no identifiable window gave joint positions";
    return out;
  }
  const auto median = [](std::vector<Eigen::Vector3d> v) {
    Eigen::Vector3d m;
    for (int c = 0; c < 3; ++c) {
      std::vector<double> x;
      for (const Eigen::Vector3d& p : v) x.push_back(p[c]);
      std::sort(x.begin(), x.end());
      const std::size_t h = x.size() / 2;
      m[c] = x.size() % 2 ? x[h] : 0.5 * (x[h - 1] + x[h]);
    }
    return m;
  };
  out.fusion_windows = static_cast<int>(joints_f.size());
  out.fusion_joint_femur_in_sensor = median(joints_f);
  out.fusion_joint_tibia_in_sensor = median(joints_t);
  HingeAngleFusionOptions fusion = options.fusion;
  fusion.bend_sign = out.flexion_sign;
  const HingeAngleFusionResult fused = hinge_flexion_angle_fusion(
      femur.gyr_rad_s, tibia.gyr_rad_s, femur.acc_m_s2, tibia.acc_m_s2, sample_rate_hz, eq2.femur.axis,
      eq2.tibia.axis, out.fusion_joint_femur_in_sensor, out.fusion_joint_tibia_in_sensor, fusion);
  out.fusion_acc_samples = fused.acc_samples_used;
  out.flexion_fusion_deg.resize(fused.flexion_rad.size());
  for (std::size_t i = 0; i < fused.flexion_rad.size(); ++i) out.flexion_fusion_deg[i] = fused.flexion_rad[i] * 180.0 / M_PI;
  // Agreement after removing the mean difference (the two zeros differ: heading's first valid sample, the first one).
  std::vector<double> a, b;
  for (std::size_t i = 0; i < out.flexion_deg.size(); ++i)
    if (std::isfinite(out.flexion_deg[i]) && std::isfinite(out.flexion_fusion_deg[i])) {
      a.push_back(out.flexion_deg[i]);
      b.push_back(out.flexion_fusion_deg[i]);
    }
  if (a.size() >= 2) {
    double ma = 0.0, mb = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) ma += a[i], mb += b[i];
    ma /= static_cast<double>(a.size());
    mb /= static_cast<double>(a.size());
    double see = 0.0, saa = 0.0, sbb = 0.0, sab = 0.0;
    for (std::size_t i = 0; i < a.size(); ++i) {
      const double da = a[i] - ma, db = b[i] - mb;
      see += (db - da) * (db - da), saa += da * da, sbb += db * db, sab += da * db;
    }
    out.flexion_fusion_rmse_deg = std::sqrt(see / static_cast<double>(a.size()));
    out.flexion_fusion_correlation = saa > 0.0 && sbb > 0.0 ? sab / std::sqrt(saa * sbb) : kNaN;
  }
  return out;
}

}  // namespace imualign
