#include "imualign/report/sweep_effects.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "imualign/core/error.h"
#include "imualign/io/tables/csv.h"
#include "imualign/stats/kruskal_wallis.h"
#include "imualign/stats/p_adjust.h"
#include "imualign/stats/spearman.h"
#include "imualign/stats/stratified_kruskal_wallis.h"
#include "imualign/core/numeric_constants.h"

namespace imualign::report {
namespace {

std::string csv_number(double v) {
  if (!std::isfinite(v)) return "";
  return fmt::format("{}", v);  // shortest text that reads back to the same double
}

void set_low_high(SweepEffect& e) {
  e.median_low = e.median_high = kNaN;
  for (const SweepGroupSummary& g : e.groups) {
    if (g.summary.n == 0) continue;
    if (!std::isfinite(e.median_low) || g.summary.median < e.median_low) {
      e.median_low = g.summary.median;
      e.group_low = g.label;
    }
    if (!std::isfinite(e.median_high) || g.summary.median > e.median_high) {
      e.median_high = g.summary.median;
      e.group_high = g.label;
    }
  }
}

void not_computed(SweepEffect& e, const std::string& why) {
  e.computed = false;
  e.method = why;
  e.statistic = e.df = e.p = e.p_adjusted = e.effect = kNaN;
  e.strength = 0.0;
}

void level_effect(const SweepResults& r, const SeriesValues& sv, SweepEffect& e) {
  const SweepParameter& param = r.parameters[e.parameter];
  std::vector<std::vector<double>> by_level(param.levels.size());
  for (std::size_t i = 0; i < sv.values.size(); ++i) {
    const auto level = r.cells[r.units[sv.units[i]].cell][e.parameter].level;
    by_level[static_cast<std::size_t>(level)].push_back(sv.values[i]);
  }
  std::vector<std::vector<double>> groups;
  for (std::size_t l = 0; l < param.levels.size(); ++l) {
    e.groups.push_back({param.levels[l], param.level_values[l], summarize(by_level[l])});
    if (!by_level[l].empty()) groups.push_back(by_level[l]);
  }
  e.levels = static_cast<int>(groups.size());
  e.effect_measure = "epsilon_squared";
  set_low_high(e);
  try {
    const stats::KruskalWallisResult kw = stats::kruskal_wallis(groups);
    e.computed = true;
    e.statistic = kw.h;
    e.df = kw.df;
    e.p = kw.p_value;
    e.effect = kw.epsilon_squared;
    e.strength = kw.epsilon_squared;
    e.method = kw.method + ", pooled over the other parameters";
  } catch (const InputError& err) {
    not_computed(e, err.what());
  }

  // Strata: combinations of the levels of the other grid parameters.
  std::vector<std::size_t> others;
  for (std::size_t q = 0; q < r.parameters.size(); ++q)
    if (q != e.parameter && r.parameters[q].kind == SweepParameterKind::grid) others.push_back(q);
  std::map<std::vector<int>, std::vector<std::vector<double>>> strata;
  for (std::size_t i = 0; i < sv.values.size(); ++i) {
    const auto& cell = r.cells[r.units[sv.units[i]].cell];
    std::vector<int> key;
    for (std::size_t q : others) key.push_back(cell[q].level);
    auto& s = strata[key];
    if (s.empty()) s.resize(param.levels.size());
    s[static_cast<std::size_t>(cell[e.parameter].level)].push_back(sv.values[i]);
  }
  std::vector<std::vector<std::vector<double>>> list;
  for (auto& [key, s] : strata) {
    std::vector<std::vector<double>> present;
    for (auto& g : s)
      if (!g.empty()) present.push_back(std::move(g));
    list.push_back(std::move(present));
  }
  e.stratified_h = e.stratified_df = e.stratified_p = e.stratified_p_adjusted = e.stratified_epsilon_squared = kNaN;
  if (others.empty()) {
    e.stratified_method = "no other grid parameter: the pooled test is the stratified one";
    return;
  }
  try {
    const stats::StratifiedKruskalWallisResult s = stats::stratified_kruskal_wallis(list);
    e.stratified_computed = true;
    e.stratified_h = s.h;
    e.stratified_df = s.df;
    e.stratified_p = s.p_value;
    e.stratified_epsilon_squared = s.epsilon_squared;
    e.strata_used = s.strata_used;
    e.strata_skipped = s.strata_skipped;
    e.stratified_method = s.method;
  } catch (const InputError& err) {
    e.strata_skipped = static_cast<int>(list.size());
    e.stratified_method = err.what();
  }
}

void numeric_effect(const SweepResults& r, const SeriesValues& sv, SweepEffect& e) {
  std::vector<double> x, y;
  for (std::size_t i = 0; i < sv.values.size(); ++i) {
    x.push_back(r.cells[r.units[sv.units[i]].cell][e.parameter].value);
    y.push_back(sv.values[i]);
  }
  std::vector<double> distinct = x;
  std::sort(distinct.begin(), distinct.end());
  e.levels = static_cast<int>(std::unique(distinct.begin(), distinct.end()) - distinct.begin());
  e.effect_measure = "abs_rho";
  // Halves of the draws (sorted by drawn value; the lower half has floor(n / 2) units).
  std::vector<std::size_t> order(x.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  std::vector<double> low, high, low_x, high_x;
  for (std::size_t k = 0; k < order.size(); ++k) {
    (k < order.size() / 2 ? low : high).push_back(y[order[k]]);
    (k < order.size() / 2 ? low_x : high_x).push_back(x[order[k]]);
  }
  e.groups.push_back({"lower half", summarize(low_x).median, summarize(low)});
  e.groups.push_back({"upper half", summarize(high_x).median, summarize(high)});
  set_low_high(e);
  e.stratified_h = e.stratified_df = e.stratified_p = e.stratified_p_adjusted = e.stratified_epsilon_squared = kNaN;
  e.stratified_method = "not applicable: Spearman rho over all units";
  try {
    const stats::SpearmanResult s = stats::spearman(x, y);
    e.computed = true;
    e.statistic = s.rho;
    e.df = kNaN;
    e.p = s.p_value;
    e.effect = std::abs(s.rho);
    e.strength = s.rho * s.rho;
    e.method = s.method;
  } catch (const InputError& err) {
    not_computed(e, err.what());
  }
}

}  // namespace

std::string format_sweep_p(double p) {
  if (!std::isfinite(p)) return "n/a";
  if (p < 0.001) return fmt::format("{:.1e}", p);
  return fmt::format("{:.3f}", p);
}

SeriesValues series_values(const SweepResults& results, std::size_t series) {
  SeriesValues sv;
  for (std::size_t u = 0; u < results.units.size(); ++u) {
    const double v = results.units[u].median_abs_deg[series];
    if (std::isfinite(v)) {
      sv.values.push_back(v);
      sv.units.push_back(u);
    }
  }
  return sv;
}

std::vector<SweepEffect> sweep_effects(const SweepResults& r) {
  std::vector<SweepEffect> out;
  for (std::size_t s = 0; s < r.series.size(); ++s) {
    const SeriesValues sv = series_values(r, s);
    const std::size_t first = out.size();
    for (std::size_t p = 0; p < r.parameters.size(); ++p) {
      SweepEffect e;
      e.parameter = p;
      e.series = s;
      e.key = r.parameters[p].key;
      e.kind = r.parameters[p].kind;
      e.model = r.series[s].model;
      e.axis = r.series[s].axis;
      e.component = r.series[s].component;
      e.n_units = sv.values.size();
      if (e.kind == SweepParameterKind::random_numeric)
        numeric_effect(r, sv, e);
      else
        level_effect(r, sv, e);
      out.push_back(std::move(e));
    }
    // Holm across the parameters of this series (computed tests only), pooled and stratified separately.
    std::vector<double> p, ps;
    std::vector<std::size_t> idx, idx_s;
    for (std::size_t i = first; i < out.size(); ++i) {
      if (out[i].computed) {
        p.push_back(out[i].p);
        idx.push_back(i);
      }
      if (out[i].stratified_computed) {
        ps.push_back(out[i].stratified_p);
        idx_s.push_back(i);
      }
    }
    const std::vector<double> holm = stats::p_adjust(p, stats::PAdjust::holm);
    for (std::size_t k = 0; k < idx.size(); ++k) out[idx[k]].p_adjusted = holm[k];
    const std::vector<double> holm_s = stats::p_adjust(ps, stats::PAdjust::holm);
    for (std::size_t k = 0; k < idx_s.size(); ++k) out[idx_s[k]].stratified_p_adjusted = holm_s[k];
  }
  return out;
}

std::vector<std::size_t> rank_effects(const std::vector<SweepEffect>& effects) {
  std::vector<std::size_t> order(effects.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    if (effects[a].computed != effects[b].computed) return effects[a].computed;
    return effects[a].strength > effects[b].strength;
  });
  return order;
}

const char* const kSweepEffectsCsvHeader =
    "parameter,kind,model,axis,component,levels,n_units,statistic,p,p_adjusted,effect,effect_measure,median_low,"
    "median_high";

std::string sweep_effects_csv(const std::vector<SweepEffect>& effects) {
  std::string out = std::string(kSweepEffectsCsvHeader) + "\n";
  for (std::size_t i : rank_effects(effects)) {
    const SweepEffect& e = effects[i];
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", csv_field(e.key), to_string(e.kind),
                       csv_field(e.model), csv_field(e.axis), to_string(e.component), e.levels, e.n_units,
                       csv_number(e.statistic), csv_number(e.p), csv_number(e.p_adjusted), csv_number(e.effect),
                       e.effect_measure, csv_number(e.median_low), csv_number(e.median_high));
  }
  return out;
}

}  // namespace imualign::report
