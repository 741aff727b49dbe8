#include "imualign/calibration/clock_offset.h"
#include "imualign/core/numeric_constants.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace imualign {

namespace {

void require_increasing(const Eigen::VectorXd& time_s, const char* what) {
  for (Eigen::Index i = 1; i < time_s.size(); ++i)
    if (!(time_s[i] > time_s[i - 1]))
      throw std::invalid_argument(fmt::format("estimate_clock_offset: {} time is not strictly increasing at {}", what, i));
}

/// Frames each side of a sample that half a baseline spans on this time base (at least 1).
Eigen::Index half_baseline_frames(const Eigen::VectorXd& time_s, double baseline_s) {
  if (time_s.size() < 2) return 1;
  const double dt = (time_s[time_s.size() - 1] - time_s[0]) / static_cast<double>(time_s.size() - 1);
  return std::max<Eigen::Index>(1, static_cast<Eigen::Index>(std::lround(0.5 * baseline_s / dt)));
}

/// Pearson correlation accumulators of one bone at one lag, on values already centred near their means.
struct Moments {
  double n = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  void add(double x, double y) {
    n += 1;
    sx += x;
    sy += y;
    sxx += x * x;
    syy += y * y;
    sxy += x * y;
  }
  double correlation() const {
    const double vx = n * sxx - sx * sx, vy = n * syy - sy * sy;
    if (!(vx > 0.0) || !(vy > 0.0)) return kNaN;
    return (n * sxy - sx * sy) / std::sqrt(vx * vy);
  }
};

double finite_mean(const Eigen::VectorXd& v) {
  double s = 0.0;
  long n = 0;
  for (Eigen::Index i = 0; i < v.size(); ++i)
    if (std::isfinite(v[i])) s += v[i], ++n;
  return n > 0 ? s / static_cast<double>(n) : 0.0;
}

long finite_count(const Eigen::VectorXd& v) {
  long n = 0;
  for (Eigen::Index i = 0; i < v.size(); ++i) n += std::isfinite(v[i]) ? 1 : 0;
  return n;
}

// The peak of the correlation over lags (r[l + lags] at lag l steps, NaN where unusable), refined by the parabola
// through it and its neighbours, with the second local maximum and the verdict; fills result (step_s set).
void analyse_correlation(const std::vector<double>& r, long lags, const ClockOffsetOptions& options,
                         ClockOffsetResult& result) {
  long peak = -1;
  for (std::size_t i = 0; i < r.size(); ++i)
    if (std::isfinite(r[i]) && (peak < 0 || r[i] > r[static_cast<std::size_t>(peak)])) peak = static_cast<long>(i);
  if (peak < 0) {
    result.problem = fmt::format(
        "no lag within +-{} s pairs {:.0f} % of the shorter recording's samples with a known rate (the optical one "
        "where the cluster is tracked); the recordings do not overlap enough in time",
        options.max_offset_s, 100.0 * options.min_overlap);
    result.peak_correlation = kNaN;  // no correlation was computed
    return;
  }
  const auto at = [&](long i) { return i >= 0 && i < static_cast<long>(r.size()) ? r[static_cast<std::size_t>(i)] : kNaN; };
  const auto lag_s = [&](double i) { return (i - static_cast<double>(lags)) * result.step_s; };
  result.peak_correlation = r[static_cast<std::size_t>(peak)];
  double refined = static_cast<double>(peak);
  const double left = at(peak - 1), right = at(peak + 1);
  const bool edge = !std::isfinite(left) || !std::isfinite(right);
  if (!edge) {
    const double curvature = left - 2.0 * result.peak_correlation + right;
    if (curvature < 0.0) refined += std::clamp(0.5 * (left - right) / curvature, -0.5, 0.5);
  }
  result.offset_s = lag_s(refined);

  result.second_peak_correlation = -1.0;
  const double separation = options.min_peak_separation_s / result.step_s;
  for (long i = 0; i < static_cast<long>(r.size()); ++i) {
    const double v = at(i);
    if (!std::isfinite(v) || std::abs(static_cast<double>(i - peak)) < separation) continue;
    const double a = at(i - 1), c = at(i + 1);
    // A local maximum; a lag next to the end of the searched range counts, since the curve may rise beyond it.
    if ((std::isfinite(a) && a > v) || (std::isfinite(c) && c > v)) continue;
    if (v > result.second_peak_correlation) {
      result.second_peak_correlation = v;
      result.second_peak_offset_s = lag_s(static_cast<double>(i));
    }
  }

  if (edge)
    result.problem = fmt::format(
        "the correlation is largest ({:.3f}) at {:.3f} s, the edge of the searched range (+-{} s, or of the lags "
        "with enough overlap); raise max_offset_s or give the offset",
        result.peak_correlation, result.offset_s, options.max_offset_s);
  else if (result.peak_correlation < options.min_peak_correlation)
    result.problem = fmt::format(
        "the correlation peak ({:.3f} at {:.3f} s) is below {}: the gyroscope and the markers do not show the same "
        "motion",
        result.peak_correlation, result.offset_s, options.min_peak_correlation);
  else if (result.second_peak_correlation > result.peak_correlation - options.ambiguity_margin)
    result.problem = fmt::format(
        "the correlation peak is ambiguous: {:.3f} at {:.3f} s, and {:.3f} at {:.3f} s (within {} of it); the motion "
        "repeats itself, so give the offset (sync: {{offset_s: ...}})",
        result.peak_correlation, result.offset_s, result.second_peak_correlation, result.second_peak_offset_s,
        options.ambiguity_margin);
  result.found = result.problem.empty();
}

}  // namespace

