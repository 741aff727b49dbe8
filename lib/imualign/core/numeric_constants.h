#pragma once
// Numeric constants every stage uses, defined once (a file-local copy in each .cpp would be the same value under
// many names, and clashes when the files of a library are compiled together).
#include <limits>
#include <numbers>

namespace imualign {

/// A missing value: a gap in a signal, an empty table cell, an undefined statistic.
inline constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Degrees to radians, pi / 180.
inline constexpr double kDegToRad = std::numbers::pi / 180.0;
/// Standard gravity g, m/s^2 (CGPM 1901): the unit "g" of accelerometers and of the limits shown in g.
inline constexpr double kStandardGravity_m_s2 = 9.80665;

}  // namespace imualign
