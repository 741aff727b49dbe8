#include "imualign/orientation/hinge_angle_fusion.h"
#include "imualign/core/numeric_constants.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <tuple>

#include "imualign/core/physical_limits.h"
#include "imualign/orientation/orientation_inputs.h"

namespace imualign {
namespace {

/// x ⟂ j: the unit vector nearest the sensor axis least aligned with j (as orientation/hinge_angle.cpp's r_T).
Eigen::Vector3d perpendicular_unit(const Eigen::Vector3d& j) {
  Eigen::Index least = 0;
  j.cwiseAbs().minCoeff(&least);
  const Eigen::Vector3d e = Eigen::Vector3d::Unit(least);
  return (e - e.dot(j) * j).normalized();
}

/// Angular acceleration at sample k by central differences (one-sided at the ends); NaN if a neighbour is not finite.
Eigen::Vector3d omega_dot_at(const Series3& w, Eigen::Index k, double rate_hz) {
  const Eigen::Index n = w.rows();
  const Eigen::Index lo = k > 0 ? k - 1 : k, hi = k + 1 < n ? k + 1 : k;
  return (w.row(hi) - w.row(lo)).transpose() * rate_hz / static_cast<double>(hi - lo);
}

}  // namespace

void HingeAngleFusionOptions::validate() const {
  if (!(acc_weight >= 0.0 && acc_weight < 1.0))
    throw std::invalid_argument(fmt::format("HingeAngleFusionOptions: acc_weight must be in [0, 1), got {}", acc_weight));
  if (!(min_projected_acc_m_s2 > 0.0) || !std::isfinite(min_projected_acc_m_s2))
    throw std::invalid_argument(fmt::format(
        "HingeAngleFusionOptions: min_projected_acc_m_s2 must be positive and finite, got {}", min_projected_acc_m_s2));
  if (!(offset_span_s > 0.0) || !std::isfinite(offset_span_s))
    throw std::invalid_argument(
        fmt::format("HingeAngleFusionOptions: offset_span_s must be positive and finite, got {}", offset_span_s));
  if (bend_sign != 1 && bend_sign != -1)
    throw std::invalid_argument(fmt::format("HingeAngleFusionOptions: bend_sign must be +1 or -1, got {}", bend_sign));
}

HingeAngleFusionResult hinge_flexion_angle_fusion(const Series3& omega_femur_in_sensor,
                                                  const Series3& omega_tibia_in_sensor,
                                                  const Series3& acc_femur_in_sensor, const Series3& acc_tibia_in_sensor,
                                                  double sample_rate_hz, const Eigen::Vector3d& axis_femur_in_sensor,
                                                  const Eigen::Vector3d& axis_tibia_in_sensor,
                                                  const Eigen::Vector3d& joint_femur_in_sensor,
                                                  const Eigen::Vector3d& joint_tibia_in_sensor,
                                                  const HingeAngleFusionOptions& options) {
  options.validate();
  const Eigen::Index n = omega_femur_in_sensor.rows();
  if (omega_tibia_in_sensor.rows() != n || acc_femur_in_sensor.rows() != n || acc_tibia_in_sensor.rows() != n)
    throw std::invalid_argument(fmt::format(
        "hinge_flexion_angle_fusion: series differ in length (gyr {} / {}, acc {} / {})", n,
        omega_tibia_in_sensor.rows(), acc_femur_in_sensor.rows(), acc_tibia_in_sensor.rows()));
  if (n < 3) throw std::invalid_argument(fmt::format("hinge_flexion_angle_fusion: {} samples, need at least 3", n));
  if (!(sample_rate_hz > 0.0) || !std::isfinite(sample_rate_hz))
    throw std::invalid_argument(
        fmt::format("hinge_flexion_angle_fusion: sample_rate_hz must be positive, got {}", sample_rate_hz));
  require_usable_axis(axis_femur_in_sensor, "hinge_flexion_angle_fusion", "axis_femur_in_sensor");
  require_usable_axis(axis_tibia_in_sensor, "hinge_flexion_angle_fusion", "axis_tibia_in_sensor");
  // NaN samples are gaps (skipped below); a reading beyond the physical range (+-Inf included) is not.
  for (const auto& [series, quantity, name] :
       {std::tuple{&omega_femur_in_sensor, ImuQuantity::gyroscope, "omega_femur_in_sensor"},
        std::tuple{&omega_tibia_in_sensor, ImuQuantity::gyroscope, "omega_tibia_in_sensor"},
        std::tuple{&acc_femur_in_sensor, ImuQuantity::accelerometer, "acc_femur_in_sensor"},
        std::tuple{&acc_tibia_in_sensor, ImuQuantity::accelerometer, "acc_tibia_in_sensor"}})
    if (const std::string problem = implausible_imu_sample(*series, quantity, name); !problem.empty())
      throw std::invalid_argument("hinge_flexion_angle_fusion: " + problem);
  if (!joint_femur_in_sensor.allFinite() || !joint_tibia_in_sensor.allFinite())
    throw std::invalid_argument("hinge_flexion_angle_fusion: the joint positions must be finite");

  const Eigen::Vector3d j_f = axis_femur_in_sensor.normalized();
  const Eigen::Vector3d j_t = axis_tibia_in_sensor.normalized();
  // Fixed bases of the planes perpendicular to the axis (Seel 2014: x = j x c for a fixed c, y = j x x). The two
  // x need not be the same physical direction: their difference is the accelerometer angle's constant offset.
  const Eigen::Vector3d x_f = perpendicular_unit(j_f), y_f = j_f.cross(x_f);
  const Eigen::Vector3d x_t = perpendicular_unit(j_t), y_t = j_t.cross(x_t);
  const double dt = 1.0 / sample_rate_hz;
  const double sign = options.bend_sign;

  // Per sample: the flexion rate and the raw accelerometer angle (NaN where skipped).
  std::vector<double> rate(static_cast<std::size_t>(n), kNaN), acc_raw(static_cast<std::size_t>(n), kNaN);
  for (Eigen::Index k = 0; k < n; ++k) {
    const Eigen::Vector3d w_f = omega_femur_in_sensor.row(k).transpose();
    const Eigen::Vector3d w_t = omega_tibia_in_sensor.row(k).transpose();
    if (!w_f.allFinite() || !w_t.allFinite()) continue;
    rate[static_cast<std::size_t>(k)] = w_t.dot(j_t) - w_f.dot(j_f);
    const Eigen::Vector3d a_f = acc_femur_in_sensor.row(k).transpose();
    const Eigen::Vector3d a_t = acc_tibia_in_sensor.row(k).transpose();
    const Eigen::Vector3d wd_f = omega_dot_at(omega_femur_in_sensor, k, sample_rate_hz);
    const Eigen::Vector3d wd_t = omega_dot_at(omega_tibia_in_sensor, k, sample_rate_hz);
    if (!a_f.allFinite() || !a_t.allFinite() || !wd_f.allFinite() || !wd_t.allFinite()) continue;
    const Eigen::Vector3d c_f = a_f + w_f.cross(w_f.cross(joint_femur_in_sensor)) + wd_f.cross(joint_femur_in_sensor);
    const Eigen::Vector3d c_t = a_t + w_t.cross(w_t.cross(joint_tibia_in_sensor)) + wd_t.cross(joint_tibia_in_sensor);
    const double fx = c_f.dot(x_f), fy = c_f.dot(y_f), tx = c_t.dot(x_t), ty = c_t.dot(y_t);
    if (std::hypot(fx, fy) < options.min_projected_acc_m_s2 || std::hypot(tx, ty) < options.min_projected_acc_m_s2)
      continue;
    // c_F = R c_T with R = Rot(j_F, theta) R_0: the angle of c about j_F is the tibia's plus theta.
    acc_raw[static_cast<std::size_t>(k)] = std::atan2(fy, fx) - std::atan2(ty, tx);
  }

  HingeAngleFusionResult out;
  out.samples = static_cast<int>(n);
  out.flexion_gyro_rad.assign(static_cast<std::size_t>(n), kNaN);
  out.flexion_rad.assign(static_cast<std::size_t>(n), kNaN);
  out.flexion_acc_rad.assign(static_cast<std::size_t>(n), kNaN);

  // The gyroscope integral (trapezoidal; a missing rate holds the angle), zero at the first sample.
  {
    double theta = 0.0, previous_rate = kNaN;
    for (std::size_t k = 0; k < rate.size(); ++k) {
      if (std::isfinite(rate[k]) && std::isfinite(previous_rate)) theta += 0.5 * dt * (previous_rate + rate[k]);
      if (std::isfinite(rate[k])) out.flexion_gyro_rad[k] = theta;
      previous_rate = rate[k];
    }
  }

  // The accelerometer angle's offset: circular mean of theta_acc - theta_gyro over its first usable span.
  double sum_c = 0.0, sum_s = 0.0;
  long first_acc = -1;
  for (std::size_t k = 0; k < acc_raw.size(); ++k) {
    if (!std::isfinite(acc_raw[k]) || !std::isfinite(out.flexion_gyro_rad[k])) continue;
    if (first_acc < 0) first_acc = static_cast<long>(k);
    if (static_cast<double>(static_cast<long>(k) - first_acc) * dt > options.offset_span_s) break;
    const double d = acc_raw[k] - out.flexion_gyro_rad[k];
    sum_c += std::cos(d);
    sum_s += std::sin(d);
  }
  out.acc_offset_rad = first_acc >= 0 ? std::atan2(sum_s, sum_c) : 0.0;

  // The complementary filter, in the gyroscope integral's frame (zero at the first sample).
  double theta = 0.0, previous_rate = kNaN;
  for (std::size_t k = 0; k < rate.size(); ++k) {
    if (std::isfinite(rate[k]) && std::isfinite(previous_rate)) theta += 0.5 * dt * (previous_rate + rate[k]);
    previous_rate = rate[k];
    if (std::isfinite(acc_raw[k]) && k > 0) {
      // Unwrap against the prediction: the accelerometer angle is known modulo 2 pi.
      const double acc = theta + std::remainder(acc_raw[k] - out.acc_offset_rad - theta, 2.0 * M_PI);
      out.flexion_acc_rad[k] = sign * acc;
      theta = options.acc_weight * acc + (1.0 - options.acc_weight) * theta;
      ++out.acc_samples_used;
    }
    if (std::isfinite(rate[k])) out.flexion_rad[k] = sign * theta;
    if (std::isfinite(out.flexion_gyro_rad[k])) out.flexion_gyro_rad[k] *= sign;
  }
  return out;
}

}  // namespace imualign
