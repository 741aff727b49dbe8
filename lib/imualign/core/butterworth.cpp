#include "imualign/core/butterworth.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <string>

#include "imualign/core/error.h"

namespace imualign {
namespace {

constexpr double kPiLocal = 3.14159265358979323846;

/// Odd reflection padding samples per end, per unit of order: 3 times the number of coefficients of a
/// second-order section per order (SciPy filtfilt uses 3 * the filter length).
constexpr int kPadPerOrder = 6;

/// Runs the cascade over x in place, starting from the steady state of a constant input equal to x[0]
/// (SciPy's lfilter_zi scaled by the first sample); each section has unit DC gain, so the same x[0] is the
/// steady-state input of every section.
void run_cascade(const std::vector<BiquadSection>& sections, std::vector<double>& x) {
  if (x.empty()) return;
  const double x0 = x.front();
  for (const BiquadSection& s : sections) {
    // Direct form II transposed; steady state for constant input x0 (output x0).
    double z2 = (s.b2 - s.a2) * x0;
    double z1 = (s.b1 - s.a1) * x0 + z2;
    for (double& v : x) {
      const double in = v;
      const double out = s.b0 * in + z1;
      z1 = s.b1 * in - s.a1 * out + z2;
      z2 = s.b2 * in - s.a2 * out;
      v = out;
    }
  }
}

/// Forward-backward filtering of one contiguous run x[0..n) with odd reflection padding.
void filtfilt_run(const std::vector<BiquadSection>& sections, int order, std::vector<double>& x) {
  const int n = static_cast<int>(x.size());
  if (n < 2) return;  // a single sample is its own steady state: the filter returns it unchanged
  const int pad = std::min(kPadPerOrder * order, n - 1);
  std::vector<double> ext(static_cast<std::size_t>(n + 2 * pad));
  for (int i = 0; i < pad; ++i) ext[i] = 2.0 * x[0] - x[pad - i];
  for (int i = 0; i < n; ++i) ext[pad + i] = x[i];
  for (int j = 0; j < pad; ++j) ext[pad + n + j] = 2.0 * x[n - 1] - x[n - 2 - j];
  run_cascade(sections, ext);
  std::reverse(ext.begin(), ext.end());
  run_cascade(sections, ext);
  std::reverse(ext.begin(), ext.end());
  for (int i = 0; i < n; ++i) x[i] = ext[pad + i];
}

}  // namespace

void LowPassOptions::validate(double sample_rate_hz) const {
  require(std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0,
          "low-pass: sample rate must be positive, got " + std::to_string(sample_rate_hz));
  require(std::isfinite(cutoff_hz) && cutoff_hz > 0.0 && cutoff_hz < 0.5 * sample_rate_hz,
          "low-pass: cutoff_hz must lie in (0, fs/2) = (0, " + std::to_string(0.5 * sample_rate_hz) + "), got " +
              std::to_string(cutoff_hz));
  require(order >= 1 && order <= 8, "low-pass: order must be in [1, 8], got " + std::to_string(order));
}

std::vector<BiquadSection> butterworth_lowpass_sections(double sample_rate_hz, const LowPassOptions& options) {
  options.validate(sample_rate_hz);
  const int n = options.order;
  const double fs2 = 2.0 * sample_rate_hz;
  const double warped = fs2 * std::tan(kPiLocal * options.cutoff_hz / sample_rate_hz);  // prewarped analog cut-off
  std::vector<BiquadSection> sections;
  // Analog poles warped * exp(i pi (2k + n + 1) / (2n)), k = 0..n-1; the upper-half-plane ones pair with
  // their conjugates, and for odd n the pole at -warped is real.
  for (int k = 0; k < n / 2; ++k) {
    const std::complex<double> analog = warped * std::polar(1.0, kPiLocal * (2.0 * k + n + 1.0) / (2.0 * n));
    const std::complex<double> z = (fs2 + analog) / (fs2 - analog);  // bilinear transform
    BiquadSection s;
    s.a1 = -2.0 * z.real();
    s.a2 = std::norm(z);
    const double gain = (1.0 + s.a1 + s.a2) / 4.0;  // zeros at z = -1 twice; unit gain at z = 1
    s.b0 = gain;
    s.b1 = 2.0 * gain;
    s.b2 = gain;
    sections.push_back(s);
  }
  if (n % 2 == 1) {
    const double z = (fs2 - warped) / (fs2 + warped);
    BiquadSection s;
    s.a1 = -z;
    const double gain = (1.0 - z) / 2.0;
    s.b0 = gain;
    s.b1 = gain;
    sections.push_back(s);
  }
  return sections;
}

Series3 filtfilt_lowpass(const Series3& signal, double sample_rate_hz, const LowPassOptions& options,
                         const ValidMask& valid) {
  const std::vector<BiquadSection> sections = butterworth_lowpass_sections(sample_rate_hz, options);
  const Eigen::Index rows = signal.rows();
  require(valid.empty() || static_cast<Eigen::Index>(valid.size()) == rows,
          "filtfilt_lowpass: valid mask has " + std::to_string(valid.size()) + " entries for " + std::to_string(rows) +
              " samples");
  Series3 out = signal;
  std::vector<double> run;
  Eigen::Index start = 0;
  while (start < rows) {
    if (!valid.empty() && !valid[start]) {
      ++start;
      continue;
    }
    Eigen::Index end = start;
    while (end < rows && (valid.empty() || valid[end])) ++end;
    for (int c = 0; c < 3; ++c) {
      run.assign(static_cast<std::size_t>(end - start), 0.0);
      for (Eigen::Index i = start; i < end; ++i) run[i - start] = signal(i, c);
      filtfilt_run(sections, options.order, run);
      for (Eigen::Index i = start; i < end; ++i) out(i, c) = run[i - start];
    }
    start = end;
  }
  return out;
}

}  // namespace imualign