void ClockOffsetOptions::validate() const {
  const auto positive = [](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v))
      throw std::invalid_argument(fmt::format("ClockOffsetOptions: {} must be positive and finite, got {}", name, v));
  };
  positive(max_offset_s, "max_offset_s");
  positive(baseline_s, "baseline_s");
  positive(min_peak_separation_s, "min_peak_separation_s");
  if (!(min_overlap > 0.0 && min_overlap <= 1.0))
    throw std::invalid_argument(fmt::format("ClockOffsetOptions: min_overlap must be in (0, 1], got {}", min_overlap));
  if (!(min_peak_correlation > -1.0 && min_peak_correlation < 1.0))
    throw std::invalid_argument(
        fmt::format("ClockOffsetOptions: min_peak_correlation must be in (-1, 1), got {}", min_peak_correlation));
  if (!(ambiguity_margin >= 0.0 && ambiguity_margin < 2.0))
    throw std::invalid_argument(
        fmt::format("ClockOffsetOptions: ambiguity_margin must be in [0, 2), got {}", ambiguity_margin));
}

RateNorm rate_norm_from_orientations(const RotationSeries& lab_from_body, const ValidMask& valid,
                                     const Eigen::VectorXd& time_s, double baseline_s) {
  const auto n = static_cast<Eigen::Index>(lab_from_body.size());
  if (time_s.size() != n || static_cast<Eigen::Index>(valid.size()) != n)
    throw std::invalid_argument("rate_norm_from_orientations: orientations, mask and times differ in length");
  RateNorm out{time_s, Eigen::VectorXd::Constant(n, kNaN)};
  const Eigen::Index k = half_baseline_frames(time_s, baseline_s);
  for (Eigen::Index j = k; j + k < n; ++j) {
    const auto a = static_cast<std::size_t>(j - k), b = static_cast<std::size_t>(j + k);
    if (!valid[a] || !valid[b]) continue;
    const Eigen::Quaterniond q = lab_from_body[a].conjugate() * lab_from_body[b];
    // Rotation angle of q, robust near 0 and pi: 2 atan2(|v|, |w|).
    const double angle = 2.0 * std::atan2(q.vec().norm(), std::abs(q.w()));
    out.rate_rad_s[j] = angle / (time_s[j + k] - time_s[j - k]);
  }
  return out;
}

