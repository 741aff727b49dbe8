#include "imualign/stats/p_adjust.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "imualign/core/error.h"

namespace imualign::stats {

std::string to_string(PAdjust method) {
  switch (method) {
    case PAdjust::none:
      return "none";
    case PAdjust::bonferroni:
      return "bonferroni";
    case PAdjust::holm:
      return "holm";
  }
  return "none";
}

std::optional<PAdjust> parse_p_adjust(const std::string& text) {
  if (text == "none") return PAdjust::none;
  if (text == "bonferroni") return PAdjust::bonferroni;
  if (text == "holm") return PAdjust::holm;
  return std::nullopt;
}

std::vector<double> p_adjust(const std::vector<double>& p, PAdjust method) {
  for (double v : p) require(v >= 0.0 && v <= 1.0, "p_adjust: p-values must lie in [0, 1]");
  const double m = static_cast<double>(p.size());
  std::vector<double> out(p.size());
  switch (method) {
    case PAdjust::none:
      return p;
    case PAdjust::bonferroni:
      for (std::size_t i = 0; i < p.size(); ++i) out[i] = std::min(1.0, m * p[i]);
      return out;
    case PAdjust::holm: {
      std::vector<std::size_t> order(p.size());
      std::iota(order.begin(), order.end(), std::size_t{0});
      std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return p[a] < p[b]; });
      double running = 0.0;
      for (std::size_t rank = 0; rank < order.size(); ++rank) {
        running = std::max(running, std::min(1.0, (m - static_cast<double>(rank)) * p[order[rank]]));
        out[order[rank]] = running;
      }
      return out;
    }
  }
  return out;
}

}  // namespace imualign::stats
