#include "imualign/core/small_decompositions.h"
#include "imualign/models/hinge.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <limits>
#include <nlopt.hpp>
#include <optional>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/core/physical_limits.h"
#include "imualign/geometry/rotation.h"
#include "imualign/models/gauss_newton.h"
#include "imualign/models/sphere_chart.h"
#include "imualign/models/sphere_quadratic.h"

namespace imualign {

void HingeOptions::validate() const {
  require(max_iterations >= 1, "HingeOptions.max_iterations must be >= 1");
  require(relative_tolerance > 0.0 && relative_tolerance < 1.0, "HingeOptions.relative_tolerance must be in (0, 1)");
  require(armijo_c1 > 0.0 && armijo_c1 < 0.5, "HingeOptions.armijo_c1 must be in (0, 0.5)");
  require(max_backtracks >= 1, "HingeOptions.max_backtracks must be >= 1");
  require(cross_guard >= 0.0, "HingeOptions.cross_guard must be >= 0");
  require(multi_starts >= 0, "HingeOptions.multi_starts must be >= 0");
  require(min_rate_rad_s >= 0.0, "HingeOptions.min_rate_rad_s must be >= 0");
  require(distinct_minimum_deg > 0.0, "HingeOptions.distinct_minimum_deg must be > 0");
  require(min_condition_ratio >= 0.0 && min_condition_ratio < 1.0,
          "HingeOptions.min_condition_ratio must be in [0, 1)");
  require(min_excitation_rad_s >= 0.0, "HingeOptions.min_excitation_rad_s must be >= 0");
  require(screening_samples == 0 || screening_samples >= 10, "HingeOptions.screening_samples must be 0 or >= 10");
  require(initial_axis_femur.has_value() == initial_axis_tibia.has_value(),
          "HingeOptions: give both initial_axis_femur and initial_axis_tibia, or neither");
  if (initial_axis_femur) {
    // A finite axis whose squared norm overflows (1e200) would normalise to the zero vector.
    const auto usable = [](const Eigen::Vector3d& a) { return std::isfinite(a.squaredNorm()) && a.norm() > 0.0; };
    require(usable(*initial_axis_femur) && usable(*initial_axis_tibia),
            "HingeOptions: initial axes must be finite and non-zero, with a squared norm that does not overflow");
  }
  require(multi_starts > 0 || data_driven_start || initial_axis_femur.has_value(),
          "HingeOptions: no start (multi_starts == 0, no data-driven start, no initial axes)");
  require(std::isfinite(accelerometer_weight) && accelerometer_weight >= 0.0,
          fmt::format("HingeOptions.accelerometer_weight must be a finite number >= 0 (s/m; 0 disables the "
                      "accelerometer term), got {}",
                      accelerometer_weight));
  require(!accelerometer_variance_weighting || accelerometer_weight > 0.0,
          "HingeOptions.accelerometer_variance_weighting needs accelerometer_weight > 0 (the first weight, s/m)");
  require(accelerometer_weight == 0.0 || solver == HingeSolver::gauss_newton,
          "HingeOptions.accelerometer_weight > 0 needs solver gauss_newton (the accelerometer term has no nlopt "
          "backend)");
}

namespace {

GaussNewtonSettings gauss_newton_settings(const HingeOptions& o) {
  GaussNewtonSettings s;
  s.max_iterations = o.max_iterations;
  s.relative_tolerance = o.relative_tolerance;
  s.armijo_c1 = o.armijo_c1;
  s.max_backtracks = o.max_backtracks;
  s.exact_hessian = o.exact_hessian;
  return s;
}

// NLopt: re-centre the chart and restart while the solution lies farther than this (rad) from the chart centre,
// so the spherical pole (90 deg away) is never approached.
constexpr double kChartRecentreRad = 1.0;
constexpr int kMaxChartRestarts = 4;
constexpr int kNloptMaxEvaluations = 5000;

// One hinge cost 1/2 sum e^2 and its Gauss-Newton linearisation in the charts centred at the current axes.
// (Eq. 3: solver_cost is the O(1) quadratic form; cost() is the accurate sum for reporting.)
class HingeProblem : public AxisPairProblem {
 public:
  virtual bool flip_changes_cost() const = 0;
  virtual int rows_per_sample() const = 0;
  // Cost and gradient in global spherical x of the data re-expressed in the chart frames (x = 0 is the pair of
  // chart centres), through the public residual functions: the NLopt backend's independent path.
  using SphericalObjective = std::function<double(const Eigen::Vector4d& x, Eigen::Vector4d* gradient)>;
  virtual SphericalObjective spherical_objective(const Eigen::Matrix3d& femur_chart,
                                                 const Eigen::Matrix3d& tibia_chart) const = 0;
};

// Eq. (2): e_t = |w_T x j_T| - |w_F x j_F|.
// With the chart (j, t1, t2) orthonormal, w = (w.j) j + (w.t1) t1 + (w.t2) t2, so |w x j| = |(w.t1, w.t2)| and
// d|w x j|/d(tangent t_k) = -(w.j)(w.t_k) / |w x j|: three dot products per bone and sample give the residual and its
// Jacobian row. The data are kept column by column, zero-padded to whole blocks of kLanes samples (a zero rate has
// a zero residual and, below the guard, a zero Jacobian row, so padding adds nothing), and the fused pass over cost,
// J^T J and J^T e runs on kLanes samples at a time in Eigen packets.
class NormProblem final : public HingeProblem {
 public:
  NormProblem(const Series3& omega_femur, const Series3& omega_tibia, double guard)
      : omega_femur_(omega_femur), omega_tibia_(omega_tibia), guard_(guard) {
    const Eigen::Index n = omega_femur.rows();
    padded_ = (n + kLanes - 1) / kLanes * kLanes;
    columns_.setZero(padded_, 6);
    columns_.topLeftCorner(n, 3) = omega_femur;
    columns_.block(0, 3, n, 3) = omega_tibia;
  }

  double cost(const AxisPair& axes) const override {
    return accumulate<false>(chart_at(axes.femur), chart_at(axes.tibia), nullptr, nullptr);
  }

