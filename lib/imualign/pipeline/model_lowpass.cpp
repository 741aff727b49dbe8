#include "imualign/pipeline/model_lowpass.h"

namespace imualign {

Series3 lowpass_finite_runs(const Series3& signal, double sample_rate_hz, const LowPassOptions& options) {
  ValidMask finite(static_cast<std::size_t>(signal.rows()));
  for (Eigen::Index i = 0; i < signal.rows(); ++i)
    finite[static_cast<std::size_t>(i)] = signal.row(i).allFinite() ? 1 : 0;
  return filtfilt_lowpass(signal, sample_rate_hz, options, finite);
}

}  // namespace imualign
