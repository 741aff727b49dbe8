#pragma once
// Moving-block bootstrap of a time series (Kuensch 1989): a replicate is made of blocks of `block_size`
// consecutive samples whose starts are drawn uniformly, with replacement, from the n - block_size + 1 possible
// ones, laid end to end and cut to n samples. Blocks keep the serial correlation of the samples within them,
// which an i.i.d. bootstrap of single samples would destroy. Seeded and platform-independent: the generator is
// SplitMix64 written out here, because the std:: distributions may differ between standard libraries.
#include <Eigen/Core>
#include <cstdint>
#include <vector>

namespace imualign {

struct BlockBootstrapOptions {
  int block_size = 21;        ///< samples per block; 21, the two-axes models' update block
  int replicates = 50;        ///< bootstrap replicates; 50
  std::uint64_t seed = 2021;  ///< the stream's seed; the same seed gives the same replicates
  void validate() const;
};

/// The replicates one at a time, into a buffer the caller keeps (a window's 50 replicates then need no allocation
/// past the first): the same sequence as moving_block_indices. n must be >= block_size.
class MovingBlockSampler {
 public:
  MovingBlockSampler(Eigen::Index n, const BlockBootstrapOptions& options);
  /// The next replicate's n sample indices into `replicate`; false (and `replicate` untouched) after the last.
  bool next(std::vector<Eigen::Index>& replicate);

 private:
  Eigen::Index n_;
  int block_size_;
  int remaining_;
  std::uint64_t starts_;
  std::uint64_t state_;
};

/// The sample indices of every replicate (replicates x n). n must be >= block_size.
std::vector<std::vector<Eigen::Index>> moving_block_indices(Eigen::Index n, const BlockBootstrapOptions& options);

}  // namespace imualign
