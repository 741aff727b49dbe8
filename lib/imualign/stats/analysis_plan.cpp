#include "imualign/stats/analysis_plan.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <map>
#include <set>

#include "imualign/core/error.h"
#include "imualign/stats/brown_forsythe.h"
#include "imualign/stats/dunn.h"
#include "imualign/stats/kruskal_wallis.h"
#include "imualign/stats/shapiro_wilk.h"
#include "imualign/core/numeric_constants.h"

namespace imualign::stats {
namespace {

const std::vector<std::string> kModels = {"hinge_norm", "hinge_rotation", "two_axes", "two_axes_pca", "knee_2dof"};
const std::vector<std::string> kAxes = {"femur_flexion", "tibia_rotation"};
const std::vector<std::string> kComponents = {"total", "transverse", "frontal", "sagittal"};
const std::vector<std::string> kFactors = {"plane", "excitation", "rom_deg"};

bool contains(const std::vector<std::string>& v, const std::string& s) {
  return std::find(v.begin(), v.end(), s) != v.end();
}

std::string factor_level(const WindowsRow& row, const std::string& factor) {
  if (factor == "plane") return row.plane;
  if (factor == "excitation") return row.excitation;
  return fmt::format("{:g}", row.rom_deg);
}

// Known levels first in protocol order, then others by first appearance; rom_deg numerically.
void order_levels(std::vector<std::string>& levels, const std::string& factor) {
  if (factor == "rom_deg") {
    std::stable_sort(levels.begin(), levels.end(),
                     [](const std::string& a, const std::string& b) { return std::stod(a) < std::stod(b); });
    return;
  }
  const std::vector<std::string> known = factor == "plane" ? std::vector<std::string>{"vertical", "horizontal", "mixed"}
                                                           : std::vector<std::string>{"slow", "fast", "mixed"};
  auto rank = [&](const std::string& s) {
    const auto it = std::find(known.begin(), known.end(), s);
    return static_cast<int>(it - known.begin());
  };
  std::stable_sort(levels.begin(), levels.end(),
                   [&](const std::string& a, const std::string& b) { return rank(a) < rank(b); });
}

StatRow blank_row(const std::string& test) {
  StatRow r;
  r.test = test;
  r.statistic = r.df = r.df2 = r.p = r.p_adjusted = r.effect = kNaN;
  return r;
}

void mark_not_computed(StatRow& r, const std::string& reason) {
  r.computed = false;
  r.statistic = r.df = r.df2 = r.p = r.p_adjusted = r.effect = kNaN;
  r.significant = false;
  r.method = "not computed: " + reason;
}

void set_significance(StatRow& r, double alpha) {
  const double p = std::isfinite(r.p_adjusted) ? r.p_adjusted : r.p;
  r.significant = r.computed && std::isfinite(p) && p < alpha;
}

// Runs `fill` on `row`; an InputError from the data (too few values, ties) becomes a not-computed row.
void guarded(StatRow& row, const std::function<void(StatRow&)>& fill) {
  try {
    fill(row);
  } catch (const InputError& e) {
    mark_not_computed(row, e.message());
  }
}

struct Group {
  std::string model, axis, component, factor, level;
  std::vector<double> values;
};

class Selection {
 public:
  Selection(const WindowsTable& table, AnalysisResults& results) : table_(table) {
    for (const WindowsRow& row : table.rows) {
      if (!contains(results.models_present, row.model)) results.models_present.push_back(row.model);
      if (!row.converged) ++results.rows_unconverged;
      for (const std::string& c : kComponents)
        if (component_applies(row.axis, c) && !std::isfinite(absolute_error(row, c))) ++results.values_missing;
    }
    results.rows_total = static_cast<int>(table.rows.size());
  }

  std::vector<double> values(const std::string& model, const std::string& axis, const std::string& component,
                             const std::string& factor = "", const std::string& level = "") const {
    std::vector<double> out;
    if (!component_applies(axis, component)) return out;
    for (const WindowsRow& row : table_.rows) {
      if (row.model != model || row.axis != axis) continue;
      if (!factor.empty() && factor_level(row, factor) != level) continue;
      const double v = absolute_error(row, component);
      if (std::isfinite(v)) out.push_back(v);
    }
    return out;
  }

  std::vector<std::string> axes_of(const std::string& model) const {
    std::vector<std::string> out;
    for (const std::string& axis : kAxes)
      for (const WindowsRow& row : table_.rows)
        if (row.model == model && row.axis == axis) {
          out.push_back(axis);
          break;
        }
    return out;
  }

