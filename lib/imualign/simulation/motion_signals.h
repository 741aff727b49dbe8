#pragma once
// Analytic scalar signals of the phantom's motion: every signal returns its value with exact first and second
// time derivatives, so angular velocity and acceleration follow from the trajectory without differencing.
#include <array>
#include <vector>

#include "imualign/simulation/fast_sincos.h"
#include "imualign/simulation/phantom_config.h"
#include "imualign/simulation/phantom_random.h"

namespace imualign {

/// Value with first and second derivative with respect to one variable.
struct Jet {
  double v = 0.0;
  double d = 0.0;
  double dd = 0.0;
};

/// f(x(t)) from f, f', f'' at x and the jet of x: the chain rule to second order.
inline Jet compose(double f, double df, double ddf, const Jet& x) {
  return {f, df * x.d, ddf * x.d * x.d + df * x.dd};
}
inline Jet operator+(const Jet& a, const Jet& b) {
  return {a.v + b.v, a.d + b.d, a.dd + b.dd};
}
inline Jet operator*(double k, const Jet& a) {
  return {k * a.v, k * a.d, k * a.dd};
}

/// Band-limited zero-mean signal: a sum of sinusoids with random frequencies in a band, random phases and
/// weights, scaled to a given RMS.
class BandLimited {
 public:
  static constexpr int kComponents = 5;
  BandLimited() = default;
  BandLimited(PhantomRandom& rng, double rms, const UniformRange& band_hz);
  Jet operator()(double x) const;
  /// Integral from 0 to x.
  double integral(double x) const;

 private:
  std::array<double, kComponents> amplitude_{};
  std::array<double, kComponents> omega_{};  // rad per unit of x
  std::array<double, kComponents> phase_{};
  std::array<double, kComponents> cos_phase_{};
};

/// Piecewise-constant level with C2 smooth transitions (quintic smoothstep) at the start of every segment
/// after the first; exact integral.
class SmoothLevels {
 public:
  SmoothLevels() = default;
  /// Segment i spans [starts[i], starts[i+1]) at levels[i]; starts[0] must be 0; transitions last
  /// transition (not longer than any segment).
  SmoothLevels(std::vector<double> starts, std::vector<double> levels, double transition);
  Jet operator()(double x) const;   ///< level, its derivative, second derivative
  double integral(double x) const;  ///< from 0 to x
  /// Time-average over [0, x].
  double mean(double x) const { return x > 0.0 ? integral(x) / x : (*this)(0.0).v; }

 private:
  int segment(double x) const;
  std::vector<double> starts_;
  std::vector<double> levels_;
  std::vector<double> cumulative_;  // integral up to starts_[i]
  double transition_ = 1.0;
};

/// Motion clock tau(t): 0 during a rest of `rest` s, then a C2 ramp of `ramp` s to unit rate, so every signal of
/// tau starts from rest with zero velocity and acceleration.
class MotionClock {
 public:
  MotionClock() = default;
  MotionClock(double rest, double ramp) : rest_(rest), ramp_(ramp) {}
  Jet operator()(double t) const;

 private:
  double rest_ = 0.0;
  double ramp_ = 0.0;
};

}  // namespace imualign
