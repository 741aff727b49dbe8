#pragma once
// Domain matchers and helpers for imualign tests.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdint>
#include <exception>
#include <random>
#include <string>

#include "imualign/geometry/rotation.h"

namespace imualign::testing {

/// Angle between two rotations below tol_deg.
MATCHER_P2(RotationNearDeg, expected, tol_deg,
           "rotation within " + ::testing::PrintToString(tol_deg) + " deg") {
  const double angle = rotation_angle_between_deg(Eigen::Quaterniond(arg), Eigen::Quaterniond(expected));
  *result_listener << "angle " << angle << " deg";
  return angle <= tol_deg;
}

/// Sign-free axis within tol_deg (v and -v are the same axis).
MATCHER_P2(AxisNearDeg, expected, tol_deg, "axis within " + ::testing::PrintToString(tol_deg) + " deg") {
  const double angle = axis_angle_deg(Eigen::Vector3d(arg), Eigen::Vector3d(expected));
  *result_listener << "angle " << angle << " deg";
  return angle <= tol_deg;
}

/// Signed direction within tol_deg.
MATCHER_P2(DirectionNearDeg, expected, tol_deg,
           "direction within " + ::testing::PrintToString(tol_deg) + " deg") {
  const double angle = direction_angle_deg(Eigen::Vector3d(arg), Eigen::Vector3d(expected));
  *result_listener << "angle " << angle << " deg";
  return angle <= tol_deg;
}

/// Seeded RNG for tests; the seed is printed with any failure of the test that made it.
class SeededRng {
 public:
  explicit SeededRng(std::uint64_t seed)
      : seed_(seed), engine_(seed), trace_(__FILE__, __LINE__, "rng seed " + std::to_string(seed)) {}
  std::mt19937_64& engine() { return engine_; }
  double uniform(double lo, double hi) { return std::uniform_real_distribution<double>(lo, hi)(engine_); }
  double normal(double sd = 1.0) { return std::normal_distribution<double>(0.0, sd)(engine_); }
  Eigen::Vector3d unit_vector();   ///< uniform on the sphere
  Eigen::Quaterniond rotation();   ///< uniform on SO(3)
  std::uint64_t seed() const { return seed_; }

 private:
  std::uint64_t seed_;
  std::mt19937_64 engine_;
  ::testing::ScopedTrace trace_;
};

/// Path inside the source tree (tests read committed fixtures from there).
std::string source_path(const std::string& relative);

/// The message of the exception of type E (or derived) that f throws; "" when it throws none. Other exceptions
/// propagate, failing the test.
template <class E = std::exception, class F>
std::string thrown_message(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  }
  return "";
}

}  // namespace imualign::testing