  std::vector<std::string> levels(const std::string& model, const std::string& axis, const std::string& factor) const {
    std::vector<std::string> out;
    for (const WindowsRow& row : table_.rows)
      if (row.model == model && row.axis == axis && !contains(out, factor_level(row, factor)))
        out.push_back(factor_level(row, factor));
    order_levels(out, factor);
    return out;
  }

 private:
  const WindowsTable& table_;
};

std::string group_key(const Group& g) {
  return g.model + "|" + g.axis + "|" + g.component + "|" + g.factor + "|" + g.level;
}

}  // namespace

bool component_applies(const std::string& axis, const std::string& component) {
  if (component == "total" || component == "frontal") return axis == "femur_flexion" || axis == "tibia_rotation";
  if (component == "transverse") return axis == "femur_flexion";
  if (component == "sagittal") return axis == "tibia_rotation";
  return false;
}

double absolute_error(const WindowsRow& row, const std::string& component) {
  if (!component_applies(row.axis, component)) return kNaN;
  if (component == "total") return std::abs(row.err_deg);
  if (component == "transverse") return std::abs(row.err_transverse_deg);
  if (component == "frontal") return std::abs(row.err_frontal_deg);
  return std::abs(row.err_sagittal_deg);
}

void AnalysisPlan::validate() const {
  require(alpha > 0.0 && alpha < 1.0, "analysis plan: alpha must be in (0, 1)");
  mann_whitney.validate();
  auto check_selector = [](const GroupSelector& s, const std::string& where) {
    require(s.model == "each" || contains(kModels, s.model),
            fmt::format("analysis plan: {}: unknown model '{}' (expected each or one of {})", where, s.model,
                        fmt::join(kModels, ", ")));
    require(contains(kAxes, s.axis), fmt::format("analysis plan: {}: unknown axis '{}'", where, s.axis));
    require(contains(kComponents, s.component),
            fmt::format("analysis plan: {}: unknown component '{}'", where, s.component));
    require(component_applies(s.axis, s.component),
            fmt::format("analysis plan: {}: component '{}' does not exist for axis '{}'", where, s.component, s.axis));
  };
  for (const MannWhitneyComparison& c : comparisons) {
    check_selector(c.a, c.name + ".a");
    check_selector(c.b, c.name + ".b");
    require((c.a.model == "each") == (c.b.model == "each"),
            "analysis plan: " + c.name + ": model 'each' must be used on both sides or neither");
  }
  for (const std::string& f : factors)
    require(contains(kFactors, f), fmt::format("analysis plan: unknown factor '{}' (expected plane, excitation or "
                                               "rom_deg)",
                                               f));
  for (const std::string& m : kruskal_models)
    require(contains(kModels, m), fmt::format("analysis plan: kruskal_wallis: unknown model '{}'", m));
  for (const std::string& c : components)
    require(contains(kComponents, c), fmt::format("analysis plan: unknown component '{}'", c));
}

AnalysisPlan paper_analysis_plan() {
  AnalysisPlan plan;
  plan.comparisons = {
      {"hinge_norm_vs_hinge_rotation",
       {"hinge_norm", "femur_flexion", "total"},
       {"hinge_rotation", "femur_flexion", "total"}},
      {"femur_frontal_vs_transverse", {"each", "femur_flexion", "frontal"}, {"each", "femur_flexion", "transverse"}},
      {"two_axes_femur_vs_tibia", {"two_axes", "femur_flexion", "total"}, {"two_axes", "tibia_rotation", "total"}},
      {"two_axes_tibia_frontal_vs_sagittal",
       {"two_axes", "tibia_rotation", "frontal"},
       {"two_axes", "tibia_rotation", "sagittal"}},
  };
  plan.factors = kFactors;
  return plan;
}

AnalysisResults run_analysis_plan(const WindowsTable& table, const AnalysisPlan& plan) {
  plan.validate();
  AnalysisResults results;
  results.alpha = plan.alpha;
  const Selection select(table, results);
  auto present = [&](const std::string& model) { return contains(results.models_present, model); };
  auto note_skipped = [&](const std::string& model) {
    if (model != "each" && !present(model) && !contains(results.models_skipped, model))
      results.models_skipped.push_back(model);
  };

  std::vector<Group> normality_groups;
  std::set<std::string> normality_keys;
  auto want_normality = [&](const Group& g) {
    if (normality_keys.insert(group_key(g)).second) normality_groups.push_back(g);
  };

  // Mann-Whitney.
  std::vector<StatRow> mw_rows;
  for (const MannWhitneyComparison& c : plan.comparisons) {
    note_skipped(c.a.model);
    note_skipped(c.b.model);
    std::vector<std::pair<GroupSelector, GroupSelector>> expanded;
    if (c.a.model == "each") {
      for (const std::string& m : results.models_present) {
        GroupSelector a = c.a, b = c.b;
        a.model = b.model = m;
        if (!select.axes_of(m).empty() && contains(select.axes_of(m), a.axis) && contains(select.axes_of(m), b.axis))
          expanded.emplace_back(a, b);
      }
    } else if (present(c.a.model) && present(c.b.model)) {
      expanded.emplace_back(c.a, c.b);
    }
    for (const auto& [a, b] : expanded) {
      Group ga{a.model, a.axis, a.component, "", "", select.values(a.model, a.axis, a.component)};
      Group gb{b.model, b.axis, b.component, "", "", select.values(b.model, b.axis, b.component)};
      if (ga.values.empty() && gb.values.empty()) continue;  // e.g. a model without this axis
      StatRow row = blank_row("mann_whitney");
      const int differing = (a.model != b.model) + (a.axis != b.axis) + (a.component != b.component);
      row.model = a.model == b.model ? a.model : "";
      row.axis = a.axis == b.axis ? a.axis : "";
      row.component = a.component == b.component ? a.component : "";
      if (differing == 1) {
        row.factor = a.model != b.model ? "model" : (a.axis != b.axis ? "axis" : "component");
        row.group_a = a.model != b.model ? a.model : (a.axis != b.axis ? a.axis : a.component);
        row.group_b = a.model != b.model ? b.model : (a.axis != b.axis ? b.axis : b.component);
      } else {
        row.factor = "group";
        row.group_a = a.model + "/" + a.axis + "/" + a.component;
        row.group_b = b.model + "/" + b.axis + "/" + b.component;
      }
      row.n_a = static_cast<int>(ga.values.size());
      row.n_b = static_cast<int>(gb.values.size());
      guarded(row, [&](StatRow& r) {
        const MannWhitneyResult res = mann_whitney(ga.values, gb.values, plan.mann_whitney);
        r.statistic = res.u;
        r.p = res.p_value;
        r.effect = res.effect_r;
        r.method =
            fmt::format("{}; z = {:.6g}; Hodges-Lehmann shift {:.6g} deg, {:g}% CI [{:.6g}, {:.6g}]", res.method, res.z,
                        res.hodges_lehmann, 100 * plan.mann_whitney.confidence_level, res.ci_low, res.ci_high);
      });
      mw_rows.push_back(row);
      want_normality(ga);
      want_normality(gb);
    }
  }
  if (plan.mann_whitney_adjust != PAdjust::none) {
    std::vector<double> p;
    for (const StatRow& r : mw_rows)
      if (r.computed) p.push_back(r.p);
    const std::vector<double> adjusted = p_adjust(p, plan.mann_whitney_adjust);
    std::size_t i = 0;
    for (StatRow& r : mw_rows)
      if (r.computed) {
        r.p_adjusted = adjusted[i++];
        r.method += "; " + to_string(plan.mann_whitney_adjust) + "-adjusted over the Mann-Whitney family";
      }
  }

  // Kruskal-Wallis per model x axis x component x factor, with post hoc tests.
  std::vector<StatRow> kw_rows;
  for (const std::string& m : plan.kruskal_models) note_skipped(m);
  for (const std::string& model : results.models_present) {
    if (!plan.kruskal_models.empty() && !contains(plan.kruskal_models, model)) continue;
    for (const std::string& axis : select.axes_of(model)) {
      for (const std::string& component : plan.components) {
        if (!component_applies(axis, component)) continue;
        for (const std::string& factor : plan.factors) {
          std::vector<std::string> levels;
          std::vector<std::vector<double>> groups;
          for (const std::string& level : select.levels(model, axis, factor)) {
            std::vector<double> v = select.values(model, axis, component, factor, level);
            if (v.empty()) continue;
            levels.push_back(level);
            groups.push_back(v);
            want_normality({model, axis, component, factor, level, v});
          }
          StatRow kw = blank_row("kruskal_wallis");
          kw.model = model;
          kw.axis = axis;
          kw.component = component;
          kw.factor = factor;
          for (const auto& g : groups) kw.n_a += static_cast<int>(g.size());
          std::string sizes;
          for (std::size_t i = 0; i < levels.size(); ++i)
            sizes += fmt::format("{}{}={}", i ? " " : "", levels[i], groups[i].size());
          guarded(kw, [&](StatRow& r) {
            if (groups.size() < 2) throw InputError(fmt::format("factor has {} level(s) in the data", groups.size()));
            const KruskalWallisResult res = kruskal_wallis(groups);
            r.statistic = res.h;
            r.df = res.df;
            r.p = res.p_value;
            r.effect = res.epsilon_squared;
            r.method = fmt::format("{}; effect epsilon^2; levels {}", res.method, sizes);
          });
          set_significance(kw, plan.alpha);
          kw_rows.push_back(kw);
          if (!kw.computed || (plan.post_hoc_only_if_significant && !kw.significant)) continue;

          auto post_row = [&](const std::string& test) {
            StatRow r = blank_row(test);
            r.model = model;
            r.axis = axis;
            r.component = component;
            r.factor = factor;
            return r;
          };
          if (plan.post_hoc_dunn) {
            StatRow failed = post_row("dunn_holm");
            std::vector<StatRow> dunn_rows;
            guarded(failed, [&](StatRow&) {
              const DunnResult res = dunn_test(groups);
              for (const char* adjust : {"holm", "bonferroni"}) {
                for (const DunnComparison& c : res.comparisons) {
                  StatRow r = post_row(std::string("dunn_") + adjust);
                  r.group_a = levels[c.group_a];
                  r.group_b = levels[c.group_b];
                  r.n_a = c.n_a;
                  r.n_b = c.n_b;
                  r.statistic = c.z;
                  r.p = c.p_value;
                  r.p_adjusted = std::string(adjust) == "holm" ? c.p_holm : c.p_bonferroni;
                  r.effect = std::abs(c.z) / std::sqrt(static_cast<double>(c.n_a + c.n_b));
                  r.method = fmt::format(
                      "Dunn z (tie-corrected, pooled ranks), mean rank difference {:.6g}, "
                      "{}-adjusted over {} pairs",
                      c.mean_rank_difference, adjust, res.comparisons.size());
                  dunn_rows.push_back(r);
                }
              }
            });
            if (!failed.computed) dunn_rows = {failed};
            kw_rows.insert(kw_rows.end(), dunn_rows.begin(), dunn_rows.end());
          }
          auto f_row = [&](const std::string& test, FTestResult (*fn)(const std::vector<std::vector<double>>&)) {
            StatRow r = post_row(test);
            r.n_a = kw.n_a;
            guarded(r, [&](StatRow& out) {
              const FTestResult res = fn(groups);
              out.statistic = res.f;
              out.df = res.df1;
              out.df2 = res.df2;
              out.p = res.p_value;
              out.method = fmt::format("{}; levels {}", res.method, sizes);
            });
            kw_rows.push_back(r);
          };
          if (plan.post_hoc_brown_forsythe_means) f_row("brown_forsythe_means", brown_forsythe_means);
          if (plan.post_hoc_brown_forsythe_variances) f_row("brown_forsythe_variances", brown_forsythe_variances);
        }
      }
    }
  }

  // Shapiro-Wilk for every compared group, first in the output.
  if (plan.shapiro_wilk) {
    for (const Group& g : normality_groups) {
      StatRow r = blank_row("shapiro_wilk");
      r.model = g.model;
      r.axis = g.axis;
      r.component = g.component;
      r.factor = g.factor;
      r.group_a = g.level;
      r.n_a = static_cast<int>(g.values.size());
      guarded(r, [&](StatRow& out) {
        const ShapiroWilkResult res = shapiro_wilk(g.values);
        out.statistic = res.w;
        out.p = res.p_value;
        out.method = res.method;
      });
      set_significance(r, plan.alpha);
      results.tests.push_back(r);
    }
  }
  for (StatRow& r : mw_rows) set_significance(r, plan.alpha);
  for (StatRow& r : kw_rows) set_significance(r, plan.alpha);
  results.tests.insert(results.tests.end(), mw_rows.begin(), mw_rows.end());
  results.tests.insert(results.tests.end(), kw_rows.begin(), kw_rows.end());

  // Descriptives per model x axis x component, overall and per factor level.
  for (const std::string& model : results.models_present) {
    for (const std::string& axis : select.axes_of(model)) {
      for (const std::string& component : plan.components) {
        if (!component_applies(axis, component)) continue;
        const std::vector<double> all = select.values(model, axis, component);
        if (all.empty()) continue;
        results.descriptives.push_back({model, axis, component, "all", "all", describe(all)});
        for (const std::string& factor : plan.factors)
          for (const std::string& level : select.levels(model, axis, factor)) {
            const std::vector<double> v = select.values(model, axis, component, factor, level);
            if (!v.empty()) results.descriptives.push_back({model, axis, component, factor, level, describe(v)});
          }
      }
    }
  }
  return results;
}

}  // namespace imualign::stats
