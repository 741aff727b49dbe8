#include "imualign/core/small_decompositions.h"
#include "imualign/models/hinge_accelerometer.h"

#include <fmt/format.h>

#include <cmath>

#include "imualign/core/error.h"
#include "imualign/core/physical_limits.h"
#include "imualign/geometry/rotation.h"
#include "imualign/models/sphere_chart.h"

namespace imualign {

namespace {

// Cost evaluations carry rounding of about this fraction of the signal energy (as in gauss_newton.cpp).
constexpr double kCostRoundingFloor = 1e-14;
// Eigenvalues of the 10x10 J^T J below this fraction of the largest are dropped from the step: the shift of
// (r_F, r_T) along the axis leaves the cost of an exact hinge unchanged, so J^T J is rank-deficient there.
constexpr double kPositionPseudoInverseCutoff = 1e-10;

using Matrix12 = Eigen::Matrix<double, 12, 12>;
using Vector12 = Eigen::Matrix<double, 12, 1>;
using Tangents = Eigen::Matrix<double, 12, 10>;  // d z / d x, z = (j_F, j_T, r_F, r_T)
using Matrix10 = Eigen::Matrix<double, 10, 10>;
using Vector10 = Eigen::Matrix<double, 10, 1>;

// Gamma as a matrix: omega x (omega x r) + omega_dot x r = (omega omega^T - |omega|^2 I + [omega_dot]_x) r.
Eigen::Matrix3d gamma_matrix(const Eigen::Vector3d& w, const Eigen::Vector3d& w_dot) {
  Eigen::Matrix3d g = w * w.transpose() - w.squaredNorm() * Eigen::Matrix3d::Identity();
  g(0, 1) -= w_dot.z(), g(0, 2) += w_dot.y();
  g(1, 0) += w_dot.z(), g(1, 2) -= w_dot.x();
  g(2, 0) -= w_dot.y(), g(2, 1) += w_dot.x();
  return g;
}

struct SampleRows {
  double e_p = 0.0, e_n = 0.0;
  Vector12 d_p = Vector12::Zero(), d_n = Vector12::Zero();  // gradients w.r.t. z
};

// Both residuals of sample t and their gradients with respect to z = (j_F, j_T, r_F, r_T). The raw projection
// form: e_p on the readings themselves, e_n and the r gradients zero.
template <bool kJacobian>
SampleRows sample_rows(const Series3& wf_series, const Series3& wt_series, const HingeAccelerometers& acc,
                       Eigen::Index t, const Eigen::Vector3d& jf, const Eigen::Vector3d& jt,
                       const Eigen::Vector3d& rf, const Eigen::Vector3d& rt, double weight, double norm_guard,
                       AccelerometerResiduals form) {
  SampleRows s;
  if (form == AccelerometerResiduals::raw_projection) {
    const Eigen::Vector3d af = acc.acc_femur_in_sensor.row(t).transpose();
    const Eigen::Vector3d at = acc.acc_tibia_in_sensor.row(t).transpose();
    s.e_p = weight * (jf.dot(af) - jt.dot(at));
    if constexpr (kJacobian) {
      s.d_p.segment<3>(0) = weight * af;
      s.d_p.segment<3>(3) = -weight * at;
    }
    return s;
  }
  const Eigen::Matrix3d gf =
      gamma_matrix(wf_series.row(t).transpose(), acc.omega_dot_femur_in_sensor.row(t).transpose());
  const Eigen::Matrix3d gt =
      gamma_matrix(wt_series.row(t).transpose(), acc.omega_dot_tibia_in_sensor.row(t).transpose());
  const Eigen::Vector3d cf = acc.acc_femur_in_sensor.row(t).transpose() + gf * rf;
  const Eigen::Vector3d ct = acc.acc_tibia_in_sensor.row(t).transpose() + gt * rt;
  const double nf = cf.norm(), nt = ct.norm();
  s.e_p = weight * (jf.dot(cf) - jt.dot(ct));
  s.e_n = weight * (nf - nt);
  if constexpr (kJacobian) {
    s.d_p.segment<3>(0) = weight * cf;
    s.d_p.segment<3>(3) = -weight * ct;
    s.d_p.segment<3>(6) = weight * (gf.transpose() * jf);
    s.d_p.segment<3>(9) = -weight * (gt.transpose() * jt);
    if (nf > norm_guard) s.d_n.segment<3>(6) = weight * (gf.transpose() * cf) / nf;
    if (nt > norm_guard) s.d_n.segment<3>(9) = -weight * (gt.transpose() * ct) / nt;
  }
  return s;
}

}  // namespace

void check_hinge_accelerometers(const Series3& omega_femur, const Series3& omega_tibia,
                                const HingeAccelerometers& acc) {
  const Eigen::Index n = omega_femur.rows();
  require(omega_tibia.rows() == n, "hinge accelerometer term: femur and tibia gyroscope lengths differ");
  require(acc.acc_femur_in_sensor.rows() == n && acc.acc_tibia_in_sensor.rows() == n &&
              acc.omega_dot_femur_in_sensor.rows() == n && acc.omega_dot_tibia_in_sensor.rows() == n,
          fmt::format("hinge accelerometer term: accelerometer and angular-acceleration series must have the {} "
                      "samples of the gyroscope series",
                      n));
  require(acc.acc_femur_in_sensor.allFinite() && acc.acc_tibia_in_sensor.allFinite() &&
              acc.omega_dot_femur_in_sensor.allFinite() && acc.omega_dot_tibia_in_sensor.allFinite(),
          "hinge accelerometer term: non-finite accelerometer or angular-acceleration sample");
  require_plausible_imu(acc.acc_femur_in_sensor, ImuQuantity::accelerometer, "hinge accelerometer term",
                        "acc_femur_in_sensor");
  require_plausible_imu(acc.acc_tibia_in_sensor, ImuQuantity::accelerometer, "hinge accelerometer term",
                        "acc_tibia_in_sensor");
}

namespace {

// 1/2 sum e^2 of the accelerometer residuals; with kJacobian also J_z^T J_z and J_z^T e (z-space, 12).
template <bool kJacobian>
double accumulate(const Series3& wf, const Series3& wt, const HingeAccelerometers& acc, const Eigen::Vector3d& jf,
                  const Eigen::Vector3d& jt, const Eigen::Vector3d& rf, const Eigen::Vector3d& rt, double weight,
                  AccelerometerResiduals form, Matrix12* h, Vector12* g) {
  double sum = 0.0;
  if constexpr (kJacobian) {
    h->setZero();
    g->setZero();
  }
  for (Eigen::Index t = 0; t < wf.rows(); ++t) {
    const SampleRows s = sample_rows<kJacobian>(wf, wt, acc, t, jf, jt, rf, rt, weight, 1e-9, form);
    sum += s.e_p * s.e_p + s.e_n * s.e_n;
    if constexpr (kJacobian) {
      h->selfadjointView<Eigen::Lower>().rankUpdate(s.d_p);
      h->selfadjointView<Eigen::Lower>().rankUpdate(s.d_n);
      *g += s.e_p * s.d_p + s.e_n * s.d_n;
    }
  }
  if constexpr (kJacobian) *h = h->selfadjointView<Eigen::Lower>();
  return 0.5 * sum;
}

Tangents chart_tangents(const SphereChart& cf, const SphereChart& ct) {
  Tangents t = Tangents::Zero();
  t.block<3, 1>(0, 0) = cf.t1;
  t.block<3, 1>(0, 1) = cf.t2;
  t.block<3, 1>(3, 2) = ct.t1;
  t.block<3, 1>(3, 3) = ct.t2;
  t.block<6, 6>(6, 4).setIdentity();
  return t;
}

struct Linearization {
  double cost = 0.0;
  Matrix10 jtj = Matrix10::Zero();
  Vector10 jte = Vector10::Zero();
};

Linearization linearize(const AxisPairProblem& gyro, const Series3& wf, const Series3& wt,
                        const HingeAccelerometers& acc, double weight, AccelerometerResiduals form,
                        const SphereChart& cf, const SphereChart& ct, const Eigen::Vector3d& rf,
                        const Eigen::Vector3d& rt) {
  Linearization l;
  Eigen::Matrix4d jtj4;
  Eigen::Vector4d jte4;
  l.cost = gyro.linearize_at(cf, ct, jtj4, jte4);
  Matrix12 h;
  Vector12 g;
  l.cost += accumulate<true>(wf, wt, acc, cf.j, ct.j, rf, rt, weight, form, &h, &g);
  const Tangents tz = chart_tangents(cf, ct);
  l.jtj = tz.transpose() * h * tz;
  l.jte = tz.transpose() * g;
  l.jtj.topLeftCorner<4, 4>() += jtj4;
  l.jte.head<4>() += jte4;
  return l;
}

Vector10 pseudo_inverse_step(const Matrix10& jtj, const Vector10& jte) {
  const SymmetricEigen<10> eig = symmetric_eigen<10>(jtj);
  const Vector10& lambda = eig.values;
  const double cutoff = kPositionPseudoInverseCutoff * std::max(lambda(9), 0.0);
  Vector10 coeff = eig.vectors.transpose() * (-jte);
  for (int k = 0; k < 10; ++k) coeff(k) = lambda(k) > cutoff && lambda(k) > 0.0 ? coeff(k) / lambda(k) : 0.0;
  return eig.vectors * coeff;
}

}  // namespace

Series3 angular_acceleration(const Series3& omega_in_sensor, double sample_rate_hz) {
  require(std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0, "angular_acceleration: sample rate must be > 0");
  const Eigen::Index n = omega_in_sensor.rows();
  Series3 out = Series3::Zero(n, 3);
  if (n < 2) return out;
  for (Eigen::Index t = 0; t < n; ++t) {
    const Eigen::Index lo = t == 0 ? 0 : t - 1;
    const Eigen::Index hi = t == n - 1 ? n - 1 : t + 1;
    out.row(t) = (omega_in_sensor.row(hi) - omega_in_sensor.row(lo)) * (sample_rate_hz / static_cast<double>(hi - lo));
  }
  return out;
}

void hinge_acceleration_residuals(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                  const HingeAccelerometers& acc, const HingePositionParameters& x, double weight,
                                  Eigen::VectorXd& residuals, Eigen::MatrixXd* jacobian, double norm_guard,
                                  AccelerometerResiduals form) {
  check_hinge_accelerometers(omega_femur_in_sensor, omega_tibia_in_sensor, acc);
  const Eigen::Index n = omega_femur_in_sensor.rows();
  const Eigen::Vector3d jf = unit_from_spherical(x(0), x(1));
  const Eigen::Vector3d jt = unit_from_spherical(x(2), x(3));
  const Eigen::Vector3d rf = x.segment<3>(4), rt = x.segment<3>(7);
  Tangents tz = Tangents::Zero();
  tz.block<3, 1>(0, 0) = spherical_d_theta(x(0), x(1));
  tz.block<3, 1>(0, 1) = spherical_d_phi(x(0), x(1));
  tz.block<3, 1>(3, 2) = spherical_d_theta(x(2), x(3));
  tz.block<3, 1>(3, 3) = spherical_d_phi(x(2), x(3));
  tz.block<6, 6>(6, 4).setIdentity();
  const Eigen::Index per = accelerometer_rows_per_sample(form);
  residuals.resize(per * n);
  if (jacobian) jacobian->setZero(per * n, 10);
  for (Eigen::Index t = 0; t < n; ++t) {
    const SampleRows s = jacobian ? sample_rows<true>(omega_femur_in_sensor, omega_tibia_in_sensor, acc, t, jf, jt,
                                                      rf, rt, weight, norm_guard, form)
                                  : sample_rows<false>(omega_femur_in_sensor, omega_tibia_in_sensor, acc, t, jf, jt,
                                                       rf, rt, weight, norm_guard, form);
    residuals(per * t) = s.e_p;
    if (per == 2) residuals(per * t + 1) = s.e_n;
    if (!jacobian) continue;
    jacobian->row(per * t) = s.d_p.transpose() * tz;
    if (per == 2) jacobian->row(per * t + 1) = s.d_n.transpose() * tz;
  }
}

void shift_to_closest_point(const Eigen::Vector3d& axis_femur, const Eigen::Vector3d& axis_tibia,
                            Eigen::Vector3d& joint_femur, Eigen::Vector3d& joint_tibia) {
  const Eigen::Vector3d jf = axis_femur.normalized(), jt = axis_tibia.normalized();
  const double s = -0.5 * (joint_femur.dot(jf) + joint_tibia.dot(jt));
  joint_femur += s * jf;
  joint_tibia += s * jt;
}

double hinge_acceleration_cost(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                               const HingeAccelerometers& acc, const AxisPair& axes, const Eigen::Vector3d& joint_femur,
                               const Eigen::Vector3d& joint_tibia, double weight, AccelerometerResiduals form) {
  check_hinge_accelerometers(omega_femur_in_sensor, omega_tibia_in_sensor, acc);
  return accumulate<false>(omega_femur_in_sensor, omega_tibia_in_sensor, acc, axes.femur.normalized(),
                           axes.tibia.normalized(), joint_femur, joint_tibia, weight, form, nullptr, nullptr);
}

HingePositionRun gauss_newton_with_accelerometers(const AxisPairProblem& gyro, const Series3& omega_femur_in_sensor,
                                                  const Series3& omega_tibia_in_sensor, const HingeAccelerometers& acc,
                                                  double weight, const AxisPair& start, double energy,
                                                  const GaussNewtonSettings& settings, AccelerometerResiduals form) {
  check_hinge_accelerometers(omega_femur_in_sensor, omega_tibia_in_sensor, acc);
  const Series3& wf = omega_femur_in_sensor;
  const Series3& wt = omega_tibia_in_sensor;
  HingePositionRun run;
  run.axes = {start.femur.normalized(), start.tibia.normalized()};
  SphereChart cf = chart_at(run.axes.femur);
  SphereChart ct = chart_at(run.axes.tibia);
  Linearization lin = linearize(gyro, wf, wt, acc, weight, form, cf, ct, run.joint_femur, run.joint_tibia);
  const double floor = kCostRoundingFloor * energy;
  for (int it = 1; it <= settings.max_iterations; ++it) {
    run.iterations = it;
    const Vector10 step = pseudo_inverse_step(lin.jtj, lin.jte);
    const double slope = lin.jte.dot(step);
    const double predicted = -0.5 * slope;
    if (predicted <= settings.relative_tolerance * lin.cost + floor) {
      run.converged = true;
      run.termination = "converged: predicted decrease below the relative tolerance";
      break;
    }
    AxisPair trial;
    Eigen::Vector3d trial_rf = run.joint_femur, trial_rt = run.joint_tibia;
    const std::optional<double> alpha = armijo_backtrack(lin.cost, slope, settings, [&](double a, int /*halvings*/) {
      trial.femur = retract(cf, a * step(0), a * step(1));
      trial.tibia = retract(ct, a * step(2), a * step(3));
      trial_rf = run.joint_femur + a * step.segment<3>(4);
      trial_rt = run.joint_tibia + a * step.segment<3>(7);
      return gyro.solver_cost(trial) +
             accumulate<false>(wf, wt, acc, trial.femur, trial.tibia, trial_rf, trial_rt, weight, form, nullptr,
                               nullptr);
    });
    if (!alpha) {
      run.converged = false;
      run.termination = line_search_failure(settings);
      break;
    }
    const double previous = lin.cost;
    run.axes = trial;
    run.joint_femur = trial_rf;
    run.joint_tibia = trial_rt;
    cf = chart_at(run.axes.femur);
    ct = chart_at(run.axes.tibia);
    lin = linearize(gyro, wf, wt, acc, weight, form, cf, ct, run.joint_femur, run.joint_tibia);
    if (previous - lin.cost <= settings.relative_tolerance * previous + floor) {
      run.converged = true;
      run.termination = "converged: relative cost decrease below the tolerance";
      break;
    }
    if (it == settings.max_iterations) {
      run.termination = fmt::format("not converged: iteration cap {} reached", settings.max_iterations);
    }
  }
  run.cost = lin.cost;
  run.jtj = lin.jtj;
  return run;
}

}  // namespace imualign
