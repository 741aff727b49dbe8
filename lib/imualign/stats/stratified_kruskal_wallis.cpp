#include "imualign/stats/stratified_kruskal_wallis.h"

#include <fmt/format.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>

#include "imualign/core/error.h"
#include "imualign/stats/kruskal_wallis.h"

namespace imualign::stats {

StratifiedKruskalWallisResult stratified_kruskal_wallis(const std::vector<std::vector<std::vector<double>>>& strata) {
  StratifiedKruskalWallisResult r;
  int denominator = 0;
  for (std::size_t s = 0; s < strata.size(); ++s) {
    std::vector<std::vector<double>> groups;
    for (const auto& g : strata[s]) {
      for (std::size_t i = 0; i < g.size(); ++i)
        if (!std::isfinite(g[i]))
          throw InputError(fmt::format("stratified Kruskal-Wallis, stratum {}: value {} is not finite", s + 1, i + 1));
      if (g.size() >= 2) groups.push_back(g);
    }
    // A stratum is tested only when every group present has at least 2 values (an unbalanced stratum would
    // otherwise be compared on different levels than the others).
    if (groups.size() < 2 || groups.size() != strata[s].size()) {
      ++r.strata_skipped;
      continue;
    }
    try {
      const KruskalWallisResult kw = kruskal_wallis(groups);
      r.h += kw.h;
      r.df += kw.df;
      r.n += kw.n;
      denominator += kw.n - 1;
      ++r.strata_used;
    } catch (const InputError&) {  // every value of the stratum tied: it carries no information on the groups
      ++r.strata_skipped;
    }
  }
  if (r.strata_used == 0)
    throw InputError(
        fmt::format("stratified Kruskal-Wallis: none of {} strata has 2 or more groups of at least 2 "
                    "values that are not all tied",
                    strata.size()));
  r.p_value = boost::math::cdf(boost::math::complement(boost::math::chi_squared(r.df), std::max(r.h, 0.0)));
  r.epsilon_squared = r.h / denominator;
  r.method = fmt::format("Kruskal-Wallis within {} strata, H and df summed, chi-squared p{}", r.strata_used,
                         r.strata_skipped ? fmt::format(" ({} strata not testable, left out)", r.strata_skipped) : "");
  return r;
}

}  // namespace imualign::stats
