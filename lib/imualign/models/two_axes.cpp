#include "imualign/core/small_decompositions.h"
#include "imualign/models/two_axes.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <optional>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/core/physical_limits.h"

namespace imualign {

void TwoAxesOptions::validate() const {
  require(block_size >= 1, "TwoAxesOptions.block_size must be >= 1");
  require(low_pass_gain > 0.0 && low_pass_gain <= 1.0, "TwoAxesOptions.low_pass_gain must be in (0, 1]");
  require(min_rate_rad_s >= 0.0, "TwoAxesOptions.min_rate_rad_s must be >= 0");
  require(min_remainder_rate_rad_s >= 0.0, "TwoAxesOptions.min_remainder_rate_rad_s must be >= 0");
  require(min_blocks >= 1, "TwoAxesOptions.min_blocks must be >= 1");
  require(max_eigenvalue_ratio > 0.0 && max_eigenvalue_ratio <= 1.0,
          "TwoAxesOptions.max_eigenvalue_ratio must be in (0, 1]");
}

namespace {

// ceil(block_size / 2), the samples with motion that make a block count (without overflowing at INT_MAX).
std::size_t half_block(int block_size) { return static_cast<std::size_t>(block_size / 2 + block_size % 2); }

double rms(const Series3& s) {
  return std::sqrt(s.squaredNorm() / static_cast<double>(s.rows()));
}

// Eigen-decomposition of a scatter matrix: principal direction and lambda_2 / lambda_1.
struct Principal {
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();
  double ratio = 1.0;
};

Principal principal(const Eigen::Matrix3d& scatter) {
  const SymmetricEigen<3> eig = symmetric_eigen<3>(scatter);
  Principal p;
  p.direction = eig.vectors.col(2);
  const double l1 = eig.values(2);
  p.ratio = l1 > 0.0 ? std::max(0.0, eig.values(1)) / l1 : 1.0;
  return p;
}

double canonical_sign(const Eigen::Vector3d& v) {
  Eigen::Index k = 0;
  v.cwiseAbs().maxCoeff(&k);
  return v(k) < 0.0 ? -1.0 : 1.0;
}

// Remainder of omega_r after removing the l component, in the tibia sensor frame.
Eigen::Vector3d remainder_in_tibia(const TwoAxesRates& r, Eigen::Index t, const Eigen::Vector3d& l) {
  const Eigen::Vector3d w = r.relative_in_femur.row(t).transpose();
  return r.tibia_from_femur[static_cast<std::size_t>(t)] * (w - l.dot(w) * l);
}

// Mean squared relative rate not explained by l over the samples that pass the rate threshold.
double unexplained(const TwoAxesRates& r, const Eigen::Vector3d& l, double min_rate, int* used) {
  double sum = 0.0;
  int n = 0;
  for (Eigen::Index t = 0; t < r.relative_in_femur.rows(); ++t) {
    if (r.relative_rate(t) < min_rate) continue;
    const Eigen::Vector3d w = r.relative_in_femur.row(t).transpose();
    sum += (w - l.dot(w) * l).squaredNorm();
    ++n;
  }
  if (used) *used = n;
  return n > 0 ? sum / n : 0.0;
}

// Identifiability verdict and termination text shared by both estimators.
void set_flags(TwoAxesResult& result, int l_blocks, int k_blocks, const TwoAxesOptions& options) {
  result.femur_axis_identifiable =
      l_blocks >= options.min_blocks && result.eigenvalue_ratio <= options.max_eigenvalue_ratio;
  result.tibia_axis_identifiable = result.femur_axis_identifiable && k_blocks >= options.min_blocks &&
                                   result.remainder_eigenvalue_ratio <= options.max_eigenvalue_ratio;
  result.identifiable = result.femur_axis_identifiable && result.tibia_axis_identifiable;
  result.converged = l_blocks >= options.min_blocks && k_blocks >= options.min_blocks;
}

void finish(TwoAxesResult& result, const TwoAxesRates& rates, int l_blocks, int k_blocks,
            const TwoAxesOptions& options) {
  set_flags(result, l_blocks, k_blocks, options);
  if (l_blocks == 0) {
    const bool still = std::max(rates.femur_rate_rms, rates.tibia_rate_rms) < options.min_rate_rad_s;
    result.termination = fmt::format("not identifiable: {} (no block with relative rate >= {:.3g} rad/s)",
                                     still ? "no motion" : "no relative rotation", options.min_rate_rad_s);
  } else if (l_blocks < options.min_blocks) {
    result.termination =
        fmt::format("not identifiable: {} block(s) with relative motion < {}", l_blocks, options.min_blocks);
  } else if (!result.femur_axis_identifiable) {
    result.termination =
        fmt::format("not identifiable: no dominant relative rotation axis (lambda2/lambda1 {:.3g} > {:.3g})",
                    result.eigenvalue_ratio, options.max_eigenvalue_ratio);
  } else if (k_blocks < options.min_blocks) {
    result.termination = fmt::format(
        "not identifiable: tibia axis k: {} block(s) with remainder rate >= {:.3g} rad/s < {} (hinge-only motion)",
        k_blocks, options.min_remainder_rate_rad_s, options.min_blocks);
  } else if (!result.tibia_axis_identifiable) {
    result.termination =
        fmt::format("not identifiable: tibia axis k: no dominant remainder direction (lambda2/lambda1 {:.3g} > {:.3g})",
                    result.remainder_eigenvalue_ratio, options.max_eigenvalue_ratio);
  } else {
    result.termination = "converged";
  }
}

// One axis of the block-wise estimator: the first block initialises (principal direction of its unit vectors),
// later blocks update a <- unit(a + g (m - a)) with m the normalised mean of the sign-aligned unit vectors.
class BlockAxis {
 public:
  explicit BlockAxis(double gain) : gain_(gain) {}

