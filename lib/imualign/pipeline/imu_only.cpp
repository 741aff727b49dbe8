#include "imualign/pipeline/imu_only.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "imualign/core/butterworth.h"

namespace imualign {
namespace {

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180.0 / M_PI;
}

/// Sign-free angle between two axes, deg.
double line_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::min(angle_deg(a, b), angle_deg(-a, b));
}

/// RMS of |omega| over the finite rows: a window below min_rate_rad_s on both bones has no motion to fit.
double rate_rms(const Series3& w) {
  double s = 0.0;
  long n = 0;
  for (Eigen::Index i = 0; i < w.rows(); ++i)
    if (w.row(i).allFinite()) s += w.row(i).squaredNorm(), ++n;
  return n > 0 ? std::sqrt(s / static_cast<double>(n)) : 0.0;
}

/// Rows of a series with every non-finite row dropped (the models need complete samples).
Series3 finite_rows(const Series3& w) {
  Series3 out(w.rows(), 3);
  Eigen::Index m = 0;
  for (Eigen::Index i = 0; i < w.rows(); ++i)
    if (w.row(i).allFinite()) out.row(m++) = w.row(i);
  out.conservativeResize(m, 3);
  return out;
}

}  // namespace

void ImuOnlyOptions::validate(double sample_rate_hz) const {
  if (window_length < 10)
    throw std::invalid_argument(fmt::format("ImuOnlyOptions: window_length must be at least 10, got {}", window_length));
  if (lowpass_hz < 0.0 || !std::isfinite(lowpass_hz) || (lowpass_hz > 0.0 && !(lowpass_hz < 0.5 * sample_rate_hz)))
    throw std::invalid_argument(
        fmt::format("ImuOnlyOptions: lowpass_hz must be 0 (off) or below fs/2 = {} Hz, got {}", 0.5 * sample_rate_hz,
                    lowpass_hz));
  if (tibia_sign < -1 || tibia_sign > 1)
    throw std::invalid_argument(fmt::format("ImuOnlyOptions: tibia_sign must be -1, 0 or +1, got {}", tibia_sign));
  if (!(sign_margin >= 0.0 && sign_margin < 1.0))
    throw std::invalid_argument(fmt::format("ImuOnlyOptions: sign_margin must be in [0, 1), got {}", sign_margin));
  if (flexion_sign < -1 || flexion_sign > 1)
    throw std::invalid_argument(fmt::format("ImuOnlyOptions: flexion_sign must be -1, 0 or +1, got {}", flexion_sign));
  hinge.validate();
  consensus.validate();
  orientation.validate(sample_rate_hz);
  heading.validate(sample_rate_hz);
}

