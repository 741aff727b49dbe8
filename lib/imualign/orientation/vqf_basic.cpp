#include "imualign/orientation/vqf_basic.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <tuple>

#include "imualign/core/butterworth.h"
#include "imualign/core/physical_limits.h"

namespace imualign {
namespace {

/// A causal second-order section per component, transposed direct form II, started from rest at a value.
struct LowPass3 {
  BiquadSection c;
  Eigen::Vector3d s1 = Eigen::Vector3d::Zero(), s2 = Eigen::Vector3d::Zero();
  void start_at(const Eigen::Vector3d& x) {  // the steady state of a constant input (unit gain at DC)
    s2 = (c.b2 - c.a2) * x;
    s1 = (c.b1 - c.a1) * x + s2;
  }
  Eigen::Vector3d step(const Eigen::Vector3d& x) {
    const Eigen::Vector3d y = c.b0 * x + s1;
    s1 = c.b1 * x - c.a1 * y + s2;
    s2 = c.b2 * x - c.a2 * y;
    return y;
  }
};

double cutoff_hz(double tau_acc_s) { return std::sqrt(2.0) / (2.0 * M_PI * tau_acc_s); }

}  // namespace

void VqfBasicOptions::validate(double sample_rate_hz) const {
  if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz))
    throw std::invalid_argument(fmt::format("VqfBasicOptions: sample rate must be positive, got {}", sample_rate_hz));
  if (!(tau_acc_s > 0.0) || !std::isfinite(tau_acc_s) || !(cutoff_hz(tau_acc_s) < 0.5 * sample_rate_hz))
    throw std::invalid_argument(
        fmt::format("VqfBasicOptions: tau_acc_s must be positive with its cut-off sqrt(2) / (2 pi tau_acc_s) below "
                    "fs/2 = {} Hz (sample rate {} Hz), got {}",
                    0.5 * sample_rate_hz, sample_rate_hz, tau_acc_s));
}

VqfBasicResult estimate_orientation_vqf_basic(const Series3& gyr_rad_s, const Series3& acc_m_s2,
                                              double sample_rate_hz, const VqfBasicOptions& options) {
  options.validate(sample_rate_hz);
  if (gyr_rad_s.rows() != acc_m_s2.rows())
    throw std::invalid_argument("estimate_orientation_vqf_basic: gyroscope and accelerometer differ in length");
  // NaN samples are gaps (below); a reading beyond the physical range (+-Inf included) is not: it would turn the
  // orientation of every later sample (a 1e150 rad/s gyroscope sample) or tilt it for the rest of the recording.
  for (const auto& [series, quantity, name] : {std::tuple{&gyr_rad_s, ImuQuantity::gyroscope, "gyr_rad_s"},
                                               std::tuple{&acc_m_s2, ImuQuantity::accelerometer, "acc_m_s2"}})
    if (const std::string problem = implausible_imu_sample(*series, quantity, name); !problem.empty())
      throw std::invalid_argument("estimate_orientation_vqf_basic: " + problem);
  const Eigen::Index n = gyr_rad_s.rows();
  const double ts = 1.0 / sample_rate_hz;
  LowPass3 lp;
  lp.c = butterworth_lowpass_sections(sample_rate_hz, LowPassOptions{cutoff_hz(options.tau_acc_s), 2}).front();
  // The paper's initialisation: the mean of the first tau_acc seconds of samples, then the filter.
  // Beyond the recording: every sample is averaged (clamped before the cast, which overflows at huge rates).
  const double init_s = std::ceil(options.tau_acc_s * sample_rate_hz);
  const long init_samples = init_s > static_cast<double>(n) ? static_cast<long>(n) + 1 : static_cast<long>(init_s);
  long averaged = 0;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();

  Eigen::Quaterniond q_gyr = Eigen::Quaterniond::Identity();  // I_from_S
  Eigen::Quaterniond q_acc = Eigen::Quaterniond::Identity();  // E_from_I
  VqfBasicResult out;
  out.earth_from_sensor.assign(static_cast<std::size_t>(n), Eigen::Quaterniond::Identity());
  out.valid.assign(static_cast<std::size_t>(n), 0);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Vector3d w = gyr_rad_s.row(k).transpose();
    const Eigen::Vector3d a = acc_m_s2.row(k).transpose();
    if (!w.allFinite()) continue;
    const bool a_finite = a.allFinite();
    // Strapdown integration of the gyroscope.
    const double angle = w.norm() * ts;
    if (angle > 0.0) q_gyr = (q_gyr * Eigen::Quaterniond(Eigen::AngleAxisd(angle, w / w.norm()))).normalized();
    // Without the accelerometer the gyroscope carries the orientation over the gap; the sample has no 6D estimate.
    if (!a_finite) continue;
    // Accelerometer in I, low-passed.
    const Eigen::Vector3d a_i = q_gyr * a;
    Eigen::Vector3d a_lp;
    if (averaged < init_samples) {
      sum += a_i;
      ++averaged;
      a_lp = sum / static_cast<double>(averaged);
      if (averaged == init_samples) lp.start_at(a_lp);
    } else {
      a_lp = lp.step(a_i);
    }
    // Inclination correction: the smallest rotation taking the filtered acceleration in E to +z.
    const double norm = (q_acc * a_lp).norm();
    if (norm > 0.0) {
      const Eigen::Vector3d a_e = (q_acc * a_lp) / norm;
      const double qw = std::sqrt(std::max(0.0, (a_e.z() + 1.0) / 2.0));
      const Eigen::Quaterniond correction =
          qw > 1e-6 ? Eigen::Quaterniond(qw, 0.5 * a_e.y() / qw, -0.5 * a_e.x() / qw, 0.0)
                    : Eigen::Quaterniond(0.0, 1.0, 0.0, 0.0);  // a_E points down: half a turn about x
      q_acc = (correction * q_acc).normalized();
    }
    out.earth_from_sensor[static_cast<std::size_t>(k)] = (q_acc * q_gyr).normalized();
    out.valid[static_cast<std::size_t>(k)] = 1;
    ++out.samples_used;
  }
  return out;
}

}  // namespace imualign
