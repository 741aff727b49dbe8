#pragma once
// The physical ranges of IMU readings, defined once: the study and file readers' default limits
// (io/study/plausibility.h) and the check of the library's stages on signals passed straight to them. A reading
// beyond its range is not a measurement (a corrupted value, a wrong unit, a sensor fault) and would move every
// estimate it enters, so the models and the orientation stage refuse it instead of fitting it.
#include <numbers>
#include <string>
#include <string_view>

#include "imualign/core/numeric_constants.h"
#include "imualign/core/series.h"

namespace imualign {

/// |each gyroscope component| <= this, rad/s: 4000 deg/s (69.8 rad/s), twice the +-2000 deg/s range of the usual
/// motion IMUs (Xsens MTw, APDM Opal, Delsys, Noraxon), the top of the ranges sold for sport IMUs.
inline constexpr double kMaxGyroscope_deg_s = 4000.0;
/// The same in rad/s, computed as (4000 pi) / 180: one rounding below 4000 * kDegToRad.
inline constexpr double kMaxGyroscope_rad_s = kMaxGyroscope_deg_s * std::numbers::pi / 180.0;
/// |each accelerometer component| <= this, g: 32 g (313.8 m/s^2), twice the 16 g class of motion IMUs.
inline constexpr double kMaxAccelerometer_g = 32.0;
inline constexpr double kMaxAccelerometer_m_s2 = kMaxAccelerometer_g * kStandardGravity_m_s2;

enum class ImuQuantity { gyroscope, accelerometer };

/// The first sample of `series` with a component beyond `limit` in magnitude (+-Inf included; NaN is not beyond
/// any limit: a gap, which each stage handles as its header says), or -1.
Eigen::Index first_sample_beyond(const Series3& series, double limit);

/// "" when no component of `series` lies beyond the quantity's limit above (NaN gaps are not judged here); else
/// the first such sample, naming `argument`, e.g. "omega_femur_in_sensor sample 12 (0-based) has 1e+150 rad/s,
/// beyond the gyroscope's physical range of +-69.8 rad/s (4000 deg/s)".
std::string implausible_imu_sample(const Series3& series, ImuQuantity quantity, std::string_view argument);

/// Throws InputError("<context>: <implausible_imu_sample>") when that is not "".
void require_plausible_imu(const Series3& series, ImuQuantity quantity, std::string_view context,
                           std::string_view argument);

}  // namespace imualign
