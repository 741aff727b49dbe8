#pragma once
// Zero-phase low-pass filtering of sampled signals.
#include <vector>

#include "imualign/core/series.h"

namespace imualign {

struct LowPassOptions {
  double cutoff_hz = 10.0;  ///< f_c, Hz, default 10: -3 dB point of each pass (about -6 dB after forward-backward)
  int order = 2;            ///< Butterworth order of one pass; 2 as in the pipeline default
  void validate(double sample_rate_hz) const;  ///< throws InputError unless 0 < f_c < fs/2 and order in [1, 8]
};

/// One section of a cascade, a0 = 1: H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2).
/// A first-order section (odd orders) has b2 = a2 = 0. Every section has unit gain at DC.
struct BiquadSection {
  double b0 = 1.0, b1 = 0.0, b2 = 0.0;
  double a1 = 0.0, a2 = 0.0;
};

/// Digital Butterworth low-pass of one pass by the bilinear transform with prewarping
/// (analog cut-off 2 fs tan(pi f_c / fs)), as cascaded sections: conjugate pole pairs first, then the real
/// pole of an odd order. Power response of one pass: |H|^2 = 1 / (1 + (tan(pi f/fs) / tan(pi f_c/fs))^(2 order)).
std::vector<BiquadSection> butterworth_lowpass_sections(double sample_rate_hz, const LowPassOptions& options);

/// Butterworth low-pass run forward then backward (zero phase, like Matlab/SciPy filtfilt with odd
/// reflection padding at both ends). Each maximal run of valid samples is filtered on its own;
/// invalid samples are copied through unchanged. An empty mask means every sample is valid.
Series3 filtfilt_lowpass(const Series3& signal, double sample_rate_hz, const LowPassOptions& options,
                         const ValidMask& valid = {});

}  // namespace imualign