  double linearize_at(const SphereChart& cf, const SphereChart& ct, Eigen::Matrix4d& jtj, Eigen::Vector4d& jte) const override {
    return accumulate<true>(cf, ct, &jtj, &jte);
  }

  bool flip_changes_cost() const override { return false; }
  int rows_per_sample() const override { return 1; }

  SphericalObjective spherical_objective(const Eigen::Matrix3d& femur_chart,
                                         const Eigen::Matrix3d& tibia_chart) const override {
    Series3 wf = omega_femur_ * femur_chart;  // rows (C^T w)^T: the data in the chart frame
    Series3 wt = omega_tibia_ * tibia_chart;
    return
        [wf = std::move(wf), wt = std::move(wt), guard = guard_](const Eigen::Vector4d& x, Eigen::Vector4d* gradient) {
          Eigen::VectorXd e;
          Eigen::MatrixXd jac;
          hinge_norm_residuals(wf, wt, x, e, gradient ? &jac : nullptr, guard);
          if (gradient) *gradient = jac.transpose() * e;
          return 0.5 * e.squaredNorm();
        };
  }

 private:
  static constexpr int kLanes = 2;
  static constexpr int kChunk = 64;  // samples per chunk, a multiple of kLanes
  using Lane = Eigen::Array<double, kLanes, 1>;

  // Returns 1/2 sum e^2 at the chart centres; with kJacobian, also J^T J and J^T e w.r.t. (a_F, b_F, a_T, b_T).
  template <bool kJacobian>
  double accumulate(const SphereChart& cf, const SphereChart& ct, Eigen::Matrix4d* jtj, Eigen::Vector4d* jte) const {
    const double* fx = columns_.col(0).data();
    const double* fy = columns_.col(1).data();
    const double* fz = columns_.col(2).data();
    const double* tx = columns_.col(3).data();
    const double* ty = columns_.col(4).data();
    const double* tz = columns_.col(5).data();
    // The 10 distinct entries of J^T J, J^T e and the cost, one partial sum per lane.
    Lane h00 = Lane::Zero(), h01 = Lane::Zero(), h02 = Lane::Zero(), h03 = Lane::Zero(), h11 = Lane::Zero(),
         h12 = Lane::Zero(), h13 = Lane::Zero(), h22 = Lane::Zero(), h23 = Lane::Zero(), h33 = Lane::Zero();
    Lane g0 = Lane::Zero(), g1 = Lane::Zero(), g2 = Lane::Zero(), g3 = Lane::Zero(), sum = Lane::Zero();
    auto dot = [](const Eigen::Vector3d& v, const Lane& x, const Lane& y, const Lane& z) {
      return v.x() * x + v.y() * y + v.z() * z;
    };
    // Per chunk, a first pass computes the Jacobian rows and residuals (the square roots and divisions, independent
    // from sample to sample) and a second one accumulates them, so the long-latency operations overlap.
    std::array<std::array<double, kChunk>, 5> rows;  // r0, r1, r2, r3, e of the chunk's samples
    for (Eigen::Index begin = 0; begin < padded_; begin += kChunk) {
      const Eigen::Index end = std::min<Eigen::Index>(padded_, begin + kChunk);
      for (Eigen::Index t = begin; t < end; t += kLanes) {
        const Lane wfx = Lane::Map(fx + t), wfy = Lane::Map(fy + t), wfz = Lane::Map(fz + t);
        const Lane wtx = Lane::Map(tx + t), wty = Lane::Map(ty + t), wtz = Lane::Map(tz + t);
        const Lane bf1 = dot(cf.t1, wfx, wfy, wfz), bf2 = dot(cf.t2, wfx, wfy, wfz);
        const Lane bt1 = dot(ct.t1, wtx, wty, wtz), bt2 = dot(ct.t2, wtx, wty, wtz);
        const Lane nf = (bf1.square() + bf2.square()).sqrt();
        const Lane nt = (bt1.square() + bt2.square()).sqrt();
        const Eigen::Index k = t - begin;
        Lane::Map(&rows[4][k]) = nt - nf;
        if constexpr (kJacobian) {
          // Sign: e contains -|w_F x j_F|.
          Lane sf = dot(cf.j, wfx, wfy, wfz) / nf;
          Lane st = -dot(ct.j, wtx, wty, wtz) / nt;
          if (std::min(nf.minCoeff(), nt.minCoeff()) <= guard_) {  // rare: rows below the guard stay zero
            for (int l = 0; l < kLanes; ++l) {
              if (!(nf(l) > guard_)) sf(l) = 0.0;
              if (!(nt(l) > guard_)) st(l) = 0.0;
            }
          }
          Lane::Map(&rows[0][k]) = sf * bf1;
          Lane::Map(&rows[1][k]) = sf * bf2;
          Lane::Map(&rows[2][k]) = st * bt1;
          Lane::Map(&rows[3][k]) = st * bt2;
        }
      }
      for (Eigen::Index k = 0; k < end - begin; k += kLanes) {
        const Lane e = Lane::Map(&rows[4][k]);
        sum += e.square();
        if constexpr (kJacobian) {
          const Lane r0 = Lane::Map(&rows[0][k]), r1 = Lane::Map(&rows[1][k]), r2 = Lane::Map(&rows[2][k]),
                     r3 = Lane::Map(&rows[3][k]);
          h00 += r0 * r0, h01 += r0 * r1, h02 += r0 * r2, h03 += r0 * r3;
          h11 += r1 * r1, h12 += r1 * r2, h13 += r1 * r3;
          h22 += r2 * r2, h23 += r2 * r3, h33 += r3 * r3;
          g0 += r0 * e, g1 += r1 * e, g2 += r2 * e, g3 += r3 * e;
        }
      }
    }
    if constexpr (kJacobian) {
      *jtj << h00.sum(), h01.sum(), h02.sum(), h03.sum(), h01.sum(), h11.sum(), h12.sum(), h13.sum(), h02.sum(),
          h12.sum(), h22.sum(), h23.sum(), h03.sum(), h13.sum(), h23.sum(), h33.sum();
      *jte << g0.sum(), g1.sum(), g2.sum(), g3.sum();
    }
    return 0.5 * sum.sum();
  }

