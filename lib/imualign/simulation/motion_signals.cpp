#include "imualign/simulation/motion_signals.h"

#include <algorithm>
#include <cmath>

#include "imualign/core/error.h"
#include "imualign/geometry/rotation.h"

namespace imualign {
namespace {

// Quintic smoothstep S(u) = 10u^3 - 15u^4 + 6u^5 on [0, 1]: S(0)=0, S(1)=1, S' and S'' vanish at both ends.
double smoothstep(double u) {
  return u * u * u * (10.0 + u * (-15.0 + 6.0 * u));
}
double smoothstep_d(double u) {
  return 30.0 * u * u * (1.0 + u * (-2.0 + u));
}
double smoothstep_dd(double u) {
  return 60.0 * u * (1.0 + u * (-3.0 + 2.0 * u));
}
// Integral of S from 0 to u: 2.5u^4 - 3u^5 + u^6.
double smoothstep_integral(double u) {
  return u * u * u * u * (2.5 + u * (-3.0 + u));
}

}  // namespace

BandLimited::BandLimited(PhantomRandom& rng, double rms, const UniformRange& band_hz) {
  std::array<double, kComponents> weight{};
  double power = 0.0;
  for (int k = 0; k < kComponents; ++k) {
    omega_[k] = 2.0 * kPi * rng.uniform(band_hz);
    phase_[k] = rng.uniform(0.0, 2.0 * kPi);
    cos_phase_[k] = fast_sincos(phase_[k]).cos;
    weight[k] = rng.uniform(0.5, 1.0);
    power += 0.5 * weight[k] * weight[k];
  }
  const double scale = power > 0.0 ? rms / std::sqrt(power) : 0.0;
  for (int k = 0; k < kComponents; ++k) amplitude_[k] = weight[k] * scale;
}

Jet BandLimited::operator()(double x) const {
  Jet j;
  for (int k = 0; k < kComponents; ++k) {
    if (amplitude_[k] == 0.0) continue;
    const auto [s, c] = fast_sincos(omega_[k] * x + phase_[k]);
    j.v += amplitude_[k] * s;
    j.d += amplitude_[k] * omega_[k] * c;
    j.dd -= amplitude_[k] * omega_[k] * omega_[k] * s;
  }
  return j;
}

double BandLimited::integral(double x) const {
  double sum = 0.0;
  for (int k = 0; k < kComponents; ++k) {
    if (amplitude_[k] == 0.0) continue;
    sum += amplitude_[k] / omega_[k] * (cos_phase_[k] - fast_sincos(omega_[k] * x + phase_[k]).cos);
  }
  return sum;
}

SmoothLevels::SmoothLevels(std::vector<double> starts, std::vector<double> levels, double transition)
    : starts_(std::move(starts)), levels_(std::move(levels)), transition_(transition) {
  require(!starts_.empty() && starts_.size() == levels_.size() && starts_[0] == 0.0,
          "SmoothLevels: starts and levels must be non-empty, of equal size, starting at 0");
  require(transition_ > 0.0, "SmoothLevels: transition must be positive");
  for (std::size_t i = 1; i < starts_.size(); ++i)
    require(starts_[i] - starts_[i - 1] >= transition_, "SmoothLevels: a segment is shorter than the transition");
  cumulative_.assign(starts_.size(), 0.0);
  for (std::size_t i = 1; i < starts_.size(); ++i) {
    const double length = starts_[i] - starts_[i - 1];
    double area = levels_[i - 1] * length;
    if (i >= 2) {  // segment i-1 began with a transition from levels_[i-2]
      area += (levels_[i - 2] - levels_[i - 1]) * transition_ * (1.0 - smoothstep_integral(1.0));
    }
    cumulative_[i] = cumulative_[i - 1] + area;
  }
}

int SmoothLevels::segment(double x) const {
  const auto it = std::upper_bound(starts_.begin(), starts_.end(), x);
  return std::max(0, static_cast<int>(it - starts_.begin()) - 1);
}

Jet SmoothLevels::operator()(double x) const {
  const int i = segment(x);
  const double dx = x - starts_[i];
  if (i == 0 || dx >= transition_) return {levels_[i], 0.0, 0.0};
  const double u = dx / transition_;
  const double step = levels_[i] - levels_[i - 1];
  return {levels_[i - 1] + step * smoothstep(u), step * smoothstep_d(u) / transition_,
          step * smoothstep_dd(u) / (transition_ * transition_)};
}

double SmoothLevels::integral(double x) const {
  const int i = segment(x);
  const double dx = std::max(0.0, x - starts_[i]);
  double area = levels_[i] * dx;
  if (i >= 1) {
    // level = L_i - (L_i - L_{i-1}) (1 - S(u)) during the transition
    const double u = std::min(dx, transition_) / transition_;
    area -= (levels_[i] - levels_[i - 1]) * transition_ * (u - smoothstep_integral(u));
  }
  return cumulative_[i] + area;
}

Jet MotionClock::operator()(double t) const {
  if (t <= rest_) return {0.0, 0.0, 0.0};
  if (ramp_ <= 0.0) return {t - rest_, 1.0, 0.0};
  const double dt = t - rest_;
  if (dt >= ramp_) return {ramp_ * smoothstep_integral(1.0) + (dt - ramp_), 1.0, 0.0};
  const double u = dt / ramp_;
  return {ramp_ * smoothstep_integral(u), smoothstep(u), smoothstep_d(u) / ramp_};
}

}  // namespace imualign