  // Returns true when the block updated the axis.
  bool update(const std::vector<Eigen::Vector3d>& units) {
    if (units.empty()) return false;
    if (!axis_) {
      Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
      for (const auto& u : units) s.noalias() += u * u.transpose();
      axis_ = principal(s).direction;
      return true;
    }
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& u : units) mean += u.dot(*axis_) < 0.0 ? -u : u;
    if (mean.norm() <= 0.0) return false;
    axis_ = (*axis_ + gain_ * (mean.normalized() - *axis_)).normalized();
    return true;
  }

  bool initialised() const { return axis_.has_value(); }
  const Eigen::Vector3d& axis() const { return *axis_; }

 private:
  double gain_;
  std::optional<Eigen::Vector3d> axis_;
};

}  // namespace

TwoAxesRates two_axes_rates(const Series3& omega_femur, const Series3& omega_tibia,
                            const RotationSeries& tibia_from_femur) {
  require(omega_femur.rows() > 0, "two-axes model: empty window");
  require(omega_femur.rows() == omega_tibia.rows(),
          fmt::format("two-axes model: {} femur and {} tibia samples", omega_femur.rows(), omega_tibia.rows()));
  require(tibia_from_femur.size() == static_cast<std::size_t>(omega_femur.rows()),
          fmt::format("two-axes model: {} relative orientations for {} samples", tibia_from_femur.size(),
                      omega_femur.rows()));
  require(omega_femur.allFinite() && omega_tibia.allFinite(), "two-axes model: non-finite angular velocity");
  // A rate no gyroscope reads (also one whose square would make |omega_r| and the scatters infinite) would move
  // the axes.
  require_plausible_imu(omega_femur, ImuQuantity::gyroscope, "two-axes model", "omega_femur_in_sensor");
  require_plausible_imu(omega_tibia, ImuQuantity::gyroscope, "two-axes model", "omega_tibia_in_sensor");
  TwoAxesRates r;
  r.relative_in_femur.resize(omega_femur.rows(), 3);
  r.relative_rate.resize(omega_femur.rows());
  r.relative_unit.resize(omega_femur.rows(), 3);
  r.tibia_from_femur.resize(tibia_from_femur.size());
  for (Eigen::Index t = 0; t < omega_femur.rows(); ++t) {
    const Eigen::Quaterniond& q = tibia_from_femur[static_cast<std::size_t>(t)];
    // A non-finite coefficient makes the squared norm NaN or infinite, which fails the comparison too.
    if (!(std::abs(q.squaredNorm() - 1.0) <= 2e-6)) {
      throw InputError("two-axes model: relative orientation is not a unit quaternion");
    }
    const Eigen::Matrix3d rt = q.toRotationMatrix();
    r.tibia_from_femur[static_cast<std::size_t>(t)] = rt;
    const Eigen::Vector3d w = rt.transpose() * omega_tibia.row(t).transpose() - omega_femur.row(t).transpose();
    r.relative_in_femur.row(t) = w.transpose();
    const double rate = w.norm();
    r.relative_rate(t) = rate;
    const Eigen::Vector3d unit = rate > 0.0 ? Eigen::Vector3d(w / rate) : Eigen::Vector3d::Zero();
    r.relative_unit.row(t) = unit.transpose();
  }
  r.femur_rate_rms = rms(omega_femur);
  r.tibia_rate_rms = rms(omega_tibia);
  return r;
}