RateNorm rate_norm_from_gyroscope(const Series3& omega_in_sensor, const Eigen::VectorXd& time_s, double baseline_s) {
  const Eigen::Index n = omega_in_sensor.rows();
  if (time_s.size() != n) throw std::invalid_argument("rate_norm_from_gyroscope: samples and times differ in length");
  RateNorm out{time_s, Eigen::VectorXd::Constant(n, kNaN)};
  const Eigen::Index k = half_baseline_frames(time_s, baseline_s);
  // Prefix sums of each component and of non-finite samples, so every average costs O(1).
  Series3 sum = Series3::Zero(n + 1, 3);
  std::vector<long> bad(static_cast<std::size_t>(n) + 1, 0);
  for (Eigen::Index i = 0; i < n; ++i) {
    const bool finite = omega_in_sensor.row(i).allFinite();
    sum.row(i + 1) = sum.row(i);
    if (finite) sum.row(i + 1) += omega_in_sensor.row(i);
    bad[static_cast<std::size_t>(i) + 1] = bad[static_cast<std::size_t>(i)] + (finite ? 0 : 1);
  }
  for (Eigen::Index j = k; j + k < n; ++j) {
    const Eigen::Index a = j - k, b = j + k;
    if (bad[static_cast<std::size_t>(b) + 1] != bad[static_cast<std::size_t>(a)]) continue;
    // Trapezoid over [t_a, t_b]: the mean rate that the orientation change from a to b integrates.
    const Eigen::RowVector3d inner = sum.row(b) - sum.row(a + 1);
    const Eigen::RowVector3d mean =
        (inner + 0.5 * (omega_in_sensor.row(a) + omega_in_sensor.row(b))) / static_cast<double>(2 * k);
    out.rate_rad_s[j] = mean.norm();
  }
  return out;
}

ClockOffsetResult estimate_clock_offset(const std::vector<RateNorm>& inertial, const std::vector<RateNorm>& optical,
                                        const ClockOffsetOptions& options) {
  options.validate();
  if (inertial.empty() || inertial.size() != optical.size())
    throw std::invalid_argument("estimate_clock_offset: one optical rate norm is needed per inertial one");
  for (std::size_t b = 0; b < inertial.size(); ++b) {
    if (inertial[b].time_s.size() != inertial[b].rate_rad_s.size() ||
        optical[b].time_s.size() != optical[b].rate_rad_s.size())
      throw std::invalid_argument("estimate_clock_offset: times and rates differ in length");
    require_increasing(inertial[b].time_s, "inertial");
    require_increasing(optical[b].time_s, "optical");
  }
  ClockOffsetResult result;
  const Eigen::VectorXd& t0 = inertial[0].time_s;
  if (t0.size() < 3) {
    result.problem = "too few inertial samples to correlate";
    return result;
  }
  result.step_s = (t0[t0.size() - 1] - t0[0]) / static_cast<double>(t0.size() - 1);
  const long lags = static_cast<long>(std::floor(options.max_offset_s / result.step_s));
  std::vector<double> r(static_cast<std::size_t>(2 * lags + 1), kNaN);

  std::vector<double> mean_g, mean_o;
  std::vector<long> needed;
  for (std::size_t b = 0; b < inertial.size(); ++b) {
    mean_g.push_back(finite_mean(inertial[b].rate_rad_s));
    mean_o.push_back(finite_mean(optical[b].rate_rad_s));
    // The shorter of the two valid spans, in inertial samples: a short marker trial inside a long IMU recording
    // pairs all of its frames at the right lag.
    const Eigen::VectorXd& to = optical[b].time_s;
    const double optical_dt = to.size() > 1 ? (to[to.size() - 1] - to[0]) / static_cast<double>(to.size() - 1) : 0.0;
    const double optical_samples =
        static_cast<double>(finite_count(optical[b].rate_rad_s)) * optical_dt / result.step_s;
    const double shorter = std::min(static_cast<double>(finite_count(inertial[b].rate_rad_s)), optical_samples);
    needed.push_back(std::max(3L, static_cast<long>(std::ceil(options.min_overlap * shorter))));
  }
  for (long l = -lags; l <= lags; ++l) {
    const double tau = static_cast<double>(l) * result.step_s;
    double sum_r = 0.0;
    bool usable = true;
    for (std::size_t b = 0; b < inertial.size() && usable; ++b) {
      const Eigen::VectorXd& tg = inertial[b].time_s;
      const Eigen::VectorXd& g = inertial[b].rate_rad_s;
      const Eigen::VectorXd& to = optical[b].time_s;
      const Eigen::VectorXd& o = optical[b].rate_rad_s;
      Moments m;
      Eigen::Index j = 0;  // optical frame at or before t + tau; moves forward only
      for (Eigen::Index i = 0; i < tg.size(); ++i) {
        if (!std::isfinite(g[i])) continue;
        const double t = tg[i] + tau;
        if (t < to[0] || t > to[to.size() - 1]) continue;
        while (j + 1 < to.size() && to[j + 1] <= t) ++j;
        double value = o[j];
        if (j + 1 < to.size() && t > to[j]) {
          const double w = (t - to[j]) / (to[j + 1] - to[j]);
          value = (1.0 - w) * o[j] + w * o[j + 1];
        }
        if (!std::isfinite(value)) continue;
        m.add(g[i] - mean_g[b], value - mean_o[b]);
      }
      const double rb = m.correlation();
      if (m.n < static_cast<double>(needed[b]) || !std::isfinite(rb)) usable = false;
      sum_r += rb;
    }
    ++result.lags_evaluated;
    if (usable) r[static_cast<std::size_t>(l + lags)] = sum_r / static_cast<double>(inertial.size());
  }

  analyse_correlation(r, lags, options, result);
  return result;
}

