#pragma once
// The models' low-pass (pipeline.models.lowpass_hz, ImuOnlyOptions::lowpass_hz): a zero-phase Butterworth of an
// IMU series over its runs of finite rows, so that a gap (a dropped or implausible sample) stays a gap and never
// joins two runs in the filter.
#include "imualign/core/butterworth.h"
#include "imualign/core/series.h"

namespace imualign {

/// filtfilt_lowpass of `signal` with every row that is not all finite left out of the runs (copied through).
Series3 lowpass_finite_runs(const Series3& signal, double sample_rate_hz, const LowPassOptions& options);

}  // namespace imualign
