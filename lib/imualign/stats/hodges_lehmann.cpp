#include "imualign/stats/hodges_lehmann.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "imualign/core/error.h"

namespace imualign::stats {
namespace {

constexpr std::uint64_t kSignBit = std::uint64_t{1} << 63;

// Monotone map of the non-NaN doubles onto unsigned integers (the IEEE-754 totalOrder): -inf < ... < -0 < +0 < ...
// < +inf. Every key between those of two non-NaN doubles is itself a non-NaN double.
std::uint64_t order_key(double x) {
  const auto bits = std::bit_cast<std::uint64_t>(x);
  return (bits & kSignBit) != 0 ? ~bits : bits | kSignBit;
}

double from_order_key(std::uint64_t key) {
  return std::bit_cast<double>((key & kSignBit) != 0 ? key & ~kSignBit : ~key);
}

// -0 and +0 compare equal, so sorting all pairs leaves the sign of a zero difference to the sort's arrangement;
// here a zero order statistic is always +0.
double positive_zero(double x) {
  return x == 0.0 ? 0.0 : x;
}

std::vector<double> sorted_copy(std::span<const double> v, const char* name) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (std::isnan(v[i])) throw InputError(fmt::format("pairwise differences: sample {} value {} is NaN", name, i + 1));
  std::vector<double> out(v.begin(), v.end());
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace

PairwiseDifferences::PairwiseDifferences(std::span<const double> a, std::span<const double> b)
    : a_(sorted_copy(a, "a")), b_(sorted_copy(b, "b")) {}

// Row i (a_i ascending) holds its differences <= t at columns j >= p_i, and p_i never decreases with i: a merge-like
// walk that either moves to the next column (d_ij still above t) or counts row i and moves to the next row. Written
// without branches on the comparison, which is unpredictable.
namespace {

template <bool kStrict>
std::uint64_t count_walk(const std::vector<double>& a, const std::vector<double>& b, double t) {
  const std::size_t n = a.size(), m = b.size();
  std::uint64_t count = 0;
  std::size_t i = 0, j = 0;
  while (i < n && j < m) {
    const double d = a[i] - b[j];
    const bool above = kStrict ? d >= t : d > t;
    count += (m - j) & (std::uint64_t{0} - static_cast<std::uint64_t>(!above));
    i += static_cast<std::size_t>(!above);
    j += static_cast<std::size_t>(above);
  }
  return count;
}

}  // namespace

std::uint64_t PairwiseDifferences::count_at_most(double t) const {
  return count_walk<false>(a_, b_, t);
}

std::uint64_t PairwiseDifferences::count_less(double t) const {
  return count_walk<true>(a_, b_, t);
}

double PairwiseDifferences::largest_at_most(double t) const {
  const std::size_t m = b_.size();
  double best = -std::numeric_limits<double>::infinity();
  std::size_t j = 0;
  for (const double x : a_) {
    while (j < m && x - b_[j] > t) ++j;
    if (j < m) best = std::max(best, x - b_[j]);
  }
  return best;
}

double PairwiseDifferences::smallest_above(double t) const {
  const std::size_t m = b_.size();
  double best = std::numeric_limits<double>::infinity();
  std::size_t j = 0;
  for (const double x : a_) {
    while (j < m && x - b_[j] > t) ++j;
    if (j > 0) best = std::min(best, x - b_[j - 1]);
  }
  return best;
}

std::vector<double> PairwiseDifferences::between(double lower, double upper, std::uint64_t count) const {
  const std::size_t m = b_.size();
  std::vector<double> out;
  out.reserve(static_cast<std::size_t>(count));
  std::size_t j_upper = 0, j_lower = 0;  // first columns with d <= upper and with d <= lower
  for (const double x : a_) {
    while (j_upper < m && x - b_[j_upper] > upper) ++j_upper;
    while (j_lower < m && x - b_[j_lower] > lower) ++j_lower;
    for (std::size_t j = j_upper; j < j_lower; ++j) out.push_back(x - b_[j]);
  }
  return out;
}

double PairwiseDifferences::kth_smallest(std::uint64_t k) const {
  if (k < 1 || k > size()) throw InputError(fmt::format("pairwise differences: rank {} outside [1, {}]", k, size()));
  const double smallest = a_.front() - b_.back();
  const double largest = a_.back() - b_.front();
  std::uint64_t below = count_at_most(smallest);
  if (below >= k) return positive_zero(smallest);
  // Bracket (value of lo, value of hi] on the IEEE total order with count_at_most(lo) = below < k <= at_or_below
  // = count_at_most(hi); bisect on the order keys until the bracket is one key wide or holds few enough differences
  // to select among directly (the first steps find the binary exponent, the later ones halve the count).
  std::uint64_t lo = order_key(smallest), hi = order_key(largest);
  std::uint64_t at_or_below = size();
  // Listing a difference costs about what one walk costs per sample value: stop bisecting at n_a + n_b of them.
  const std::uint64_t direct_limit = static_cast<std::uint64_t>(a_.size()) + b_.size();
  while (hi - lo > 1 && at_or_below - below > direct_limit) {
    const std::uint64_t mid = lo + (hi - lo) / 2;
    const std::uint64_t count = count_at_most(from_order_key(mid));
    if (count >= k) {
      hi = mid;
      at_or_below = count;
    } else {
      lo = mid;
      below = count;
    }
  }
  // One key wide: the k-th is the element equal to the value of hi; read it off the matrix.
  if (hi - lo == 1) return positive_zero(largest_at_most(from_order_key(hi)));
  std::vector<double> candidates = between(from_order_key(lo), from_order_key(hi), at_or_below - below);
  const auto nth = candidates.begin() + static_cast<std::ptrdiff_t>(k - below - 1);
  std::nth_element(candidates.begin(), nth, candidates.end());
  return positive_zero(*nth);
}

double PairwiseDifferences::median() const {
  const std::uint64_t n = size();
  if (n == 0) throw InputError("pairwise differences: median of an empty set (a sample is empty)");
  if (n % 2 == 1) return kth_smallest(n / 2 + 1);
  const double lower = kth_smallest(n / 2);
  const double upper = count_at_most(lower) > n / 2 ? lower : smallest_above(lower);
  return 0.5 * (lower + upper);
}

double hodges_lehmann_shift(std::span<const double> a, std::span<const double> b) {
  return PairwiseDifferences(a, b).median();
}

}  // namespace imualign::stats
