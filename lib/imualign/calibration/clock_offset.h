#pragma once
// Time offset between an optical and an inertial clock, from the data alone (study.yaml `sync: estimate`).
//
// The norm of a bone's angular velocity does not depend on the frame it is expressed in, so the gyroscope's
// |omega_in_sensor| and the rate norm of the bone's tracked cluster orientation are the same signal on two clocks.
// The offset is the lag of the largest normalised cross-correlation between them:
//   r(tau) = mean over bones of Pearson( g_b(t_i), o_b(t_i + tau) ),  i over inertial samples,
// where o_b is linearly interpolated on the optical time base (marker time = inertial time + tau), refined to a
// fraction of a sample by the parabola through the peak and its two neighbours.
//
// Both signals are smoothed the same way before the norm: the optical rate is the rotation angle between the
// orientations half a baseline before and after a frame, divided by the time between them (noise of the
// differentiated marker positions falls with the baseline), and the gyroscope is averaged over the same baseline,
// which is what that finite difference measures of a smooth rotation.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "imualign/core/series.h"

namespace imualign {

/// A rate norm on its own time base: rate_rad_s(i) at time_s(i); NaN where unknown (a tracking gap).
struct RateNorm {
  Eigen::VectorXd time_s;
  Eigen::VectorXd rate_rad_s;
};

struct ClockOffsetOptions {
  double max_offset_s = 5.0;   ///< |tau| searched, s; default 5. A peak on the edge of the range is refused
  double baseline_s = 0.06;    ///< smoothing baseline of both rate norms, s; default 0.06 (3 frames each side at 100 Hz)
  /// Fraction of the shorter recording's samples with a known rate (inertial, or optical where tracked) that must
  /// pair at a lag for it to count; default 0.5
  double min_overlap = 0.5;
  /// Smallest peak correlation accepted; default 0.5. Below it the two signals do not share the motion.
  double min_peak_correlation = 0.5;
  /// A second local maximum at least min_peak_separation_s away whose correlation is within this margin of the
  /// peak makes the offset ambiguous (periodic motion repeats its rate profile every period); default 0.1.
  double ambiguity_margin = 0.1;
  double min_peak_separation_s = 0.25;  ///< s; default 0.25, about the width of the peak of a 0.4-2 Hz motion
  void validate() const;
};

struct ClockOffsetResult {
  bool found = false;            ///< false: see problem; offset_s is the best lag found regardless
  std::string problem;           ///< why the offset is refused (ambiguous, weak, at the edge, too little overlap)
  double offset_s = 0.0;         ///< marker time = inertial time + offset_s, refined
  double peak_correlation = 0.0;          ///< r at the grid peak; NaN when no lag paired enough samples
  double second_peak_correlation = 0.0;   ///< largest other local maximum; -1 when there is none
  double second_peak_offset_s = 0.0;      ///< its lag
  double step_s = 0.0;                    ///< lag grid step (one inertial sample)
  int lags_evaluated = 0;
};

/// Rate norm of a tracked orientation series lab_from_body on time_s: the angle of R(t_a)^T R(t_b) over
/// t_b - t_a, with a and b the frames half a baseline before and after (at least one frame each side); NaN where
/// either frame is invalid or outside the series.
RateNorm rate_norm_from_orientations(const RotationSeries& lab_from_body, const ValidMask& valid,
                                     const Eigen::VectorXd& time_s, double baseline_s);

/// Rate norm of a gyroscope series on time_s (rad/s): each component averaged over the same frames a baseline
/// spans as in rate_norm_from_orientations, then the norm; NaN where any sample in the average is not finite.
RateNorm rate_norm_from_gyroscope(const Series3& omega_in_sensor, const Eigen::VectorXd& time_s, double baseline_s);

/// The offset of the optical clock against the inertial one; inertial[b] pairs with optical[b] (one per bone).
/// Throws std::invalid_argument when the pairs do not match or a time base is not strictly increasing.
ClockOffsetResult estimate_clock_offset(const std::vector<RateNorm>& inertial, const std::vector<RateNorm>& optical,
                                        const ClockOffsetOptions& options = {});

/// The same on one common time grid, step_s apart (sample i of every series at the same instant, as the poses of a
/// tracked study are on its IMU samples): inertial_rate_rad_s[b] pairs with optical_rate_rad_s[b] (NaN where
/// unknown), marker sample i + l with inertial sample i at lag l, offset l * step_s. With no interpolation it costs
/// a third of estimate_clock_offset on such a grid (bench/clock_offset_bench.cpp). It pairs the same samples, but for a pair or two at the ends of the
/// overlap and of gaps that the general estimator's lag times put a rounding outside the optical span (offsets
/// ~1 us apart; tests/calibration/clock_offset_test.cpp). Throws std::invalid_argument when the series differ in
/// length or step_s is not positive.
ClockOffsetResult estimate_clock_offset_on_grid(const std::vector<Eigen::VectorXd>& inertial_rate_rad_s,
                                                const std::vector<Eigen::VectorXd>& optical_rate_rad_s, double step_s,
                                                const ClockOffsetOptions& options = {});

}  // namespace imualign