  const Series3& omega_femur_;
  const Series3& omega_tibia_;
  double guard_;
  Eigen::Index padded_ = 0;
  Eigen::Matrix<double, Eigen::Dynamic, 6> columns_;  // w_F then w_T, column-major, rows padded with zeros
};

// Eq. (3): e_t = (w_T x j_T) - R_t (w_F x j_F) = A_t z, z = (j_F, j_T). The residual is linear in z, so the cost
// is the quadratic form 1/2 z^T M z with M = sum A_t^T A_t, accumulated once; every Gauss-Newton quantity follows
// exactly from M (J^T J = T^T M T, J^T e = T^T M z with T the chart tangents), at O(1) cost per iteration.
class RotationProblem final : public HingeProblem {
 public:
  // One pass over the window: R_t as matrices (for cost()), M, and the relative rate's scatter matrices and RMS
  // (the no-motion check and the data-driven start).
  RotationProblem(const Series3& omega_femur, const Series3& omega_tibia, const RotationSeries& tibia_from_femur)
      : omega_femur_(omega_femur), omega_tibia_(omega_tibia), tibia_from_femur_(tibia_from_femur) {
    // A_t = [-R S_F, S_T] with S = [w]_x. Blocks of A^T A: S_F^T S_F = |w_F|^2 I - w_F w_F^T (R drops out),
    // S_T^T S_T likewise, and the cross block -S_F^T R^T S_T = [w_F]_x [v]_x R^T = (v w_F^T - (w_F.v) I) R^T
    // with v = R^T w_T, i.e. v (R w_F)^T - (w_F.v) R^T. All sums in fixed-size products (a dynamic-size w^T w
    // product goes through Eigen's general matrix product, whose set-up costs more than these 3x3 sums).
    const Eigen::Index n = omega_femur.rows();
    rotations_.resize(static_cast<std::size_t>(n));
    Eigen::Matrix3d scatter_f = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d scatter_t = Eigen::Matrix3d::Zero();
    Eigen::Matrix3d cross = Eigen::Matrix3d::Zero();
    relative_scatter_tibia_.setZero();
    relative_scatter_femur_.setZero();
    for (Eigen::Index t = 0; t < n; ++t) {
      const Eigen::Matrix3d r = tibia_from_femur[static_cast<std::size_t>(t)].toRotationMatrix();
      rotations_[static_cast<std::size_t>(t)] = r;
      const Eigen::Vector3d wf = omega_femur.row(t).transpose();
      const Eigen::Vector3d wt = omega_tibia.row(t).transpose();
      scatter_f.noalias() += wf * wf.transpose();
      scatter_t.noalias() += wt * wt.transpose();
      const Eigen::Vector3d v = r.transpose() * wt;
      const Eigen::Vector3d rwf = r * wf;
      cross.noalias() += v * rwf.transpose();
      cross.noalias() -= wf.dot(v) * r.transpose();
      // The relative rate w_T - R w_F in the tibia frame, and R^T of it (= v - w_F) in the femur frame.
      const Eigen::Vector3d rel_t = wt - rwf;
      const Eigen::Vector3d rel_f = v - wf;
      relative_scatter_tibia_.noalias() += rel_t * rel_t.transpose();
      relative_scatter_femur_.noalias() += rel_f * rel_f.transpose();
    }
    m_.setZero();
    m_.topLeftCorner<3, 3>() = scatter_f.trace() * Eigen::Matrix3d::Identity() - scatter_f;
    m_.bottomRightCorner<3, 3>() = scatter_t.trace() * Eigen::Matrix3d::Identity() - scatter_t;
    m_.topRightCorner<3, 3>() = cross;
    m_.bottomLeftCorner<3, 3>() = cross.transpose();
  }

  /// RMS of the relative rate w_T - R w_F (rad/s).
  double relative_rate_rms() const {
    return std::sqrt(relative_scatter_tibia_.trace() / static_cast<double>(omega_femur_.rows()));
  }
  /// sum v v^T of the relative rate in the tibia and in the femur sensor frame.
  const Eigen::Matrix3d& relative_scatter_tibia() const { return relative_scatter_tibia_; }
  const Eigen::Matrix3d& relative_scatter_femur() const { return relative_scatter_femur_; }

  double cost(const AxisPair& axes) const override {
    // Summed from the residuals rather than the quadratic form, which cancels to rounding near a zero minimum.
    double sum = 0.0;
    for (Eigen::Index t = 0; t < omega_femur_.rows(); ++t) {
      const Eigen::Vector3d wf = omega_femur_.row(t).transpose();
      const Eigen::Vector3d wt = omega_tibia_.row(t).transpose();
      sum += (wt.cross(axes.tibia) - rotations_[static_cast<std::size_t>(t)] * wf.cross(axes.femur)).squaredNorm();
    }
    return 0.5 * sum;
  }

  bool solver_cost_is_exact() const override { return false; }
  double solver_cost(const AxisPair& axes) const override {
    Eigen::Matrix<double, 6, 1> z;
    z << axes.femur, axes.tibia;
    return std::max(0.0, 0.5 * z.dot(m_ * z));
  }

  double linearize_at(const SphereChart& cf, const SphereChart& ct, Eigen::Matrix4d& jtj, Eigen::Vector4d& jte) const override {
    return sphere_pair_quadratic(m_, cf, ct, jtj, jte);
  }

  bool hessian_at(const SphereChart& cf, const SphereChart& ct, Eigen::Matrix4d& hessian) const override {
    Eigen::Matrix4d jtj;
    Eigen::Vector4d jte;
    sphere_pair_quadratic(m_, cf, ct, jtj, jte, &hessian);
    return true;
  }

  bool flip_changes_cost() const override { return true; }
  int rows_per_sample() const override { return 3; }

