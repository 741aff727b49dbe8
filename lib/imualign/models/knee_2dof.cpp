#include "imualign/models/knee_2dof.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <nlopt.hpp>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/core/physical_limits.h"
#include "imualign/geometry/rotation.h"
#include "imualign/models/gauss_newton.h"
#include "imualign/models/sphere_chart.h"

namespace imualign {

void Knee2DofOptions::validate() const {
  require(max_iterations >= 1, "Knee2DofOptions.max_iterations must be >= 1");
  require(relative_tolerance > 0.0 && relative_tolerance < 1.0,
          "Knee2DofOptions.relative_tolerance must be in (0, 1)");
  require(armijo_c1 > 0.0 && armijo_c1 < 0.5, "Knee2DofOptions.armijo_c1 must be in (0, 0.5)");
  require(max_backtracks >= 1, "Knee2DofOptions.max_backtracks must be >= 1");
  require(multi_starts >= 0, "Knee2DofOptions.multi_starts must be >= 0");
  require(screening_samples == 0 || screening_samples >= 10,
          "Knee2DofOptions.screening_samples must be 0 or >= 10");
  require(parallel_guard >= 0.0 && parallel_guard < 1.0, "Knee2DofOptions.parallel_guard must be in [0, 1)");
  require(min_rate_rad_s >= 0.0, "Knee2DofOptions.min_rate_rad_s must be >= 0");
  require(distinct_minimum_deg > 0.0, "Knee2DofOptions.distinct_minimum_deg must be > 0");
  require(min_condition_ratio >= 0.0 && min_condition_ratio < 1.0,
          "Knee2DofOptions.min_condition_ratio must be in [0, 1)");
  require(min_excitation_rad_s >= 0.0, "Knee2DofOptions.min_excitation_rad_s must be >= 0");
  require(global_max_evaluations >= 100, "Knee2DofOptions.global_max_evaluations must be >= 100");
  require(initial_axis_femur.has_value() == initial_axis_tibia.has_value(),
          "Knee2DofOptions: give both initial_axis_femur and initial_axis_tibia, or neither");
  if (initial_axis_femur) {
    // A finite axis whose squared norm overflows (1e200) would normalise to the zero vector.
    const auto usable = [](const Eigen::Vector3d& a) { return std::isfinite(a.squaredNorm()) && a.norm() > 0.0; };
    require(usable(*initial_axis_femur) && usable(*initial_axis_tibia),
            "Knee2DofOptions: initial axes must be finite and non-zero, with a squared norm that does not overflow");
  }
  require(multi_starts > 0 || data_driven_start || initial_axis_femur.has_value(),
          "Knee2DofOptions: no start (multi_starts == 0, no data-driven start, no initial axes)");
}

namespace {

void check_knee_2dof_inputs(const Series3& omega_femur, const Series3& omega_tibia, const RotationSeries& tibia_from_femur) {
  require(omega_femur.rows() > 0, "knee_2dof model: empty window");
  require(omega_femur.rows() == omega_tibia.rows(),
          fmt::format("knee_2dof model: {} femur and {} tibia samples", omega_femur.rows(), omega_tibia.rows()));
  require(omega_femur.allFinite() && omega_tibia.allFinite(), "knee_2dof model: non-finite angular velocity");
  // A rate no gyroscope reads (also one whose square would overflow the cost) would move the axes.
  require_plausible_imu(omega_femur, ImuQuantity::gyroscope, "knee_2dof model", "omega_femur_in_sensor");
  require_plausible_imu(omega_tibia, ImuQuantity::gyroscope, "knee_2dof model", "omega_tibia_in_sensor");
  require(tibia_from_femur.size() == static_cast<std::size_t>(omega_femur.rows()),
          fmt::format("knee_2dof model: {} relative orientations for {} samples", tibia_from_femur.size(),
                      omega_femur.rows()));
  for (const auto& q : tibia_from_femur) {
    if (!q.coeffs().allFinite() || std::abs(q.squaredNorm() - 1.0) > 2e-6) {
      throw InputError("knee_2dof model: relative orientation is not a unit quaternion");
    }
  }
}

// e_t = omega_r . (l x R k) / |l x R k| with R = R^{S_F S_T}. Since l . (R k x omega_r) = l^T R (k x rho),
// rho = R^T omega_r (the relative rate in S_T), the numerator is the bilinear form l^T M k with M = -R [rho]_x,
// and |l x R k|^2 = 1 - (l^T R k)^2. Per sample the 18 entries of M and R are stored column by column; a
// linearisation then needs, per sample, the forms of M and R at (l, k), (t_l1, k), (t_l2, k), (l, t_k1), (l, t_k2):
// with a = l^T M k, b = l^T R k, s = sqrt(1 - b^2), e = a / s and de = (da + e b db / s) / s.
class Knee2DofProblem final : public AxisPairProblem {
 public:
  Knee2DofProblem(const Series3& omega_femur, const Series3& omega_tibia, const RotationSeries& tibia_from_femur,
                  double guard, Eigen::Index stride)
      : guard_squared_(guard * guard) {
    const Eigen::Index n = omega_femur.rows();
    samples_ = (n + stride - 1) / stride;
    data_.resize(samples_, 18);
    omega_r_.resize(samples_, 3);
    for (Eigen::Index i = 0; i < samples_; ++i) {
      const Eigen::Index t = i * stride;
      const Eigen::Matrix3d r = tibia_from_femur[static_cast<std::size_t>(t)].conjugate().toRotationMatrix();
      const Eigen::Vector3d wf = omega_femur.row(t).transpose();
      const Eigen::Vector3d wt = omega_tibia.row(t).transpose();
      const Eigen::Vector3d omega_r = -wf + r * wt;
      omega_r_.row(i) = omega_r.transpose();
      energy_ += 0.5 * omega_r.squaredNorm();
      const Eigen::Vector3d rho = r.transpose() * omega_r;
      Eigen::Matrix3d skew;
      skew << 0.0, -rho.z(), rho.y(), rho.z(), 0.0, -rho.x(), -rho.y(), rho.x(), 0.0;
      const Eigen::Matrix3d m = -r * skew;
      for (int a = 0; a < 3; ++a) {
        for (int b = 0; b < 3; ++b) {
          data_(i, 3 * a + b) = m(a, b);
          data_(i, 9 + 3 * a + b) = r(a, b);
        }
      }
    }
  }

