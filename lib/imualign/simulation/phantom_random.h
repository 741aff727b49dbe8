#pragma once
// The phantom's random numbers: std::mt19937_64 engines with hand-written distributions, so a seed gives the same
// numbers with every standard library (std::uniform_real_distribution and std::normal_distribution are
// implementation-defined).
#include <Eigen/Geometry>
#include <cstdint>
#include <random>

#include "imualign/simulation/phantom_config.h"

namespace imualign {

/// An independent stream seed from a parent seed and a stream index (SplitMix64 finaliser of both).
std::uint64_t derive_seed(std::uint64_t parent, std::uint64_t stream);

class PhantomRandom {
 public:
  explicit PhantomRandom(std::uint64_t seed) : engine_(seed) {}
  /// Uniform in [0, 1) from the top 53 bits of one engine output.
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  double uniform(const UniformRange& r) { return uniform(r.min, r.max); }
  /// Standard normal by the Box-Muller transform (pairs; the second value is kept for the next call).
  double normal();
  /// Uniform on SO(3) (Shoemake 1992, from three uniforms).
  Eigen::Quaterniond rotation();
  /// Uniform on the unit sphere.
  Eigen::Vector3d unit_vector();

 private:
  std::mt19937_64 engine_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

}  // namespace imualign