  SphericalObjective spherical_objective(const Eigen::Matrix3d& femur_chart,
                                         const Eigen::Matrix3d& tibia_chart) const override {
    Series3 wf = omega_femur_ * femur_chart;
    Series3 wt = omega_tibia_ * tibia_chart;
    const Eigen::Quaterniond qf(femur_chart);
    const Eigen::Quaterniond qt(tibia_chart);
    RotationSeries r(tibia_from_femur_.size());
    for (std::size_t t = 0; t < r.size(); ++t) r[t] = (qt.conjugate() * tibia_from_femur_[t] * qf).normalized();
    return [wf = std::move(wf), wt = std::move(wt), r = std::move(r)](const Eigen::Vector4d& x,
                                                                      Eigen::Vector4d* gradient) {
      Eigen::VectorXd e;
      Eigen::MatrixXd jac;
      hinge_rotation_residuals(wf, wt, r, x, e, gradient ? &jac : nullptr);
      if (gradient) *gradient = jac.transpose() * e;
      return 0.5 * e.squaredNorm();
    };
  }

 private:
  const Series3& omega_femur_;
  const Series3& omega_tibia_;
  const RotationSeries& tibia_from_femur_;
  std::vector<Eigen::Matrix3d> rotations_;  // R_t
  Matrix6d m_;
  Eigen::Matrix3d relative_scatter_tibia_, relative_scatter_femur_;
};

// NLopt LBFGS on the same cost, evaluated through the public residual functions in a chart centred at the current
// estimate (re-expressed data), restarted with a re-centred chart while the solution drifts far from the centre.
AxisPairRun nlopt_run(const HingeProblem& problem, const AxisPair& start) {
  AxisPairRun run;
  run.axes = {start.femur.normalized(), start.tibia.normalized()};
  for (int restart = 0; restart < kMaxChartRestarts; ++restart) {
    const Eigen::Matrix3d cf = chart_matrix(chart_at(run.axes.femur));
    const Eigen::Matrix3d ct = chart_matrix(chart_at(run.axes.tibia));
    nlopt::opt opt(nlopt::LD_LBFGS, 4);
    struct Context {
      HingeProblem::SphericalObjective objective;
      int evaluations = 0;
    } context{problem.spherical_objective(cf, ct)};
    opt.set_min_objective(
        [](const std::vector<double>& x, std::vector<double>& grad, void* data) -> double {
          auto* c = static_cast<Context*>(data);
          ++c->evaluations;
          const Eigen::Vector4d xv(x[0], x[1], x[2], x[3]);
          Eigen::Vector4d g;
          const double f = c->objective(xv, grad.empty() ? nullptr : &g);
          for (std::size_t k = 0; k < grad.size(); ++k) grad[k] = g(static_cast<Eigen::Index>(k));
          return f;
        },
        &context);
    opt.set_ftol_rel(1e-15);
    opt.set_xtol_abs(1e-13);
    opt.set_maxeval(kNloptMaxEvaluations);
    std::vector<double> x(4, 0.0);
    double f = 0.0;
    nlopt::result status = nlopt::FAILURE;
    try {
      status = opt.optimize(x, f);
    } catch (const nlopt::roundoff_limited&) {
      status = nlopt::ROUNDOFF_LIMITED;  // x holds the best point found; rounding limits further progress
    } catch (const std::runtime_error&) {
      status = nlopt::FAILURE;
    }
    run.iterations += context.evaluations;
    run.axes.femur = cf * unit_from_spherical(x[0], x[1]);
    run.axes.tibia = ct * unit_from_spherical(x[2], x[3]);
    run.converged = status > 0 || status == nlopt::ROUNDOFF_LIMITED;
    run.termination = fmt::format("{}: nlopt LD_LBFGS status {}", run.converged ? "converged" : "not converged",
                                  static_cast<int>(status));
    const double moved = std::max(std::hypot(x[0], x[1]), std::hypot(x[2], x[3]));
    if (moved < kChartRecentreRad || !run.converged) break;
  }
  run.cost = problem.cost(run.axes);
  return run;
}

void check_hinge_inputs(const Series3& omega_femur, const Series3& omega_tibia, const RotationSeries* tibia_from_femur) {
  require(omega_femur.rows() > 0, "hinge model: empty window");
  require(omega_femur.rows() == omega_tibia.rows(),
          fmt::format("hinge model: {} femur and {} tibia samples", omega_femur.rows(), omega_tibia.rows()));
  require(omega_femur.allFinite() && omega_tibia.allFinite(), "hinge model: non-finite angular velocity");
  // A rate no gyroscope reads (a corrupt 1e150 sample, also one whose square would overflow the cost) would pull
  // the axes towards itself and still converge.
  require_plausible_imu(omega_femur, ImuQuantity::gyroscope, "hinge model", "omega_femur_in_sensor");
  require_plausible_imu(omega_tibia, ImuQuantity::gyroscope, "hinge model", "omega_tibia_in_sensor");
  if (tibia_from_femur) {
    require(tibia_from_femur->size() == static_cast<std::size_t>(omega_femur.rows()),
            fmt::format("hinge model: {} relative orientations for {} samples", tibia_from_femur->size(),
                        omega_femur.rows()));
    for (const auto& q : *tibia_from_femur) {
      // A non-finite coefficient makes the squared norm NaN or infinite, which fails the comparison too.
      if (!(std::abs(q.squaredNorm() - 1.0) <= 2e-6)) {
        throw InputError("hinge model: relative orientation is not a unit quaternion");
      }
    }
  }
}

HingeResult solve(const HingeProblem& problem, const Series3& omega_femur, const Series3& omega_tibia,
                  const std::vector<AxisPair>& starts, const HingeOptions& options,
                  const HingeProblem* screening = nullptr, double screening_energy = 0.0) {
  HingeResult result;
  result.samples_used = static_cast<int>(omega_femur.rows());
  result.second_minimum_cost = std::numeric_limits<double>::quiet_NaN();
  result.second_minimum_angle_deg = std::numeric_limits<double>::quiet_NaN();
  result.second_minimum_tibia_angle_deg = std::numeric_limits<double>::quiet_NaN();
  const double energy = 0.5 * (omega_femur.squaredNorm() + omega_tibia.squaredNorm());

  const GaussNewtonSettings settings = gauss_newton_settings(options);
  auto run_from = [&](const AxisPair& start) {
    return options.solver == HingeSolver::gauss_newton ? gauss_newton(problem, start, energy, settings)
                                                       : nlopt_run(problem, start);
  };
  std::vector<AxisPairRun> runs;
  int screened_distinct = -1;
  if (screening && starts.size() > 1 && options.solver == HingeSolver::gauss_newton) {
    // Screen every start on the thinned window, then refine the two lowest distinct minima on the full one.
    const GaussNewtonSettings loose = screening_settings(settings);
    const Screening screened =
        screen_starts(*screening, starts, screening_energy, loose, options.distinct_minimum_deg);
    screened_distinct = screened.distinct;
    // The best is refined to full precision; the runner-up only for reporting, with the screening budget (a
    // large-residual minimum is where Gauss-Newton converges only linearly).
    for (std::size_t p : screened.picked) {
      const AxisPair& axes = screened.runs[p].axes;
      runs.push_back(runs.empty() ? run_from(axes) : gauss_newton(problem, axes, energy, loose));
    }
    result.starts = static_cast<int>(screened.runs.size());
  } else {
    for (const AxisPair& start : starts) {
      runs.push_back(run_from(start));
      if (options.sign_flip && problem.flip_changes_cost()) {
        const AxisPairRun& first = runs.back();
        runs.push_back(run_from({first.axes.femur, -first.axes.tibia}));
      }
    }
    result.starts = static_cast<int>(runs.size());
  }

  // Lowest cost first, converged runs before unconverged ones.
  const std::vector<std::size_t> order = rank_runs(runs);
  const AxisPairRun& best = runs[order.front()];

  // Distinct minima: Eq. (2) axes are sign-free one by one; Eq. (3) only as a pair, (j_F, j_T) ~ (-j_F, -j_T).
  const AxisPairAngles angles = [&](const AxisPair& a, const AxisPair& b) {
    const double femur = axis_angle_deg(a.femur, b.femur);
    double tibia = axis_angle_deg(a.tibia, b.tibia);
    if (problem.flip_changes_cost()) {
      const double s = a.femur.dot(b.femur) < 0.0 ? -1.0 : 1.0;
      tibia = direction_angle_deg(a.tibia, s * b.tibia);
    }
    return std::pair<double, double>(femur, tibia);
  };
  const std::vector<std::size_t> distinct = distinct_runs(runs, order, angles, options.distinct_minimum_deg);
  result.distinct_minima = std::max(static_cast<int>(distinct.size()), screened_distinct);
  if (distinct.size() >= 2 && distinct.front() == order.front()) {
    const auto [af, at] = angles(runs[distinct[1]].axes, best.axes);
    result.second_minimum_cost = problem.cost(runs[distinct[1]].axes);
    result.second_minimum_angle_deg = af;
    result.second_minimum_tibia_angle_deg = at;
  }

  const double sf = canonical_sign(best.axes.femur);
  const double st = problem.flip_changes_cost() ? sf : canonical_sign(best.axes.tibia);
  result.axis_femur_in_sensor = sf * best.axes.femur.normalized();
  result.axis_tibia_in_sensor = st * best.axes.tibia.normalized();
  result.converged = best.converged;
  result.iterations = best.iterations;
  result.final_cost = problem.solver_cost_is_exact() ? best.cost : problem.cost(best.axes);
  result.residual_rms = std::sqrt(2.0 * result.final_cost / (problem.rows_per_sample() * omega_femur.rows()));

  // Identifiability from the Gauss-Newton normal matrix at the estimate.
  Eigen::Matrix4d jtj;
  if (best.jtj) {
    jtj = *best.jtj;
  } else {
    Eigen::Vector4d jte;
    problem.linearize(best.axes, jtj, jte);
  }
  result.normal_matrix = jtj;
  result.residual_rows = problem.rows_per_sample() * static_cast<int>(omega_femur.rows());
  const NormalMatrixSpectrum spectrum = normal_matrix_spectrum(jtj, omega_femur.rows());
  result.condition_ratio = spectrum.condition_ratio;
  result.excitation_rad_s = spectrum.excitation_rad_s;
  if (result.condition_ratio < options.min_condition_ratio) {
    result.identifiable = false;
    result.termination = fmt::format(
        "not identifiable: J^T J condition ratio {:.3g} < {:.3g} (a bone held still or no relative rotation leaves "
        "an axis direction unconstrained); solver: {}",
        result.condition_ratio, options.min_condition_ratio, best.termination);
  } else if (result.excitation_rad_s < options.min_excitation_rad_s) {
    result.identifiable = false;
    result.termination =
        fmt::format("not identifiable: weakest parameter direction excited by {:.3g} rad/s RMS < {:.3g}; solver: {}",
                    result.excitation_rad_s, options.min_excitation_rad_s, best.termination);
  } else {
    result.identifiable = true;
    result.termination = best.termination;
  }
  return result;
}

std::vector<AxisPair> quasi_random_starts(int count) {
  std::vector<AxisPair> starts;
  for (int i = 1; i <= count; ++i) {
    starts.push_back({hemisphere(radical_inverse(i, 2), radical_inverse(i, 3)),
                      hemisphere(radical_inverse(i, 5), radical_inverse(i, 7))});
  }
  return starts;
}

HingeResult no_motion(const Series3& omega, const std::string& why) {
  HingeResult r;
  r.samples_used = static_cast<int>(omega.rows());
  r.termination = why;
  r.second_minimum_cost = std::numeric_limits<double>::quiet_NaN();
  r.second_minimum_angle_deg = std::numeric_limits<double>::quiet_NaN();
  r.second_minimum_tibia_angle_deg = std::numeric_limits<double>::quiet_NaN();
  return r;
}

}  // namespace

HingeResult estimate_hinge_norm(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                const HingeOptions& options) {
  options.validate();
  check_hinge_inputs(omega_femur_in_sensor, omega_tibia_in_sensor, nullptr);
  const double rate_f = series_rms(omega_femur_in_sensor);
  const double rate_t = series_rms(omega_tibia_in_sensor);
  if (std::max(rate_f, rate_t) < options.min_rate_rad_s) {
    return no_motion(omega_femur_in_sensor,
                     fmt::format("not identifiable: no motion (femur {:.3g}, tibia {:.3g} rad/s RMS < {:.3g})", rate_f,
                                 rate_t, options.min_rate_rad_s));
  }
  std::vector<AxisPair> starts;
  if (options.initial_axis_femur) starts.push_back({*options.initial_axis_femur, *options.initial_axis_tibia});
  for (const AxisPair& s : quasi_random_starts(options.multi_starts)) starts.push_back(s);
  if (starts.empty()) starts.push_back({Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitX()});
  const NormProblem problem(omega_femur_in_sensor, omega_tibia_in_sensor, options.cross_guard);
  const Eigen::Index n = omega_femur_in_sensor.rows();
  if (options.screening_samples > 0 && n > options.screening_samples) {
    const Eigen::Index stride = (n + options.screening_samples - 1) / options.screening_samples;
    const Eigen::Index m = (n + stride - 1) / stride;
    Series3 thin_f(m, 3), thin_t(m, 3);
    for (Eigen::Index i = 0; i < m; ++i) {
      thin_f.row(i) = omega_femur_in_sensor.row(i * stride);
      thin_t.row(i) = omega_tibia_in_sensor.row(i * stride);
    }
    const NormProblem screening(thin_f, thin_t, options.cross_guard);
    const double energy = 0.5 * (thin_f.squaredNorm() + thin_t.squaredNorm());
    return solve(problem, omega_femur_in_sensor, omega_tibia_in_sensor, starts, options, &screening, energy);
  }
  return solve(problem, omega_femur_in_sensor, omega_tibia_in_sensor, starts, options);
}

HingeResult estimate_hinge_rotation(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                    const RotationSeries& tibia_sensor_from_femur_sensor, const HingeOptions& options) {
  options.validate();
  check_hinge_inputs(omega_femur_in_sensor, omega_tibia_in_sensor, &tibia_sensor_from_femur_sensor);
  const RotationProblem problem(omega_femur_in_sensor, omega_tibia_in_sensor, tibia_sensor_from_femur_sensor);
  const double relative_rate = problem.relative_rate_rms();
  if (relative_rate < options.min_rate_rad_s) {
    const bool still =
        std::max(series_rms(omega_femur_in_sensor), series_rms(omega_tibia_in_sensor)) < options.min_rate_rad_s;
    return no_motion(omega_femur_in_sensor,
                     fmt::format("not identifiable: {} (relative rate {:.3g} rad/s RMS < {:.3g})",
                                 still ? "no motion" : "no relative rotation", relative_rate, options.min_rate_rad_s));
  }
  std::vector<AxisPair> starts;
  if (options.initial_axis_femur) starts.push_back({*options.initial_axis_femur, *options.initial_axis_tibia});
  if (options.data_driven_start) {
    // For a hinge, the relative rate is along j_T in the tibia frame and along R^T j_T in the femur frame.
    const Eigen::Vector3d jt = principal_direction(problem.relative_scatter_tibia());
    Eigen::Vector3d jf = principal_direction(problem.relative_scatter_femur());
    if ((tibia_sensor_from_femur_sensor.front() * jf).dot(jt) < 0.0) jf = -jf;
    starts.push_back({jf, jt});
  }
  for (const AxisPair& s : quasi_random_starts(options.multi_starts)) starts.push_back(s);
  return solve(problem, omega_femur_in_sensor, omega_tibia_in_sensor, starts, options);
}

namespace {

// The gyroscope-only estimate refined with the accelerometer term (hinge_accelerometer.h) over axes and joint
// positions, from the gyroscope estimate with both tibia signs (the projection residual pairs them) and, where the
// gyroscope alone does not identify the axes, from the quasi-random starts as well.
HingeResult with_accelerometers(const HingeProblem& problem, const HingeResult& gyro_only, const Series3& omega_femur,
                                const Series3& omega_tibia, const HingeAccelerometers& acc,
                                const HingeOptions& options) {
  if (gyro_only.starts == 0) return gyro_only;  // no motion: nothing for the accelerometer term either
  std::vector<AxisPair> starts{{gyro_only.axis_femur_in_sensor, gyro_only.axis_tibia_in_sensor},
                               {gyro_only.axis_femur_in_sensor, -gyro_only.axis_tibia_in_sensor}};
  if (!gyro_only.identifiable) {
    for (const AxisPair& s : quasi_random_starts(options.multi_starts)) {
      starts.push_back(s);
      starts.push_back({s.femur, -s.tibia});
    }
  }
  const GaussNewtonSettings settings = gauss_newton_settings(options);
  const double gyro_energy = omega_femur.squaredNorm() + omega_tibia.squaredNorm();
  const double acc_energy = acc.acc_femur_in_sensor.squaredNorm() + acc.acc_tibia_in_sensor.squaredNorm();
  std::vector<HingePositionRun> runs;
  std::size_t best_index = 0;
  double weight = options.accelerometer_weight;
  int updates = 0;
  const bool fixed_weight = !options.accelerometer_variance_weighting;
  const AccelerometerResiduals form = options.accelerometer_residuals;
  const int acc_rows = accelerometer_rows_per_sample(form);
  for (;;) {
    const double energy = 0.5 * (gyro_energy + weight * weight * acc_energy);
    runs.clear();
    for (const AxisPair& s : starts)
      runs.push_back(gauss_newton_with_accelerometers(problem, omega_femur, omega_tibia, acc, weight, s, energy,
                                                      settings, form));
    best_index = 0;
    for (std::size_t i = 1; i < runs.size(); ++i) {
      const HingePositionRun& a = runs[i];
      const HingePositionRun& b = runs[best_index];
      if (a.converged != b.converged ? a.converged : a.cost < b.cost) best_index = i;
    }
    if (fixed_weight || updates == kMaxWeightUpdates) break;
    // The two groups' residual variances at this fit (per residual row) give the next weight sigma_g / sigma_a.
    const HingePositionRun& fit = runs[best_index];
    const double n = static_cast<double>(omega_femur.rows());
    const double var_gyro = 2.0 * problem.cost(fit.axes) / (problem.rows_per_sample() * n);
    const double var_acc = 2.0 *
                           hinge_acceleration_cost(omega_femur, omega_tibia, acc, fit.axes, fit.joint_femur,
                                                   fit.joint_tibia, 1.0, form) /
                           (acc_rows * n);
    // Exact data (either variance 0) give no ratio: the weight stays.
    if (!(var_gyro > 0.0) || !(var_acc > 0.0) || !std::isfinite(var_gyro / var_acc)) break;
    const double next = std::sqrt(var_gyro / var_acc);
    if (std::abs(next - weight) <= kWeightRelativeTolerance * weight) break;  // this fit's weight is the fixed point
    weight = next;
    ++updates;
  }
  const HingePositionRun& best = runs[best_index];

  HingeResult result;
  result.samples_used = gyro_only.samples_used;
  result.second_minimum_cost = std::numeric_limits<double>::quiet_NaN();
  result.second_minimum_angle_deg = std::numeric_limits<double>::quiet_NaN();
  result.second_minimum_tibia_angle_deg = std::numeric_limits<double>::quiet_NaN();
  result.starts = gyro_only.starts + static_cast<int>(runs.size()) * (updates + 1);  // every refit ran every start
  // Distinct minima as pairs (the projection residual fixes the relative sign).
  std::vector<std::size_t> distinct;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (!runs[i].converged) continue;
    bool is_new = true;
    for (std::size_t d : distinct) {
      const double s = runs[i].axes.femur.dot(runs[d].axes.femur) < 0.0 ? -1.0 : 1.0;
      if (std::max(axis_angle_deg(runs[i].axes.femur, runs[d].axes.femur),
                   direction_angle_deg(runs[i].axes.tibia, s * runs[d].axes.tibia)) <= options.distinct_minimum_deg)
        is_new = false;
    }
    if (is_new) distinct.push_back(i);
  }
  result.distinct_minima = static_cast<int>(distinct.size());

