#pragma once
// Physical ranges of the recorded quantities. A value outside is not a measurement (a corrupted file, a wrong
// unit, a sensor fault): by default it is an InputError naming file, line and column; with
// `limits: {on_implausible: gap}` in study.yaml it becomes a gap (NaN) that tracking and the models treat as
// missing, counted per trial. Defaults cover the devices of the field (docs/reliability.md).
#include <functional>
#include <limits>
#include <string>

#include "imualign/core/numeric_constants.h"
#include "imualign/core/physical_limits.h"
#include "imualign/core/series.h"
#include "imualign/formats/imu_table.h"

namespace imualign {

enum class OnImplausible { error, gap };

struct PlausibilityLimits {
  /// |each gyroscope component| <= this, rad/s; default and maximum 4000 deg/s (69.8 rad/s), kMaxGyroscope_rad_s of
  /// core/physical_limits.h, which the models and the orientation stage also enforce: a study may lower it only.
  double gyroscope_rad_s = kMaxGyroscope_rad_s;
  /// |each accelerometer component| <= this, m/s^2; default and maximum 32 g (313.8 m/s^2), kMaxAccelerometer_m_s2.
  double accelerometer_m_s2 = kMaxAccelerometer_m_s2;
  /// |each marker coordinate| <= this, metres from the lab origin; default 50 m: well beyond any capture volume
  /// (the largest are tens of metres), well below a value that overflows later stages.
  double marker_m = 50.0;
  /// |each landmark / pin-marker coordinate| <= this, metres in the CT frame; default 10 m (a CT bore is < 1 m).
  double specimen_m = 10.0;
  /// Median rigid-fit RMS residual of a bone's pin cluster (CT coordinates) onto its recorded markers <= this,
  /// metres; default 5 mm. A rigid pin cluster fits to a fraction of a millimetre (optical and CT localisation
  /// noise, ~0.3 mm each), so a trial beyond it is not a recording of this cluster: markers in another unit (the
  /// rotation of a scaled cluster still fits, so nothing else would notice), swapped labels, another specimen's CT.
  double cluster_fit_m = 0.005;
  /// With `alignment: pooled`, each trial's own sensor-to-cluster rotation may lie at most this far from the pooled
  /// one, degrees; default 10. Sensors that stay mounted fit within 0.37 deg on the sample study; IMU files of
  /// another bone, or recordings 0.3 s out of step, give ~170 deg. Checked by the pipeline (pipeline.h,
  /// PipelineRunOptions::max_trial_alignment_spread_deg).
  double alignment_spread_deg = 10.0;
  /// A recorded time step and the declared sample rate may differ by this fraction overall; default 1 %.
  double rate_tolerance = 0.01;
  OnImplausible on_implausible = OnImplausible::error;

