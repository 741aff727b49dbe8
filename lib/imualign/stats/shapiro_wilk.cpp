#include "imualign/stats/shapiro_wilk.h"

#include <algorithm>
#include <array>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <numbers>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/stats/sample_checks.h"

namespace imualign::stats {
namespace {

// Royston (1995), Table 1 / AS R94: polynomial coefficients, constant term first.
constexpr std::array<double, 6> kC1 = {0.0, 0.221157, -0.147981, -2.07119, 4.434685, -2.706056};   // a_n in 1/sqrt(n)
constexpr std::array<double, 6> kC2 = {0.0, 0.042981, -0.293762, -1.752461, 5.682633, -3.582633};  // a_{n-1}
constexpr std::array<double, 2> kGamma = {-2.273, 0.459};                                // gamma(n), 4 <= n <= 11
constexpr std::array<double, 4> kMeanSmall = {0.544, -0.39978, 0.025054, -6.714e-4};     // mu(n), 4 <= n <= 11
constexpr std::array<double, 4> kLogSdSmall = {1.3822, -0.77857, 0.062767, -0.0020322};  // log sigma(n)
constexpr std::array<double, 4> kMeanLarge = {-1.5861, -0.31082, -0.083751, 0.0038915};  // mu(log n), n >= 12
constexpr std::array<double, 3> kLogSdLarge = {-0.4803, -0.082676, 0.0030302};           // log sigma(log n)
constexpr int kMinN = 3;
constexpr int kMaxN = 5000;  // upper limit of Royston's approximation (and of R)

template <std::size_t N>
double poly(const std::array<double, N>& c, double x) {
  double value = 0.0;
  for (std::size_t i = N; i-- > 0;) value = value * x + c[i];
  return value;
}

// Coefficients a_1..a_{n/2} (a_1 for the extreme pair), positive, for the pair (x_(n+1-i) - x_(i)).
std::vector<double> coefficients(int n) {
  const int half = n / 2;
  std::vector<double> a(half);
  if (n == 3) {
    a[0] = std::sqrt(0.5);
    return a;
  }
  const boost::math::normal standard;
  std::vector<double> m(half);
  double summ2 = 0.0;
  for (int i = 0; i < half; ++i) {
    m[i] = boost::math::quantile(standard, (i + 1 - 0.375) / (n + 0.25));  // negative: lower half
    summ2 += m[i] * m[i];
  }
  summ2 *= 2.0;
  const double ssumm2 = std::sqrt(summ2);
  const double rsn = 1.0 / std::sqrt(static_cast<double>(n));
  const double a1 = poly(kC1, rsn) - m[0] / ssumm2;
  int first_scaled = 1;
  double fac = 0.0;
  if (n > 5) {
    const double a2 = -m[1] / ssumm2 + poly(kC2, rsn);
    fac = std::sqrt((summ2 - 2.0 * m[0] * m[0] - 2.0 * m[1] * m[1]) / (1.0 - 2.0 * a1 * a1 - 2.0 * a2 * a2));
    a[1] = a2;
    first_scaled = 2;
  } else {
    fac = std::sqrt((summ2 - 2.0 * m[0] * m[0]) / (1.0 - 2.0 * a1 * a1));
  }
  a[0] = a1;
  for (int i = first_scaled; i < half; ++i) a[i] = -m[i] / fac;
  return a;
}

}  // namespace

ShapiroWilkResult shapiro_wilk(std::span<const double> sample) {
  require_sample(sample, kMinN, "Shapiro-Wilk");
  const int n = static_cast<int>(sample.size());
  if (n > kMaxN) throw InputError("Shapiro-Wilk: n = " + std::to_string(n) + " exceeds 5000 (AS R94 limit)");
  std::vector<double> x(sample.begin(), sample.end());
  std::sort(x.begin(), x.end());
  const double range = x.back() - x.front();
  if (range == 0.0) throw InputError("Shapiro-Wilk: all values are identical");

  // W as the squared correlation of x with the antisymmetric coefficient vector, via 1 - W to keep precision
  // when W is close to 1 (AS R94).
  const std::vector<double> a = coefficients(n);
  std::vector<double> coef(n, 0.0);
  for (int i = 0; i < n / 2; ++i) {
    coef[i] = -a[i];
    coef[n - 1 - i] = a[i];
  }
  double mean_c = 0.0, mean_x = 0.0;
  for (int i = 0; i < n; ++i) {
    mean_c += coef[i];
    mean_x += x[i] / range;
  }
  mean_c /= n;
  mean_x /= n;
  double ssa = 0.0, ssx = 0.0, sax = 0.0;
  for (int i = 0; i < n; ++i) {
    const double dc = coef[i] - mean_c;
    const double dx = x[i] / range - mean_x;
    ssa += dc * dc;
    ssx += dx * dx;
    sax += dc * dx;
  }
  const double root = std::sqrt(ssa * ssx);
  const double w1 = (root - sax) * (root + sax) / (ssa * ssx);  // 1 - W

  ShapiroWilkResult result;
  result.n = n;
  result.w = 1.0 - w1;
  if (n == 3) {
    // Exact: p = (6/pi) (asin(sqrt(W)) - asin(sqrt(3/4))).
    result.p_value = std::max(0.0, 6.0 / std::numbers::pi * (std::asin(std::sqrt(result.w)) - std::numbers::pi / 3.0));
    result.method = "Shapiro-Wilk (Royston 1995 AS R94), exact p for n = 3";
    return result;
  }
  double y = std::log(w1);
  double mu = 0.0, sigma = 0.0;
  if (n <= 11) {
    const double gamma = poly(kGamma, n);
    result.method = "Shapiro-Wilk (Royston 1995 AS R94), small-sample approximation (4 <= n <= 11)";
    if (y >= gamma) {
      result.p_value = 1e-99;  // beyond the transformation's support: W far below any normal sample (as AS R94)
      return result;
    }
    y = -std::log(gamma - y);
    mu = poly(kMeanSmall, n);
    sigma = std::exp(poly(kLogSdSmall, n));
  } else {
    const double log_n = std::log(static_cast<double>(n));
    mu = poly(kMeanLarge, log_n);
    sigma = std::exp(poly(kLogSdLarge, log_n));
    result.method = "Shapiro-Wilk (Royston 1995 AS R94), large-sample approximation (n >= 12)";
  }
  result.p_value = boost::math::cdf(boost::math::complement(boost::math::normal(mu, sigma), y));
  return result;
}

}  // namespace imualign::stats
