#pragma once
// Sampled signals. One row per sample; rows are consecutive samples at the study's sample rate.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdint>
#include <vector>

namespace imualign {

/// N x 3 signal, one sample per row (angular velocity, acceleration, a marker trajectory).
using Series3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
/// One orientation per sample (quaternion convention: see geometry/rotation.h).
using RotationSeries = std::vector<Eigen::Quaterniond>;
/// Per-sample validity; 1 = usable, 0 = not (a tracking gap, a filtered-out sample).
using ValidMask = std::vector<std::uint8_t>;

/// Root mean square of the rows' norms, sqrt(sum |row|^2 / rows): the magnitude of a rate signal; NaN for no rows.
inline double series_rms(const Series3& s) { return std::sqrt(s.squaredNorm() / static_cast<double>(s.rows())); }

}  // namespace imualign