ClockOffsetResult estimate_clock_offset_on_grid(const std::vector<Eigen::VectorXd>& inertial_rate_rad_s,
                                                const std::vector<Eigen::VectorXd>& optical_rate_rad_s, double step_s,
                                                const ClockOffsetOptions& options) {
  options.validate();
  if (inertial_rate_rad_s.empty() || inertial_rate_rad_s.size() != optical_rate_rad_s.size())
    throw std::invalid_argument("estimate_clock_offset_on_grid: one optical rate norm is needed per inertial one");
  if (!(step_s > 0.0) || !std::isfinite(step_s))
    throw std::invalid_argument(fmt::format("estimate_clock_offset_on_grid: step_s must be positive, got {}", step_s));
  const Eigen::Index n = inertial_rate_rad_s[0].size();
  for (std::size_t b = 0; b < inertial_rate_rad_s.size(); ++b)
    if (inertial_rate_rad_s[b].size() != n || optical_rate_rad_s[b].size() != n)
      throw std::invalid_argument("estimate_clock_offset_on_grid: the series differ in length");
  ClockOffsetResult result;
  if (n < 3) {
    result.problem = "too few inertial samples to correlate";
    return result;
  }
  result.step_s = step_s;
  const long lags = static_cast<long>(std::floor(options.max_offset_s / step_s));
  std::vector<double> r(static_cast<std::size_t>(2 * lags + 1), kNaN);
  // Centred copies (as the general estimator centres on each series' finite mean) with NaN where unknown.
  std::vector<Eigen::VectorXd> g, o;
  std::vector<long> needed;
  for (std::size_t b = 0; b < inertial_rate_rad_s.size(); ++b) {
    g.push_back(inertial_rate_rad_s[b].array() - finite_mean(inertial_rate_rad_s[b]));
    o.push_back(optical_rate_rad_s[b].array() - finite_mean(optical_rate_rad_s[b]));
    const long shorter = std::min(finite_count(inertial_rate_rad_s[b]), finite_count(optical_rate_rad_s[b]));
    needed.push_back(std::max(3L, static_cast<long>(std::ceil(options.min_overlap * static_cast<double>(shorter)))));
  }
  for (long l = -lags; l <= lags; ++l) {
    double sum_r = 0.0;
    bool usable = true;
    const Eigen::Index begin = std::max<Eigen::Index>(0, -l), end = std::min<Eigen::Index>(n, n - l);
    for (std::size_t b = 0; b < g.size() && usable; ++b) {
      Moments m;
      const double* gb = g[b].data();
      const double* ob = o[b].data() + l;
      for (Eigen::Index i = begin; i < end; ++i)
        if (std::isfinite(gb[i]) && std::isfinite(ob[i])) m.add(gb[i], ob[i]);
      const double rb = m.correlation();
      if (m.n < static_cast<double>(needed[b]) || !std::isfinite(rb)) usable = false;
      sum_r += rb;
    }
    ++result.lags_evaluated;
    if (usable) r[static_cast<std::size_t>(l + lags)] = sum_r / static_cast<double>(g.size());
  }
  analyse_correlation(r, lags, options, result);
  return result;
}

}  // namespace imualign
