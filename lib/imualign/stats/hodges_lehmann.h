#pragma once
// Order statistics of the n_a n_b pairwise differences {a_i - b_j} without materialising them: the
// Hodges-Lehmann two-sample shift (median of the differences) and the order-statistic interval around it.
// With a and b sorted ascending, d_ij = fl(a_i - b_j) is non-decreasing in i and non-increasing in j (IEEE
// rounding is monotone), so #{d_ij <= t} is one O(n_a + n_b) staircase walk over the implicit sorted matrix
// (the matrix of Johnson & Mizoguchi 1978 and Monahan 1984, ACM TOMS Alg. 616). The k-th smallest is found by
// bisection on the IEEE-754 total order of t, at most 64 walks, until the bracket holds O(n) differences, which
// are then listed and selected among (nth_element): the result is an element of the set, bitwise equal to what
// sorting all pairs gives (a zero as +0, see kth_smallest). Cost O(n log n) to sort, at most 64 O(n) walks per
// order statistic; memory O(n_a + n_b); 64-bit counts.
#include <cstdint>
#include <span>
#include <vector>

namespace imualign::stats {

class PairwiseDifferences {
 public:
  /// Copies and sorts both samples. Throws InputError when a value is NaN (infinite differences are fine).
  PairwiseDifferences(std::span<const double> a, std::span<const double> b);

  /// n_a n_b, the number of differences.
  std::uint64_t size() const { return static_cast<std::uint64_t>(a_.size()) * b_.size(); }
  /// #{(i, j) : a_i - b_j <= t}, O(n_a + n_b).
  std::uint64_t count_at_most(double t) const;
  /// #{(i, j) : a_i - b_j < t}, O(n_a + n_b).
  std::uint64_t count_less(double t) const;
  /// The k-th smallest difference, k in [1, size()] (1-based, as R indexes order statistics); throws InputError
  /// for k outside that range. A zero is returned as +0 (sorting all pairs gives -0 or +0 as the sort falls when
  /// the data hold -0).
  double kth_smallest(std::uint64_t k) const;
  /// Median: the middle order statistic, or the mean of the two middle ones when size() is even.
  /// Throws InputError when a sample is empty.
  double median() const;

 private:
  double largest_at_most(double t) const;  ///< max{d_ij <= t}; -inf when there is none
  double smallest_above(double t) const;   ///< min{d_ij > t}; +inf when there is none
  /// {d_ij : lower < d_ij <= upper}, of which there are `count`
  std::vector<double> between(double lower, double upper, std::uint64_t count) const;

  std::vector<double> a_;  // ascending
  std::vector<double> b_;  // ascending
};

/// Hodges-Lehmann estimate of the shift of a relative to b: the median of all a_i - b_j (Hodges & Lehmann 1963).
double hodges_lehmann_shift(std::span<const double> a, std::span<const double> b);

}  // namespace imualign::stats