  if (form == AccelerometerResiduals::joint_centre) {  // the raw projection estimates no positions
    Eigen::Vector3d joint_femur = best.joint_femur, joint_tibia = best.joint_tibia;
    shift_to_closest_point(best.axes.femur, best.axes.tibia, joint_femur, joint_tibia);
    result.joint_femur_in_sensor = joint_femur;
    result.joint_tibia_in_sensor = joint_tibia;
  }
  const double sf = canonical_sign(best.axes.femur);
  const double st = problem.flip_changes_cost() ? sf : canonical_sign(best.axes.tibia);
  result.axis_femur_in_sensor = sf * best.axes.femur.normalized();
  result.axis_tibia_in_sensor = st * best.axes.tibia.normalized();
  result.converged = best.converged;
  result.iterations = best.iterations;
  result.accelerometer_weight = weight;
  result.weight_updates = updates;
  result.final_cost = problem.cost(best.axes) +
                      hinge_acceleration_cost(omega_femur, omega_tibia, acc, best.axes, best.joint_femur,
                                              best.joint_tibia, weight, form);
  result.residual_rms = std::sqrt(2.0 * result.final_cost /
                                  ((problem.rows_per_sample() + acc_rows) * static_cast<double>(omega_femur.rows())));

  // Identifiability of the axes with the positions free: the Schur complement of the position block (its
  // pseudo-inverse: the shift along the axis is a null direction) in the 10x10 J^T J. S is in (rad/s)^2 per rad^2
  // (w e_acc is in rad/s), the units of the gyroscope-only J^T J, so the thresholds read the same. The raw
  // projection has no position columns (the block is zero): S is the axes' own block.
  const Eigen::Matrix4d a = best.jtj.topLeftCorner<4, 4>();
  const Eigen::Matrix<double, 4, 6> b = best.jtj.topRightCorner<4, 6>();
  const Eigen::Matrix<double, 6, 6> d = best.jtj.bottomRightCorner<6, 6>();
  const SymmetricEigen<6> eig_d = symmetric_eigen<6>(d);
  Eigen::Matrix<double, 6, 1> inv = Eigen::Matrix<double, 6, 1>::Zero();
  const double d_max = std::max(eig_d.values(5), 0.0);
  for (int k = 0; k < 6; ++k) {
    const double l = eig_d.values(k);
    inv(k) = l > 1e-10 * d_max && l > 0.0 ? 1.0 / l : 0.0;
  }
  Eigen::Matrix4d schur = a - b * eig_d.vectors * inv.asDiagonal() * eig_d.vectors.transpose() * b.transpose();
  schur = (0.5 * (schur + schur.transpose())).eval();
  // The axes' information with the positions free is their normal matrix (axis_uncertainty.h), over all residuals.
  result.normal_matrix = schur;
  result.residual_rows = (problem.rows_per_sample() + acc_rows) * static_cast<int>(omega_femur.rows());
  const Eigen::Vector4d lambda =
      symmetric_eigenvalues<4>(schur).cwiseMax(0.0);
  result.condition_ratio = lambda(3) > 0.0 ? lambda(0) / lambda(3) : 0.0;
  result.excitation_rad_s = std::sqrt(lambda(0) / static_cast<double>(omega_femur.rows()));
  if (result.condition_ratio < options.min_condition_ratio) {
    result.identifiable = false;
    result.termination = fmt::format(
        "not identifiable: axis information (positions free) condition ratio {:.3g} < {:.3g}; solver: {}",
        result.condition_ratio, options.min_condition_ratio, best.termination);
  } else if (result.excitation_rad_s < options.min_excitation_rad_s) {
    result.identifiable = false;
    result.termination = fmt::format(
        "not identifiable: weakest axis direction (positions free) excited by {:.3g} rad/s RMS < {:.3g}; solver: {}",
        result.excitation_rad_s, options.min_excitation_rad_s, best.termination);
  } else {
    result.identifiable = true;
    result.termination = best.termination;
  }
  if (options.accelerometer_variance_weighting)
    result.termination += fmt::format("; accelerometer weight {:.4g} s/m from the residual variances, {} refit(s){}",
                                      weight, updates,
                                      updates == kMaxWeightUpdates ? " (refit cap reached, not settled)" : "");
  return result;
}

}  // namespace

