#include "imualign/report/descriptives.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>
#include <optional>

#include "imualign/core/study.h"
#include "imualign/core/numeric_constants.h"

namespace imualign::report {
namespace {

// R's default quantile (type 7): linear interpolation between order statistics at (n - 1) p.
double quantile_type7(const std::vector<double>& sorted, double p) {
  const double h = (static_cast<double>(sorted.size()) - 1.0) * p;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

int rank_in(const std::vector<std::string>& order, const std::string& s) {
  const auto it = std::find(order.begin(), order.end(), s);
  return it == order.end() ? static_cast<int>(order.size()) : static_cast<int>(it - order.begin());
}

}  // namespace

Summary summarize(std::vector<double> values) {
  Summary s;
  s.n = values.size();
  if (values.empty()) {
    s.mean = s.sd = s.median = s.q1 = s.q3 = s.min = s.max = kNaN;
    return s;
  }
  std::sort(values.begin(), values.end());
  const double n = static_cast<double>(values.size());
  s.mean = std::accumulate(values.begin(), values.end(), 0.0) / n;
  double ss = 0;
  for (double v : values) ss += (v - s.mean) * (v - s.mean);
  s.sd = values.size() > 1 ? std::sqrt(ss / (n - 1.0)) : kNaN;
  s.median = quantile_type7(values, 0.5);
  s.q1 = quantile_type7(values, 0.25);
  s.q3 = quantile_type7(values, 0.75);
  s.min = values.front();
  s.max = values.back();
  return s;
}

std::vector<double> signed_errors(const std::vector<WindowRow>& windows, const GroupKey& key) {
  std::vector<double> out;
  for (const WindowRow& w : windows) {
    if (w.model != key.model || w.axis != key.axis) continue;
    if (!key.factor.empty() && w.level(key.factor) != key.level) continue;
    if (const auto e = w.error(key.component); e && std::isfinite(*e)) out.push_back(*e);
  }
  return out;
}

std::vector<double> absolute_errors(const std::vector<WindowRow>& windows, const GroupKey& key) {
  std::vector<double> out = signed_errors(windows, key);
  for (double& v : out) v = std::abs(v);
  return out;
}

std::vector<std::pair<std::string, std::string>> model_axes(const std::vector<WindowRow>& windows) {
  static const std::vector<std::string> kModels{"hinge_norm", "hinge_rotation", "two_axes", "two_axes_pca",
                                                "knee_2dof"};
  static const std::vector<std::string> kAxes{"femur_flexion", "tibia_rotation"};
  std::vector<std::pair<std::string, std::string>> out;
  for (const WindowRow& w : windows)
    if (std::find(out.begin(), out.end(), std::make_pair(w.model, w.axis)) == out.end())
      out.emplace_back(w.model, w.axis);
  std::stable_sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    const int ma = rank_in(kModels, a.first), mb = rank_in(kModels, b.first);
    if (ma != mb) return ma < mb;
    return rank_in(kAxes, a.second) < rank_in(kAxes, b.second);
  });
  return out;
}

std::vector<Component> plane_components(const std::string& axis) {
  if (axis == "tibia_rotation") return {Component::sagittal, Component::frontal};
  return {Component::transverse, Component::frontal};
}

std::vector<std::string> factor_levels(const std::vector<WindowRow>& windows, const std::string& factor) {
  std::vector<std::string> levels;
  for (const WindowRow& w : windows)
    if (std::find(levels.begin(), levels.end(), w.level(factor)) == levels.end()) levels.push_back(w.level(factor));
  if (factor == "rom_deg") {
    std::sort(levels.begin(), levels.end(), [](const std::string& a, const std::string& b) {
      const double va = std::atof(a.c_str()), vb = std::atof(b.c_str());
      return va != vb ? va < vb : a < b;
    });
  } else {
    const std::vector<std::string> order = factor == "plane"
                                               ? std::vector<std::string>{"vertical", "horizontal", "mixed"}
                                               : std::vector<std::string>{"slow", "fast", "mixed"};
    std::sort(levels.begin(), levels.end(), [&](const std::string& a, const std::string& b) {
      const int ra = rank_in(order, a), rb = rank_in(order, b);
      return ra != rb ? ra < rb : a < b;
    });
  }
  return levels;
}

const std::vector<std::string>& protocol_factors() {
  static const std::vector<std::string> kFactors{"plane", "excitation", "rom_deg"};
  return kFactors;
}

std::string model_label(const std::string& model) {
  static const std::map<std::string, std::string> kLabels{{"hinge_norm", "hinge, Eq. (2)"},
                                                          {"hinge_rotation", "hinge, Eq. (3)"},
                                                          {"two_axes", "two axes (Norden, iterative)"},
                                                          {"two_axes_pca", "two axes (batch PCA)"},
                                                          {"knee_2dof", "knee 2-DoF (beyond the paper)"}};
  const auto it = kLabels.find(model);
  return it == kLabels.end() ? model : it->second;
}

bool is_paper_model_name(const std::string& model) {
  const std::optional<ModelKind> kind = parse_model(model);
  return !kind || is_paper_model(*kind);
}

std::string axis_label(const std::string& axis) {
  if (axis == "femur_flexion") return "femur flexion axis";
  if (axis == "tibia_rotation") return "tibia rotation axis";
  return axis;
}

std::string factor_label(const std::string& factor) {
  if (factor == "plane") return "movement plane";
  if (factor == "excitation") return "movement excitation";
  if (factor == "rom_deg") return "range of motion";
  return factor;
}

std::string level_label(const std::string& factor, const std::string& level) {
  return factor == "rom_deg" ? "RoM " + level + "°" : level;
}

}  // namespace imualign::report