TwoAxesResult estimate_two_axes(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                const RotationSeries& tibia_sensor_from_femur_sensor, const TwoAxesOptions& options) {
  options.validate();
  return estimate_two_axes(two_axes_rates(omega_femur_in_sensor, omega_tibia_in_sensor, tibia_sensor_from_femur_sensor),
                           options);
}

TwoAxesResult estimate_two_axes_pca(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                    const RotationSeries& tibia_sensor_from_femur_sensor,
                                    const TwoAxesOptions& options) {
  options.validate();
  return estimate_two_axes_pca(
      two_axes_rates(omega_femur_in_sensor, omega_tibia_in_sensor, tibia_sensor_from_femur_sensor), options);
}

namespace {

// The estimators on the samples at(0), at(1), ..., at(n - 1) of `rates` (the window itself, or a bootstrap
// replicate's indices). full: also the unexplained-rate cost and the termination text, which a replicate does not
// need; the axes, counts and flags are the same either way.
template <typename At>
TwoAxesResult iterative_estimate(const TwoAxesRates& rates, Eigen::Index n, At at, const TwoAxesOptions& options,
                                 bool full) {
  // A block (the last one may be shorter) is used when at least half of block_size samples pass the threshold.
  const std::size_t needed = half_block(options.block_size);
  BlockAxis l(options.low_pass_gain);
  BlockAxis k(options.low_pass_gain);
  int l_blocks = 0;
  int k_blocks = 0;
  int remainder_used = 0;
  Eigen::Matrix3d unit_scatter = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d remainder_unit_scatter = Eigen::Matrix3d::Zero();
  std::vector<Eigen::Vector3d> units;
  std::vector<Eigen::Vector3d> remainder_units;
  // A block holds at most block_size (and at most n) of each: no reallocation inside the loop (a bootstrap runs this
  // 50 times a window).
  const auto block_capacity = static_cast<std::size_t>(std::min<Eigen::Index>(options.block_size, n));
  units.reserve(block_capacity);
  remainder_units.reserve(block_capacity);
  for (Eigen::Index begin = 0; begin < n; begin += options.block_size) {
    const Eigen::Index end = std::min<Eigen::Index>(n, begin + options.block_size);
    units.clear();
    for (Eigen::Index t = begin; t < end; ++t) {
      const Eigen::Index s = at(t);
      const double rate = rates.relative_rate(s);
      if (rate >= options.min_rate_rad_s && rate > 0.0) units.push_back(rates.relative_unit.row(s).transpose());
    }
    if (units.size() >= needed && l.update(units)) {
      ++l_blocks;
      for (const auto& u : units) unit_scatter.noalias() += u * u.transpose();
    }
    if (!l.initialised()) continue;
    // k from every block once l exists, with the current l (Weygers et al. 2021, Sect. 2.5); the remainder has its
    // own rate threshold, as secondary rotations are slower than flexion.
    remainder_units.clear();
    for (Eigen::Index t = begin; t < end; ++t) {
      const Eigen::Vector3d r = remainder_in_tibia(rates, at(t), l.axis());
      const double rate = r.norm();
      if (rate >= options.min_remainder_rate_rad_s && rate > 0.0) remainder_units.push_back(r / rate);
    }
    if (remainder_units.size() < needed || !k.update(remainder_units)) continue;
    ++k_blocks;
    remainder_used += static_cast<int>(remainder_units.size());
    for (const auto& u : remainder_units) remainder_unit_scatter.noalias() += u * u.transpose();
  }

  TwoAxesResult result;
  result.iterations = l_blocks;
  result.tibia_iterations = k_blocks;
  result.remainder_samples_used = remainder_used;
  if (l.initialised()) {
    result.axis_femur_in_sensor = canonical_sign(l.axis()) * l.axis();
    result.eigenvalue_ratio = principal(unit_scatter).ratio;
    if (full) {
      result.final_cost = unexplained(rates, l.axis(), options.min_rate_rad_s, &result.samples_used);
      result.residual_rms = std::sqrt(result.final_cost);
    }
  } else {
    result.eigenvalue_ratio = 1.0;
  }
  if (k.initialised()) {
    result.axis_tibia_in_sensor = canonical_sign(k.axis()) * k.axis();
    result.remainder_eigenvalue_ratio = principal(remainder_unit_scatter).ratio;
  } else {
    result.remainder_eigenvalue_ratio = 1.0;
  }
  if (full)
    finish(result, rates, l_blocks, k_blocks, options);
  else
    set_flags(result, l_blocks, k_blocks, options);
  return result;
}

template <typename At>
TwoAxesResult batch_estimate(const TwoAxesRates& rates, Eigen::Index n, At at, const TwoAxesOptions& options,
                             bool full) {
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  int used = 0;
  for (Eigen::Index t = 0; t < n; ++t) {
    const Eigen::Index s = at(t);
    const double rate = rates.relative_rate(s);
    if (rate < options.min_rate_rad_s || rate == 0.0) continue;
    const Eigen::Vector3d w = rates.relative_in_femur.row(s).transpose();
    scatter.noalias() += w * w.transpose();
    ++used;
  }
  TwoAxesResult result;
  result.eigenvalue_ratio = 1.0;
  result.remainder_eigenvalue_ratio = 1.0;
  // Sample counts in units of half blocks, the same "block with motion" as the iterative estimator.
  const int half = static_cast<int>(half_block(options.block_size));
  int l_blocks = used / half;
  int k_blocks = 0;
  if (used > 0) {
    const Principal pl = principal(scatter);
    result.eigenvalue_ratio = pl.ratio;
    const Eigen::Vector3d l = pl.direction;
    Eigen::Matrix3d remainder_scatter = Eigen::Matrix3d::Zero();
    for (Eigen::Index t = 0; t < n; ++t) {
      const Eigen::Vector3d r = remainder_in_tibia(rates, at(t), l);
      if (r.norm() < options.min_remainder_rate_rad_s || r.norm() == 0.0) continue;
      remainder_scatter.noalias() += r * r.transpose();
      ++result.remainder_samples_used;
    }
    k_blocks = result.remainder_samples_used / half;
    result.axis_femur_in_sensor = canonical_sign(l) * l;
    if (result.remainder_samples_used > 0) {
      const Principal pk = principal(remainder_scatter);
      result.remainder_eigenvalue_ratio = pk.ratio;
      result.axis_tibia_in_sensor = canonical_sign(pk.direction) * pk.direction;
    }
    if (full) {
      result.final_cost = unexplained(rates, l, options.min_rate_rad_s, &result.samples_used);
      result.residual_rms = std::sqrt(result.final_cost);
    }
  }
  result.iterations = 1;
  if (full)
    finish(result, rates, l_blocks, k_blocks, options);
  else
    set_flags(result, l_blocks, k_blocks, options);
  result.converged = result.converged && result.identifiable;  // PCA: counts suffice and eigenvalues separate
  return result;
}

}  // namespace

TwoAxesResult estimate_two_axes(const TwoAxesRates& rates, const TwoAxesOptions& options) {
  options.validate();
  return iterative_estimate(rates, rates.relative_in_femur.rows(), [](Eigen::Index t) { return t; }, options, true);
}

TwoAxesResult estimate_two_axes_pca(const TwoAxesRates& rates, const TwoAxesOptions& options) {
  options.validate();
  return batch_estimate(rates, rates.relative_in_femur.rows(), [](Eigen::Index t) { return t; }, options, true);
}

TwoAxesResult estimate_two_axes_resampled(const TwoAxesRates& rates, const std::vector<Eigen::Index>& idx, bool batch,
                                          const TwoAxesOptions& options) {
  options.validate();
  const Eigen::Index m = rates.relative_in_femur.rows();
  for (const Eigen::Index k : idx) {
    if (k < 0 || k >= m) throw InputError("two-axes resample: index outside the window");
  }
  const auto at = [&idx](Eigen::Index t) { return idx[static_cast<std::size_t>(t)]; };
  const auto n = static_cast<Eigen::Index>(idx.size());
  return batch ? batch_estimate(rates, n, at, options, false) : iterative_estimate(rates, n, at, options, false);
}


}  // namespace imualign
