#pragma once
// Zero-phase low-pass filtering of sampled signals.
#include "imualign/core/series.h"

namespace imualign {

struct LowPassOptions {
  double cutoff_hz = 10.0;  ///< f_c, Hz, default 10: -3 dB point of each pass (about -6 dB after forward-backward)
  int order = 2;            ///< Butterworth order of one pass; 2 as in the pipeline default
  void validate(double sample_rate_hz) const;  ///< throws InputError unless 0 < f_c < fs/2 and order in [1, 8]
};

/// Butterworth low-pass run forward then backward (zero phase, like Matlab/SciPy filtfilt with odd
/// reflection padding at both ends). Each maximal run of valid samples is filtered on its own;
/// invalid samples are copied through unchanged. An empty mask means every sample is valid.
Series3 filtfilt_lowpass(const Series3& signal, double sample_rate_hz, const LowPassOptions& options,
                         const ValidMask& valid = {});

}  // namespace imualign