HingeResult estimate_hinge_norm(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                const HingeAccelerometers& acc, const HingeOptions& options) {
  const HingeResult gyro_only = estimate_hinge_norm(omega_femur_in_sensor, omega_tibia_in_sensor, options);
  if (options.accelerometer_weight == 0.0) return gyro_only;
  check_hinge_accelerometers(omega_femur_in_sensor, omega_tibia_in_sensor, acc);  // also in a window without motion
  const NormProblem problem(omega_femur_in_sensor, omega_tibia_in_sensor, options.cross_guard);
  return with_accelerometers(problem, gyro_only, omega_femur_in_sensor, omega_tibia_in_sensor, acc, options);
}

HingeResult estimate_hinge_rotation(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                    const RotationSeries& tibia_sensor_from_femur_sensor,
                                    const HingeAccelerometers& acc, const HingeOptions& options) {
  const HingeResult gyro_only =
      estimate_hinge_rotation(omega_femur_in_sensor, omega_tibia_in_sensor, tibia_sensor_from_femur_sensor, options);
  if (options.accelerometer_weight == 0.0) return gyro_only;
  check_hinge_accelerometers(omega_femur_in_sensor, omega_tibia_in_sensor, acc);  // also in a window without motion
  const RotationProblem problem(omega_femur_in_sensor, omega_tibia_in_sensor, tibia_sensor_from_femur_sensor);
  return with_accelerometers(problem, gyro_only, omega_femur_in_sensor, omega_tibia_in_sensor, acc, options);
}