  /// Throws InputError unless every limit is finite and positive, and the IMU limits at most core/physical_limits.h's.
  void validate() const;
};

std::string to_string(OnImplausible v);

/// The median |a| of an accelerometer recording (rows of m/s^2; non-finite rows skipped) must be gravity's order:
/// a motion IMU on a bone measures gravity plus the limb's accelerations, whose median over a trial stays near
/// 1 g (the sample study: 9.7-10.8 m/s^2 per IMU), so beyond 3 times either way the unit is wrong (g read as
/// m/s^2 gives 1, the reverse 96). Returns the problem ("median |acc| 1.00 m/s^2, ...") or "" when the median is
/// plausible, when no sample is finite, or when every sample is exactly 0 (an accelerometer not recorded: the
/// paper's models do not use it, and the stages that do say so).
std::string gravity_problem(const Series3& acc_m_s2);
/// The median |a| gravity_problem judges (m/s^2); NaN when no sample is finite or every one is exactly 0.
double median_acceleration_norm(const Series3& acc_m_s2);
constexpr double kMaxGravityRatio = 3.0;

/// The gyroscope must turn at least as far as gravity turns in the accelerometer: a rotation tilts the sensor by
/// at most its own angle, so over 0.5-s lags (half overlapping) between quasi-static samples (|a| within 20 % of
/// g at both ends) whose gravity direction turns by at least 0.1 rad, the RMS of |sum omega dt| is at least about
/// the RMS of the tilt change (ratio >= 1 without noise; the limb's accelerations lower it: 0.66-2.59 over the
/// sample study's recordings, 1.6-1.75 over real walking exports; tests/io/plausibility_test.cpp).
/// Below 1/3 the gyroscope is in a smaller unit than declared (rad/s read as deg/s gives 0.0175), which would
/// make every window "no motion". The reverse (a gyroscope 57 times too large) cannot be told from this ratio,
/// since a rotation about gravity tilts nothing, but it can from where the gyroscope turns gravity
/// (gyro_gravity_fit below); gyro_gravity_problem applies both.
constexpr double kMinGyroToTiltRatio = 1.0 / 3.0;
constexpr double kGyroTiltLag_s = 0.5;

/// The ratio above, and the number of lags it is over (ratio NaN below 10 lags).
struct GyroTiltRatio {
  double ratio = std::numeric_limits<double>::quiet_NaN();
  long lags = 0;
};
GyroTiltRatio gyro_to_tilt_ratio(const Series3& gyr_rad_s, const Series3& acc_m_s2, double sample_rate_hz);

/// How well the gyroscope predicts the turn of gravity in the accelerometer. Over the lags of gyro_to_tilt_ratio,
/// gravity's direction at the lag's start is turned by the gyroscope (each sample's rotation exactly, in time
/// order: the sensor frame turns by omega dt, so a fixed direction turns by -omega dt in it) and compared with
/// the recorded direction at the lag's end. The misfit is the RMS of those angles over the RMS tilt: not turning
/// at all gives exactly 1, a perfect gyroscope 0, a right one with the limb's own accelerations in the
/// accelerometer up to about 1 (0.19-1.03 over the sample study's 36 recordings, 0.84 and 1.25 over two real
/// walking exports), and a gyroscope 57 times too large 2.4-8.2 on the sample study: it turns gravity the wrong
/// way and too far. This sees what the ratio of angles cannot (a gyroscope too large, the reverse of
/// kMinGyroToTiltRatio's case). Where the misfit exceeds kMaxGyroGravityMisfit, the scales 0.01-100 (6 % steps)
/// are also tried, and the best is reported with its misfit (a hint for the message; the verdict is the
/// declared unit's misfit alone). A rotation about gravity predicts no tilt at any scale, neither helping nor
/// hurting. misfit is NaN below 10 lags.
struct GyroGravityFit {
  double misfit = std::numeric_limits<double>::quiet_NaN();       ///< at the declared unit
  double best_scale = std::numeric_limits<double>::quiet_NaN();   ///< only when misfit > kMaxGyroGravityMisfit
  double best_misfit = std::numeric_limits<double>::quiet_NaN();  ///< the misfit at best_scale
  /// The misfit with the gyroscope's sign reversed (scale -1). A gyroscope of the declared sign turns gravity the
  /// right way, so this is larger where the recording tilts enough to tell: 1.00-9.8 times its misfit over the
  /// sample study's 36 recordings, 1.07-2.5 times over three real walking exports; where the limb's accelerations
  /// swamp the tilt both are near 1 and reversing may fit a little better (at most 1.19 times over 432 recordings of
  /// 12 simulated studies, all four presets). A gyroscope of the opposite sign (a negated axis set) misses by about
  /// twice the tilt, near kMaxGyroGravityMisfit, and reversed fits as a right one does.
  double misfit_reversed = std::numeric_limits<double>::quiet_NaN();
  long lags = 0;
};
GyroGravityFit gyro_gravity_fit(const Series3& gyr_rad_s, const Series3& acc_m_s2, double sample_rate_hz);
/// Twice as far off as not turning at all: between the right unit's figures above (at most 1.25) and a gyroscope
/// 57 times too large (at least 2.4).
constexpr double kMaxGyroGravityMisfit = 2.0;
/// The gyroscope's sign is reversed when reversing it fits gravity's turn this many times better (misfit over
/// misfit_reversed): gyroscopes of the right sign reach at most 1.19 (432 phantom recordings, above), so 1.5 leaves a
/// quarter of margin; the sample study's gyroscopes negated give 1.0-9.8, of which the 24 of 36 recordings beyond 1.5
/// are caught (the others, horizontal-plane trials, tilt too little to tell).
constexpr double kMinReversedSignGain = 1.5;

/// The gyroscope against the accelerometer: the ratio below kMinGyroToTiltRatio (a gyroscope too small), the
/// misfit above kMaxGyroGravityMisfit (too large, or turning gravity the wrong way), or the reversed sign fitting
/// kMinReversedSignGain times better (a gyroscope of the opposite sign). Returns the first problem, with
/// the figures and the likely cause, or "" (also with fewer than 10 lags: too little tilt to judge).
std::string gyro_gravity_problem(const Series3& gyr_rad_s, const Series3& acc_m_s2, double sample_rate_hz);
/// The same from figures already computed (the study reader keeps them for `check` and run.json).
std::string gyro_gravity_problem(const GyroTiltRatio& ratio, const GyroGravityFit& fit);

/// Applies the gyroscope and accelerometer limits to an IMU recording read outside a study (`imualign estimate`):
/// a sample with a component beyond its bound is, by `limits.on_implausible`, an InputError naming the file, the
/// sample and the value, or a gap (its gyroscope and accelerometer rows NaN, as a dropped sample). Returns the
/// number of samples made gaps. line_of_sample, when given, maps a 0-based sample to its 1-based line in the file
/// (a text format with one sample per line), which the InputError then names; without it the error has no line.
long apply_imu_limits(ImuTable& imu, const PlausibilityLimits& limits,
                      const std::function<long(Eigen::Index)>& line_of_sample = {});

}  // namespace imualign
