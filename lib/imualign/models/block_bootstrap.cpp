#include "imualign/models/block_bootstrap.h"

#include <fmt/format.h>

#include "imualign/core/error.h"

namespace imualign {

void BlockBootstrapOptions::validate() const {
  require(block_size >= 1, "BlockBootstrapOptions.block_size must be >= 1");
  require(replicates >= 2, "BlockBootstrapOptions.replicates must be >= 2");
}

namespace {

std::uint64_t splitmix64(std::uint64_t& state) {
  std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace

MovingBlockSampler::MovingBlockSampler(Eigen::Index n, const BlockBootstrapOptions& options)
    : n_(n), block_size_(options.block_size), remaining_(options.replicates), starts_(0), state_(options.seed) {
  options.validate();
  require(n >= options.block_size,
          fmt::format("moving-block bootstrap: {} samples, fewer than one block of {}", n, options.block_size));
  starts_ = static_cast<std::uint64_t>(n - options.block_size + 1);
}

bool MovingBlockSampler::next(std::vector<Eigen::Index>& replicate) {
  if (remaining_ == 0) return false;
  --remaining_;
  replicate.clear();
  replicate.reserve(static_cast<std::size_t>(n_));
  while (static_cast<Eigen::Index>(replicate.size()) < n_) {
    // The modulo's bias is below starts / 2^64: immaterial for any window length.
    const auto start = static_cast<Eigen::Index>(splitmix64(state_) % starts_);
    for (Eigen::Index k = 0; k < block_size_ && static_cast<Eigen::Index>(replicate.size()) < n_; ++k)
      replicate.push_back(start + k);
  }
  return true;
}

std::vector<std::vector<Eigen::Index>> moving_block_indices(Eigen::Index n, const BlockBootstrapOptions& options) {
  MovingBlockSampler sampler(n, options);
  std::vector<std::vector<Eigen::Index>> out;
  out.reserve(static_cast<std::size_t>(options.replicates));
  std::vector<Eigen::Index> replicate;
  while (sampler.next(replicate)) out.push_back(replicate);
  return out;
}

}  // namespace imualign