void hinge_norm_residuals(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                          const Eigen::Vector4d& x, Eigen::VectorXd& residuals, Eigen::MatrixXd* jacobian,
                          double cross_guard) {
  check_hinge_inputs(omega_femur_in_sensor, omega_tibia_in_sensor, nullptr);
  const Eigen::Index n = omega_femur_in_sensor.rows();
  const Eigen::Vector3d jf = unit_from_spherical(x(0), x(1));
  const Eigen::Vector3d jt = unit_from_spherical(x(2), x(3));
  const Eigen::Vector3d jf_th = spherical_d_theta(x(0), x(1)), jf_ph = spherical_d_phi(x(0), x(1));
  const Eigen::Vector3d jt_th = spherical_d_theta(x(2), x(3)), jt_ph = spherical_d_phi(x(2), x(3));
  residuals.resize(n);
  if (jacobian) jacobian->setZero(n, 4);
  for (Eigen::Index t = 0; t < n; ++t) {
    const Eigen::Vector3d wf = omega_femur_in_sensor.row(t).transpose();
    const Eigen::Vector3d wt = omega_tibia_in_sensor.row(t).transpose();
    const Eigen::Vector3d cf = wf.cross(jf);
    const Eigen::Vector3d ct = wt.cross(jt);
    const double nf = cf.norm();
    const double nt = ct.norm();
    residuals(t) = nt - nf;
    if (!jacobian) continue;
    // d|c|/dx = c^T (w x dj/dx) / |c|, undefined at |c| = 0: rows are left zero below the guard.
    if (nf > cross_guard) {
      (*jacobian)(t, 0) = -cf.dot(wf.cross(jf_th)) / nf;
      (*jacobian)(t, 1) = -cf.dot(wf.cross(jf_ph)) / nf;
    }
    if (nt > cross_guard) {
      (*jacobian)(t, 2) = ct.dot(wt.cross(jt_th)) / nt;
      (*jacobian)(t, 3) = ct.dot(wt.cross(jt_ph)) / nt;
    }
  }
}