  Eigen::Index samples() const { return samples_; }
  double energy() const { return energy_; }

  /// omega_r,t = -omega_F + R_t omega_T (S_F) of the problem's samples.
  const Series3& omega_r() const { return omega_r_; }

  /// sum rho rho^T of the remainder rho_t = R_t^T (omega_r - (l . omega_r) l) in S_T (the two-axes k scatter).
  Eigen::Matrix3d remainder_scatter(const Eigen::Vector3d& l) const {
    Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
    for (Eigen::Index t = 0; t < samples_; ++t) {
      const Eigen::Vector3d w = omega_r_.row(t).transpose();
      const Eigen::Vector3d v = w - l.dot(w) * l;
      const Eigen::Vector3d rho(data_(t, 9) * v.x() + data_(t, 12) * v.y() + data_(t, 15) * v.z(),
                                data_(t, 10) * v.x() + data_(t, 13) * v.y() + data_(t, 16) * v.z(),
                                data_(t, 11) * v.x() + data_(t, 14) * v.y() + data_(t, 17) * v.z());
      scatter.noalias() += rho * rho.transpose();
    }
    return scatter;
  }

  /// Mean of |l x R_t k|, the sine of the angle between l and R_t k, over at most kSineSamples of the samples.
  double mean_sine(const AxisPair& axes) const {
    const Eigen::Vector3d l = axes.femur.normalized();
    const Eigen::Vector3d k = axes.tibia.normalized();
    const Eigen::Index step = std::max<Eigen::Index>(1, samples_ / kSineSamples);
    double sum = 0.0;
    int count = 0;
    for (Eigen::Index t = 0; t < samples_; t += step, ++count) {
      const double b = form(t, 9, l, k);
      sum += std::sqrt(std::max(0.0, 1.0 - b * b));
    }
    return sum / count;
  }