ImuOnlyResult estimate_imu_only(const ImuRecording& femur, const ImuRecording& tibia, double sample_rate_hz,
                                const ImuOnlyOptions& options) {
  options.validate(sample_rate_hz);
  const Eigen::Index n = femur.gyr_rad_s.rows();
  if (tibia.gyr_rad_s.rows() != n || femur.acc_m_s2.rows() != n || tibia.acc_m_s2.rows() != n)
    throw std::invalid_argument("estimate_imu_only: the two recordings must have the same samples");
  ImuOnlyResult out;
  out.samples = static_cast<int>(n);

  // 1. The models' gyroscopes, low-passed where asked (dropped samples stay out of the filter's runs).
  const auto valid_of = [](const Series3& w) {
    ValidMask v(static_cast<std::size_t>(w.rows()));
    for (Eigen::Index i = 0; i < w.rows(); ++i) v[static_cast<std::size_t>(i)] = w.row(i).allFinite() ? 1 : 0;
    return v;
  };
  Series3 w_f = femur.gyr_rad_s, w_t = tibia.gyr_rad_s;
  if (options.lowpass_hz > 0.0) {
    const LowPassOptions lp{options.lowpass_hz, options.lowpass_order};
    w_f = filtfilt_lowpass(femur.gyr_rad_s, sample_rate_hz, lp, valid_of(femur.gyr_rad_s));
    w_t = filtfilt_lowpass(tibia.gyr_rad_s, sample_rate_hz, lp, valid_of(tibia.gyr_rad_s));
  }

  // 2. Eq. (2) per window, on the samples both gyroscopes have.
  std::vector<Eigen::Vector3d> femur_axes, tibia_axes;
  for (Eigen::Index start = 0; start + options.window_length <= n; start += options.window_length) {
    ImuOnlyWindow win;
    win.window = static_cast<int>(out.windows.size()) + 1;
    win.start = static_cast<long>(start);
    Series3 a = w_f.middleRows(start, options.window_length), b = w_t.middleRows(start, options.window_length);
    for (Eigen::Index i = 0; i < a.rows(); ++i)
      if (!a.row(i).allFinite() || !b.row(i).allFinite()) a.row(i).setConstant(NAN), b.row(i).setConstant(NAN);
    a = finite_rows(a);
    b = finite_rows(b);
    win.moving = a.rows() >= 10 && std::max(rate_rms(a), rate_rms(b)) >= options.hinge.min_rate_rad_s;
    if (win.moving) {
      const HingeResult h = estimate_hinge_norm(a, b, options.hinge);
      win.identifiable = h.identifiable;
      win.termination = h.termination;
      if (h.identifiable) {
        win.axis_femur_in_sensor = h.axis_femur_in_sensor;
        win.axis_tibia_in_sensor = h.axis_tibia_in_sensor;
        femur_axes.push_back(h.axis_femur_in_sensor);
        tibia_axes.push_back(h.axis_tibia_in_sensor);
      } else {
        ++out.windows_not_identifiable;
      }
    } else {
      win.termination = "no motion: no axis (both gyroscopes below min_rate_rad_s RMS)";
      ++out.windows_without_motion;
    }
    out.windows.push_back(win);
  }

  // 3. Consensus per bone.
  out.femur = axis_consensus(femur_axes, options.consensus);
  out.tibia = axis_consensus(tibia_axes, options.consensus);
  if (!out.femur.found || !out.tibia.found) return out;

  // 4. Orientation and relative heading from the raw signals (the filters need the full bandwidth). Eq. (2) gives
  // each axis up to its sign, and the hinge constraint holds for (j_F, -j_T) too, with the heading turned by pi;
  // the relative orientation of the wrong pair does not make the relative angular velocity parallel to j_F. So
  // the tibia sign is the one whose relative orientation leaves the smaller mean |(omega_F - R omega_T) x j_F|.
  const VqfBasicResult qf = estimate_orientation_vqf_basic(femur.gyr_rad_s, femur.acc_m_s2, sample_rate_hz,
                                                           options.orientation);
  const VqfBasicResult qt = estimate_orientation_vqf_basic(tibia.gyr_rad_s, tibia.acc_m_s2, sample_rate_hz,
                                                           options.orientation);
  HingeHeadingResult heading;
  double best = std::numeric_limits<double>::infinity();
  for (int sign : {1, -1}) {
    if (options.tibia_sign != 0 && sign != options.tibia_sign) continue;
    HingeHeadingResult h = estimate_hinge_heading(qf.earth_from_sensor, qf.valid, qt.earth_from_sensor, qt.valid,
                                                  out.femur.axis, sign * out.tibia.axis, sample_rate_hz,
                                                  options.heading);
    double sum = 0.0;
    long used = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      if (!h.valid[static_cast<std::size_t>(i)] || !w_f.row(i).allFinite() || !w_t.row(i).allFinite()) continue;
      const Eigen::Vector3d rel =
          w_f.row(i).transpose() - h.femur_from_tibia[static_cast<std::size_t>(i)] * w_t.row(i).transpose();
      sum += rel.cross(out.femur.axis).norm();
      ++used;
    }
    const double residual = used > 0 ? sum / static_cast<double>(used) : std::numeric_limits<double>::infinity();
    (sign > 0 ? out.sign_residual_rad_s[0] : out.sign_residual_rad_s[1]) = residual;
    if (residual < best) {
      best = residual;
      out.consensus_sign = sign;
      heading = std::move(h);
    }
  }
  out.tibia.axis *= out.consensus_sign;
  const double larger = std::max(out.sign_residual_rad_s[0], out.sign_residual_rad_s[1]);
  out.sign_ambiguous = options.tibia_sign == 0 &&
                       std::abs(out.sign_residual_rad_s[0] - out.sign_residual_rad_s[1]) < options.sign_margin * larger;
  for (ImuOnlyWindow& win : out.windows) {
    if (!win.identifiable) continue;
    win.angle_to_consensus_femur_deg = line_angle_deg(win.axis_femur_in_sensor, out.femur.axis);
    win.angle_to_consensus_tibia_deg = line_angle_deg(win.axis_tibia_in_sensor, out.tibia.axis);
  }

  out.flexion_deg.assign(static_cast<std::size_t>(n), std::numeric_limits<double>::quiet_NaN());
  bool any = false;
  for (std::uint8_t v : heading.valid) any = any || v;
  if (!any) return out;
  const HingeAngleResult angle = hinge_flexion_angle(heading.femur_from_tibia, heading.valid, out.femur.axis,
                                                     out.tibia.axis);
  // Which way is flexion: a knee spends most of its time near extension, which is a hard stop, and bends away
  // from it, so the angle's longer tail is flexion (p95 - p50 against p50 - p5).
  std::vector<double> sorted;
  for (double v : angle.flexion_rad)
    if (std::isfinite(v)) sorted.push_back(v);
  std::sort(sorted.begin(), sorted.end());
  const double p5 = sorted[sorted.size() / 20], p50 = sorted[sorted.size() / 2], p95 = sorted[sorted.size() * 19 / 20];
  out.flexion_sign = options.flexion_sign != 0 ? options.flexion_sign : (p95 - p50 >= p50 - p5 ? 1 : -1);
  for (std::size_t i = 0; i < angle.flexion_rad.size(); ++i)
    out.flexion_deg[i] = out.flexion_sign * angle.flexion_rad[i] * 180.0 / M_PI;
  return out;
}

}  // namespace imualign
