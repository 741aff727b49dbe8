#include "imualign/pipeline/window_selection.h"

#include <fmt/format.h>

#include <cmath>
#include <stdexcept>

#include "imualign/core/error.h"
#include "imualign/pipeline/model_lowpass.h"

namespace imualign {

void ActiveWindowOptions::validate() const {
  if (length < 1) throw std::invalid_argument(fmt::format("active windows: length must be >= 1, got {}", length));
  if (!(std::isfinite(min_rate_rad_s) && min_rate_rad_s >= 0.0))
    throw std::invalid_argument(
        fmt::format("active windows: min_rate_rad_s must be a finite number >= 0, got {}", min_rate_rad_s));
  if (!(min_active_fraction > 0.0 && min_active_fraction <= 1.0))
    throw std::invalid_argument(
        fmt::format("active windows: min_active_fraction must be in (0, 1], got {}", min_active_fraction));
  if (min_gap < 0) throw std::invalid_argument(fmt::format("active windows: min_gap must be >= 0, got {}", min_gap));
  if (max_count < 0)
    throw std::invalid_argument(fmt::format("active windows: max_count must be >= 0 (0: no limit), got {}", max_count));
}

ValidMask active_samples(const Series3& gyr_femur_rad_s, const Series3& gyr_tibia_rad_s, double min_rate_rad_s) {
  if (gyr_femur_rad_s.rows() != gyr_tibia_rad_s.rows())
    throw std::invalid_argument(fmt::format("active windows: {} femur and {} tibia gyroscope samples",
                                            gyr_femur_rad_s.rows(), gyr_tibia_rad_s.rows()));
  const Eigen::Index n = gyr_femur_rad_s.rows();
  ValidMask active(static_cast<std::size_t>(n), 0);
  const double min_sq = min_rate_rad_s * min_rate_rad_s;
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto f = gyr_femur_rad_s.row(i);
    const auto t = gyr_tibia_rad_s.row(i);
    // NaN compares false, so a gap is never active.
    active[static_cast<std::size_t>(i)] = (f.squaredNorm() >= min_sq && t.squaredNorm() >= min_sq) ? 1 : 0;
  }
  return active;
}

std::vector<int> select_active_windows(const Series3& gyr_femur_rad_s, const Series3& gyr_tibia_rad_s,
                                       const ActiveWindowOptions& options) {
  options.validate();
  const ValidMask active = active_samples(gyr_femur_rad_s, gyr_tibia_rad_s, options.min_rate_rad_s);
  const long n = static_cast<long>(active.size());
  const long length = options.length;
  std::vector<int> starts;
  if (n < length) return starts;
  // Active samples in [0, k): the count of a window is one difference.
  std::vector<long> prefix(static_cast<std::size_t>(n) + 1, 0);
  for (long k = 0; k < n; ++k) prefix[static_cast<std::size_t>(k) + 1] = prefix[static_cast<std::size_t>(k)] + active[static_cast<std::size_t>(k)];
  const double needed = options.min_active_fraction * static_cast<double>(length);
  long start = 0;
  while (start + length <= n) {
    const long count = prefix[static_cast<std::size_t>(start + length)] - prefix[static_cast<std::size_t>(start)];
    if (static_cast<double>(count) >= needed) {
      starts.push_back(static_cast<int>(start));
      if (options.max_count > 0 && static_cast<int>(starts.size()) == options.max_count) break;
      start += length + options.min_gap;
    } else {
      ++start;
    }
  }
  return starts;
}

std::vector<int> trial_window_starts(const WindowSpec& spec, const Trial& trial) {
  return trial_window_starts(spec, trial, trial.imu_femur.gyr_rad_s, trial.imu_tibia.gyr_rad_s);
}

std::vector<int> model_window_starts(const WindowSpec& spec, const Trial& trial, double sample_rate_hz,
                                     double lowpass_hz, int lowpass_order) {
  if (spec.placement != WindowPlacement::active || lowpass_hz <= 0.0) return trial_window_starts(spec, trial);
  const LowPassOptions lp{lowpass_hz, lowpass_order};
  return trial_window_starts(spec, trial, lowpass_finite_runs(trial.imu_femur.gyr_rad_s, sample_rate_hz, lp),
                             lowpass_finite_runs(trial.imu_tibia.gyr_rad_s, sample_rate_hz, lp));
}

std::vector<int> trial_window_starts(const WindowSpec& spec, const Trial& trial, const Series3& gyr_femur_rad_s,
                                     const Series3& gyr_tibia_rad_s) {
  const Trial& t = trial;
  const long n = static_cast<long>(t.imu_femur.gyr_rad_s.rows());
  std::vector<int> starts;
  switch (spec.placement) {
    case WindowPlacement::consecutive:
      for (int w = 0; w < spec.count; ++w) starts.push_back(spec.offset + w * spec.length);
      break;
    case WindowPlacement::starts: {
      const auto it = spec.starts.find(t.info.id);
      if (it == spec.starts.end())
        throw InputError(fmt::format("trial {}: windows.starts gives no first samples for this trial", t.info.id));
      starts = it->second;
      break;
    }
    case WindowPlacement::active: {
      if (spec.offset >= n) return starts;
      ActiveWindowOptions o;
      o.length = spec.length;
      o.min_rate_rad_s = spec.active_min_rate_rad_s;
      o.min_active_fraction = spec.active_fraction;
      o.min_gap = spec.min_gap;
      o.max_count = spec.count;
      try {
        if (gyr_femur_rad_s.rows() != n || gyr_tibia_rad_s.rows() != n)
          throw std::invalid_argument(fmt::format("{} femur and {} tibia gyroscope samples for {}",
                                                  gyr_femur_rad_s.rows(), gyr_tibia_rad_s.rows(), n));
        starts = select_active_windows(gyr_femur_rad_s.bottomRows(n - spec.offset),
                                       gyr_tibia_rad_s.bottomRows(n - spec.offset), o);
      } catch (const std::invalid_argument& e) {
        throw InputError(fmt::format("trial {}: {}", t.info.id, e.what()));
      }
      for (int& s : starts) s += spec.offset;
      break;
    }
  }
  for (std::size_t w = 0; w < starts.size(); ++w) {
    if (starts[w] < 0 || static_cast<long>(starts[w]) + spec.length > n)
      throw InputError(fmt::format("trial {}: window {} from sample {} needs {} samples, the trial has {}", t.info.id,
                                   w + 1, starts[w], static_cast<long>(starts[w]) + spec.length, n));
    if (w > 0 && starts[w] <= starts[w - 1])
      throw InputError(fmt::format("trial {}: window starts must increase ({} after {})", t.info.id, starts[w],
                                   starts[w - 1]));
  }
  return starts;
}

}  // namespace imualign