  double cost(const AxisPair& axes) const override {
    const Eigen::Vector3d l = axes.femur.normalized();
    const Eigen::Vector3d k = axes.tibia.normalized();
    double sum = 0.0;
    for (Eigen::Index t = 0; t < samples_; ++t) {
      const double a = form(t, 0, l, k);
      const double b = form(t, 9, l, k);
      const double s2 = 1.0 - b * b;
      if (s2 > guard_squared_) sum += a * a / s2;
    }
    return 0.5 * sum;
  }

  double linearize_at(const SphereChart& cf, const SphereChart& ct, Eigen::Matrix4d& jtj,
                      Eigen::Vector4d& jte) const override {
    const double l0 = cf.j.x(), l1 = cf.j.y(), l2 = cf.j.z();
    const double k0 = ct.j.x(), k1 = ct.j.y(), k2 = ct.j.z();
    const double u10 = cf.t1.x(), u11 = cf.t1.y(), u12 = cf.t1.z(), u20 = cf.t2.x(), u21 = cf.t2.y(), u22 = cf.t2.z();
    const double v10 = ct.t1.x(), v11 = ct.t1.y(), v12 = ct.t1.z(), v20 = ct.t2.x(), v21 = ct.t2.y(), v22 = ct.t2.z();
    std::array<double, 10> h{};  // upper triangle of J^T J, row by row
    std::array<double, 4> g{};
    double sum = 0.0;
    std::array<std::array<double, kChunk>, 5> rows;  // J row (4) and e of the chunk's samples
    for (Eigen::Index begin = 0; begin < samples_; begin += kChunk) {
      const Eigen::Index end = std::min<Eigen::Index>(samples_, begin + kChunk);
      // First pass: residuals and Jacobian rows (independent per sample, no reductions, so it vectorises).
      const Eigen::Index stride = data_.outerStride();
      const double* m = data_.data();
      const double* r = m + 9 * stride;
      for (Eigen::Index t = begin; t < end; ++t) {
        const std::size_t i = static_cast<std::size_t>(t - begin);
        // M k and M^T l, R k and R^T l; entry (a, b) of M at column 3a + b.
        const double m00 = m[t], m01 = m[stride + t], m02 = m[2 * stride + t];
        const double m10 = m[3 * stride + t], m11 = m[4 * stride + t], m12 = m[5 * stride + t];
        const double m20 = m[6 * stride + t], m21 = m[7 * stride + t], m22 = m[8 * stride + t];
        const double r00 = r[t], r01 = r[stride + t], r02 = r[2 * stride + t];
        const double r10 = r[3 * stride + t], r11 = r[4 * stride + t], r12 = r[5 * stride + t];
        const double r20 = r[6 * stride + t], r21 = r[7 * stride + t], r22 = r[8 * stride + t];
        const double mk0 = m00 * k0 + m01 * k1 + m02 * k2, mk1 = m10 * k0 + m11 * k1 + m12 * k2,
                     mk2 = m20 * k0 + m21 * k1 + m22 * k2;
        const double ml0 = m00 * l0 + m10 * l1 + m20 * l2, ml1 = m01 * l0 + m11 * l1 + m21 * l2,
                     ml2 = m02 * l0 + m12 * l1 + m22 * l2;
        const double rk0 = r00 * k0 + r01 * k1 + r02 * k2, rk1 = r10 * k0 + r11 * k1 + r12 * k2,
                     rk2 = r20 * k0 + r21 * k1 + r22 * k2;
        const double rl0 = r00 * l0 + r10 * l1 + r20 * l2, rl1 = r01 * l0 + r11 * l1 + r21 * l2,
                     rl2 = r02 * l0 + r12 * l1 + r22 * l2;
        const double a = l0 * mk0 + l1 * mk1 + l2 * mk2;
        const double b = l0 * rk0 + l1 * rk1 + l2 * rk2;
        const double s2 = 1.0 - b * b;
        const double inv = s2 > guard_squared_ ? 1.0 / std::sqrt(s2) : 0.0;
        const double e = a * inv;
        const double c = e * b * inv;
        rows[0][i] = ((u10 * mk0 + u11 * mk1 + u12 * mk2) + c * (u10 * rk0 + u11 * rk1 + u12 * rk2)) * inv;
        rows[1][i] = ((u20 * mk0 + u21 * mk1 + u22 * mk2) + c * (u20 * rk0 + u21 * rk1 + u22 * rk2)) * inv;
        rows[2][i] = ((v10 * ml0 + v11 * ml1 + v12 * ml2) + c * (v10 * rl0 + v11 * rl1 + v12 * rl2)) * inv;
        rows[3][i] = ((v20 * ml0 + v21 * ml1 + v22 * ml2) + c * (v20 * rl0 + v21 * rl1 + v22 * rl2)) * inv;
        rows[4][i] = e;
      }
      // Second pass: the sums.
      for (std::size_t i = 0; i < static_cast<std::size_t>(end - begin); ++i) {
        const double r0 = rows[0][i], r1 = rows[1][i], r2 = rows[2][i], r3 = rows[3][i], e = rows[4][i];
        h[0] += r0 * r0;
        h[1] += r0 * r1;
        h[2] += r0 * r2;
        h[3] += r0 * r3;
        h[4] += r1 * r1;
        h[5] += r1 * r2;
        h[6] += r1 * r3;
        h[7] += r2 * r2;
        h[8] += r2 * r3;
        h[9] += r3 * r3;
        g[0] += r0 * e;
        g[1] += r1 * e;
        g[2] += r2 * e;
        g[3] += r3 * e;
        sum += e * e;
      }
    }
    jtj << h[0], h[1], h[2], h[3], h[1], h[4], h[5], h[6], h[2], h[5], h[7], h[8], h[3], h[6], h[8], h[9];
    jte << g[0], g[1], g[2], g[3];
    return 0.5 * sum;
  }