void hinge_rotation_residuals(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                              const RotationSeries& tibia_sensor_from_femur_sensor, const Eigen::Vector4d& x,
                              Eigen::VectorXd& residuals, Eigen::MatrixXd* jacobian) {
  check_hinge_inputs(omega_femur_in_sensor, omega_tibia_in_sensor, &tibia_sensor_from_femur_sensor);
  const Eigen::Index n = omega_femur_in_sensor.rows();
  const Eigen::Vector3d jf = unit_from_spherical(x(0), x(1));
  const Eigen::Vector3d jt = unit_from_spherical(x(2), x(3));
  const Eigen::Vector3d jf_th = spherical_d_theta(x(0), x(1)), jf_ph = spherical_d_phi(x(0), x(1));
  const Eigen::Vector3d jt_th = spherical_d_theta(x(2), x(3)), jt_ph = spherical_d_phi(x(2), x(3));
  residuals.resize(3 * n);
  if (jacobian) jacobian->setZero(3 * n, 4);
  for (Eigen::Index t = 0; t < n; ++t) {
    const Eigen::Matrix3d r = tibia_sensor_from_femur_sensor[static_cast<std::size_t>(t)].toRotationMatrix();
    const Eigen::Vector3d wf = omega_femur_in_sensor.row(t).transpose();
    const Eigen::Vector3d wt = omega_tibia_in_sensor.row(t).transpose();
    residuals.segment<3>(3 * t) = wt.cross(jt) - r * wf.cross(jf);
    if (!jacobian) continue;
    jacobian->block<3, 1>(3 * t, 0) = -r * wf.cross(jf_th);
    jacobian->block<3, 1>(3 * t, 1) = -r * wf.cross(jf_ph);
    jacobian->block<3, 1>(3 * t, 2) = wt.cross(jt_th);
    jacobian->block<3, 1>(3 * t, 3) = wt.cross(jt_ph);
  }
}

}  // namespace imualign