 private:
  static constexpr int kChunk = 64;
  static constexpr Eigen::Index kSineSamples = 100;  // a mean angle needs no more

  // x^T A y for the 3x3 matrix A stored row-major from column `offset` of the sample's row.
  double form(Eigen::Index t, int offset, const Eigen::Vector3d& x, const Eigen::Vector3d& y) const {
    return x.dot(apply(t, offset, y));
  }
  Eigen::Vector3d apply(Eigen::Index t, int offset, const Eigen::Vector3d& y) const {
    const double* a = &data_(t, offset);
    const Eigen::Index s = data_.outerStride();
    return {a[0] * y.x() + a[s] * y.y() + a[2 * s] * y.z(), a[3 * s] * y.x() + a[4 * s] * y.y() + a[5 * s] * y.z(),
            a[6 * s] * y.x() + a[7 * s] * y.y() + a[8 * s] * y.z()};
  }
  double guard_squared_;
  Eigen::Index samples_ = 0;
  double energy_ = 0.0;
  Eigen::Matrix<double, Eigen::Dynamic, 18> data_;
  Series3 omega_r_;  // per sample: M row-major, then R row-major (column-major store)
};

Knee2DofResult not_identifiable(Eigen::Index samples, const std::string& why) {
  Knee2DofResult r;
  r.samples_used = static_cast<int>(samples);
  r.termination = why;
  r.second_minimum_cost = std::numeric_limits<double>::quiet_NaN();
  r.second_minimum_angle_deg = std::numeric_limits<double>::quiet_NaN();
  r.second_minimum_tibia_angle_deg = std::numeric_limits<double>::quiet_NaN();
  return r;
}

// Multi-start ranking of the 2-DoF fit. Two degeneracies of the model are handled here, not by the cost:
// - l parallel to R_t k at every sample (possible when R_t k is constant, i.e. a single-axis relative rotation):
//   every n_t is undefined, the guard drops every sample and the cost is zero. Runs whose mean |l x R_t k| is below
//   sin(kMinAxisSeparationDeg) are ranked after all others.
// - A single-axis relative rotation fits both "flexion about l, k free" and "rotation about k, l free" equally well.
//   Among converged minima whose costs differ by less than kAmbiguityVariances residual variances (a chi-square
//   difference of 4 parameters is rarely larger than 10 sigma^2), the one whose l explains the largest share of
//   sum |omega_r|^2 wins: the knee's flexion axis carries its dominant rotation.
constexpr double kMinAxisSeparationDeg = 20.0;
constexpr double kAmbiguityVariances = 10.0;
// Exact data: costs below this fraction of the window's energy are rounding, so equal.
constexpr double kCostRoundingFraction = 1e-10;

// `problem` gives the costs' scale (samples, energy); `sine_problem` (the screening samples, where there are some)
// the mean |l x R_t k|; `scatter` = sum omega_r omega_r^T gives each l's share of the relative rate.
std::vector<std::size_t> rank_knee_runs(const std::vector<AxisPairRun>& runs, const Knee2DofProblem& problem,
                                        const Knee2DofProblem& sine_problem, const Eigen::Matrix3d& scatter) {
  const double min_sine = std::sin(rad_from_deg(kMinAxisSeparationDeg));
  std::vector<bool> degenerate(runs.size());
  std::vector<double> share(runs.size());
  const double total = scatter.trace();
  for (std::size_t i = 0; i < runs.size(); ++i) {
    degenerate[i] = sine_problem.mean_sine(runs[i].axes) < min_sine;
    const Eigen::Vector3d l = runs[i].axes.femur.normalized();
    share[i] = total > 0.0 ? l.dot(scatter * l) / total : 0.0;
  }
  std::vector<std::size_t> order(runs.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    const bool ga = runs[a].converged && !degenerate[a], gb = runs[b].converged && !degenerate[b];
    if (ga != gb) return ga;
    return runs[a].cost < runs[b].cost;
  });
  const std::size_t first = order.front();
  if (!runs[first].converged || degenerate[first]) return order;
  const double dof = std::max<double>(1.0, static_cast<double>(problem.samples()) - 4.0);
  const double margin =
      kAmbiguityVariances * 2.0 * runs[first].cost / dof + kCostRoundingFraction * problem.energy();
  std::size_t best = 0;
  for (std::size_t i = 0; i < order.size(); ++i) {
    const std::size_t r = order[i];
    if (!runs[r].converged || degenerate[r] || runs[r].cost > runs[first].cost + margin) break;
    if (share[r] > share[order[best]]) best = i;
  }
  std::rotate(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(best),
              order.begin() + static_cast<std::ptrdiff_t>(best) + 1);
  return order;
}

// NLopt GN_DIRECT_L on the cost over (theta_l, phi_l, theta_k, phi_k) in [-pi, pi] x [0, pi/2] twice: both upper
// hemispheres, which hold every solution up to the sign symmetry. Returns the best axes and the evaluations used.
std::pair<AxisPair, int> direct_search(const Knee2DofProblem& problem, int max_evaluations) {
  struct Context {
    const Knee2DofProblem* problem;
    int evaluations = 0;
  } context{&problem};
  nlopt::opt opt(nlopt::GN_DIRECT_L, 4);
  opt.set_lower_bounds({-kPi, 0.0, -kPi, 0.0});
  opt.set_upper_bounds({kPi, 0.5 * kPi, kPi, 0.5 * kPi});
  opt.set_min_objective(
      [](const std::vector<double>& x, std::vector<double>&, void* data) -> double {
        auto* c = static_cast<Context*>(data);
        ++c->evaluations;
        return c->problem->cost({unit_from_spherical(x[0], x[1]), unit_from_spherical(x[2], x[3])});
      },
      &context);
  opt.set_maxeval(max_evaluations);
  std::vector<double> x{0.0, 0.25 * kPi, 0.0, 0.25 * kPi};
  double f = 0.0;
  try {
    opt.optimize(x, f);
  } catch (const nlopt::roundoff_limited&) {
    // x holds the best point found
  } catch (const std::runtime_error&) {
    // x holds the best point found so far; the local solver decides convergence
  }
  return {{unit_from_spherical(x[0], x[1]), unit_from_spherical(x[2], x[3])}, context.evaluations};
}

}  // namespace

Knee2DofResult estimate_knee_2dof(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                  const RotationSeries& tibia_sensor_from_femur_sensor, const Knee2DofOptions& options) {
  options.validate();
  check_knee_2dof_inputs(omega_femur_in_sensor, omega_tibia_in_sensor, tibia_sensor_from_femur_sensor);
  const Eigen::Index n = omega_femur_in_sensor.rows();
  const Knee2DofProblem problem(omega_femur_in_sensor, omega_tibia_in_sensor, tibia_sensor_from_femur_sensor,
                                options.parallel_guard, 1);
  // Relative rate omega_r = -omega_F + R omega_T in S_F; its scatter gives the data-driven start.
  const Series3& omega_r = problem.omega_r();
  const double relative_rate = series_rms(omega_r);
  if (relative_rate < options.min_rate_rad_s) {
    const bool still =
        std::max(series_rms(omega_femur_in_sensor), series_rms(omega_tibia_in_sensor)) < options.min_rate_rad_s;
    return not_identifiable(n, fmt::format("not identifiable: {} (relative rate {:.3g} rad/s RMS < {:.3g})",
                                           still ? "no motion" : "no relative rotation", relative_rate,
                                           options.min_rate_rad_s));
  }

  const Eigen::Matrix3d scatter = omega_r.transpose() * omega_r;
  std::vector<AxisPair> starts;
  if (options.initial_axis_femur) starts.push_back({*options.initial_axis_femur, *options.initial_axis_tibia});
  if (options.data_driven_start) {
    // The batch two-axes directions: l the principal direction of omega_r (S_F), k that of the remainder in S_T.
    const Eigen::Vector3d l = principal_direction(scatter);
    starts.push_back({l, principal_direction(problem.remainder_scatter(l))});
  }
  for (int i = 1; i <= options.multi_starts; ++i) {
    starts.push_back({hemisphere(radical_inverse(i, 2), radical_inverse(i, 3)),
                      hemisphere(radical_inverse(i, 5), radical_inverse(i, 7))});
  }

  std::optional<Knee2DofProblem> screening;
  if (options.screening_samples > 0 && n > options.screening_samples) {
    const Eigen::Index stride = (n + options.screening_samples - 1) / options.screening_samples;
    screening.emplace(omega_femur_in_sensor, omega_tibia_in_sensor, tibia_sensor_from_femur_sensor,
                      options.parallel_guard, stride);
  }
  // No steps along directions below the identifiability ratio: a free axis (pure flexion leaves k free) would
  // otherwise follow the noise towards l || R_t k, where n_t can fit the noise.
  GaussNewtonSettings settings;
  settings.max_iterations = options.max_iterations;
  settings.relative_tolerance = options.relative_tolerance;
  settings.armijo_c1 = options.armijo_c1;
  settings.max_backtracks = options.max_backtracks;
  settings.pseudo_inverse_cutoff = std::max(options.min_condition_ratio, 1e-12);
  // Screening with the same truncated steps: plain steps let a free axis drift into l || R_t k already there.
  const GaussNewtonSettings loose = screening_settings(settings);

  Knee2DofResult result = not_identifiable(n, "");
  std::vector<AxisPairRun> runs;
  int screened_distinct = -1;
  int global_evaluations = 0;
  if (options.solver == Knee2DofSolver::nlopt_global) {
    const auto [axes, evaluations] =
        direct_search(screening ? *screening : problem, options.global_max_evaluations);
    global_evaluations = evaluations;
    runs.push_back(gauss_newton(problem, axes, problem.energy(), settings));
    result.starts = 1;
  } else if (screening && starts.size() > 1) {
    // Screen every start on the thinned window; refine the best to full precision and the runner-up (for the
    // distinct-minimum report) with the screening budget.
    std::vector<AxisPairRun> screened;
    for (const AxisPair& start : starts) screened.push_back(gauss_newton(*screening, start, screening->energy(), loose));
    const std::vector<std::size_t> screened_order = rank_knee_runs(screened, *screening, *screening, scatter);
    const std::vector<std::size_t> screened_distinct_runs =
        distinct_runs(screened, screened_order, sign_free_angles, options.distinct_minimum_deg);
    screened_distinct = static_cast<int>(screened_distinct_runs.size());
    // The winner of the screening ranking, then the runner-up distinct minimum (for the report).
    runs.push_back(gauss_newton(problem, screened[screened_order.front()].axes, problem.energy(), settings));
    for (std::size_t d : screened_distinct_runs) {
      if (d == screened_order.front()) continue;
      runs.push_back(gauss_newton(problem, screened[d].axes, problem.energy(), loose));
      break;
    }
    result.starts = static_cast<int>(screened.size());
  } else {
    for (const AxisPair& start : starts) runs.push_back(gauss_newton(problem, start, problem.energy(), settings));
    result.starts = static_cast<int>(runs.size());
  }

  const std::vector<std::size_t> order = rank_knee_runs(runs, problem, screening ? *screening : problem, scatter);
  const AxisPairRun& best = runs[order.front()];
  const std::vector<std::size_t> distinct = distinct_runs(runs, order, sign_free_angles, options.distinct_minimum_deg);
  result.distinct_minima = std::max(static_cast<int>(distinct.size()), screened_distinct);
  if (distinct.size() >= 2 && distinct.front() == order.front()) {
    const auto [af, at] = sign_free_angles(runs[distinct[1]].axes, best.axes);
    result.second_minimum_cost = runs[distinct[1]].cost;
    result.second_minimum_angle_deg = af;
    result.second_minimum_tibia_angle_deg = at;
  }

  result.axis_femur_in_sensor = canonical_sign(best.axes.femur) * best.axes.femur.normalized();
  result.axis_tibia_in_sensor = canonical_sign(best.axes.tibia) * best.axes.tibia.normalized();
  result.converged = best.converged;
  result.iterations = best.iterations + global_evaluations;
  result.final_cost = best.cost;
  result.residual_rms = std::sqrt(2.0 * result.final_cost / static_cast<double>(n));
  // J^T J of the last linearisation, at best.axes in the charts centred there (sign changes of an axis flip the
  // sign of its tangents' rows and columns only, which the identifiability measures do not see).
  result.normal_matrix = *best.jtj;

  const AxisInformation femur = axis_information(result.normal_matrix, true, n);
  const AxisInformation tibia = axis_information(result.normal_matrix, false, n);
  result.femur_condition_ratio = femur.condition_ratio;
  result.tibia_condition_ratio = tibia.condition_ratio;
  result.femur_excitation_rad_s = femur.excitation_rad_s;
  result.tibia_excitation_rad_s = tibia.excitation_rad_s;
  auto check_axis = [&](const AxisInformation& info, const char* name, const char* why, std::string& reasons) {
    if (info.condition_ratio < options.min_condition_ratio) {
      reasons += fmt::format("{}{} not identifiable: information ratio {:.3g} < {:.3g} ({})",
                             reasons.empty() ? "" : "; ", name, info.condition_ratio, options.min_condition_ratio,
                             why);
      return false;
    }
    if (info.excitation_rad_s < options.min_excitation_rad_s) {
      reasons += fmt::format("{}{} not identifiable: excited by {:.3g} rad/s RMS < {:.3g} ({})",
                             reasons.empty() ? "" : "; ", name, info.excitation_rad_s, options.min_excitation_rad_s,
                             why);
      return false;
    }
    return true;
  };
  std::string reasons;
  result.femur_axis_identifiable = check_axis(femur, "flexion axis l", "no flexion", reasons);
  result.tibia_axis_identifiable = check_axis(tibia, "rotation axis k", "no axial rotation: hinge-only motion", reasons);
  // l nearly parallel to R_t k: n_t is then free to follow the noise, and J^T J measures that, not the axes.
  const double separation_deg = deg_from_rad(std::asin(std::min(1.0, problem.mean_sine(best.axes))));
  if (separation_deg < kMinAxisSeparationDeg) {
    result.femur_axis_identifiable = result.tibia_axis_identifiable = false;
    reasons = fmt::format("not identifiable: degenerate fit, l within {:.3g} deg of R_t k on average (< {:.3g}; a "
                          "single-axis relative rotation){}{}",
                          separation_deg, kMinAxisSeparationDeg, reasons.empty() ? "" : "; ", reasons);
  }
  result.identifiable = result.femur_axis_identifiable && result.tibia_axis_identifiable;
  result.termination = reasons.empty() ? best.termination : reasons + "; solver: " + best.termination;
  return result;
}

void knee_2dof_residuals(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                         const RotationSeries& tibia_sensor_from_femur_sensor, const Eigen::Vector4d& x,
                         Eigen::VectorXd& residuals, Eigen::MatrixXd* jacobian, double parallel_guard) {
  check_knee_2dof_inputs(omega_femur_in_sensor, omega_tibia_in_sensor, tibia_sensor_from_femur_sensor);
  const Eigen::Index n = omega_femur_in_sensor.rows();
  const Eigen::Vector3d l = unit_from_spherical(x(0), x(1));
  const Eigen::Vector3d k = unit_from_spherical(x(2), x(3));
  const Eigen::Vector3d dl[2] = {spherical_d_theta(x(0), x(1)), spherical_d_phi(x(0), x(1))};
  const Eigen::Vector3d dk[2] = {spherical_d_theta(x(2), x(3)), spherical_d_phi(x(2), x(3))};
  residuals.resize(n);
  if (jacobian) jacobian->setZero(n, 4);
  for (Eigen::Index t = 0; t < n; ++t) {
    const Eigen::Quaterniond femur_from_tibia = tibia_sensor_from_femur_sensor[static_cast<std::size_t>(t)].conjugate();
    const Eigen::Vector3d omega_r =
        -omega_femur_in_sensor.row(t).transpose() + femur_from_tibia * omega_tibia_in_sensor.row(t).transpose();
    const Eigen::Vector3d kf = femur_from_tibia * k;
    const Eigen::Vector3d c = l.cross(kf);
    const double norm = c.norm();
    if (norm <= parallel_guard) {
      residuals(t) = 0.0;
      continue;
    }
    const Eigen::Vector3d normal = c / norm;
    residuals(t) = omega_r.dot(normal);
    if (!jacobian) continue;
    // d e = (omega_r - e n)^T d c / |c|, d c = dl x R k + l x R dk.
    const Eigen::Vector3d p = (omega_r - residuals(t) * normal) / norm;
    for (int i = 0; i < 2; ++i) {
      (*jacobian)(t, i) = p.dot(dl[i].cross(kf));
      (*jacobian)(t, 2 + i) = p.dot(l.cross(femur_from_tibia * dk[i]));
    }
  }
}

double knee_2dof_normal_equations(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                  const RotationSeries& tibia_sensor_from_femur_sensor, const Eigen::Vector3d& l,
                                  const Eigen::Vector3d& k, Eigen::Matrix4d& jtj, Eigen::Vector4d& jte,
                                  double parallel_guard) {
  check_knee_2dof_inputs(omega_femur_in_sensor, omega_tibia_in_sensor, tibia_sensor_from_femur_sensor);
  const Knee2DofProblem problem(omega_femur_in_sensor, omega_tibia_in_sensor, tibia_sensor_from_femur_sensor,
                                parallel_guard, 1);
  return problem.linearize_at(chart_at(l), chart_at(k), jtj, jte);
}

}  // namespace imualign
