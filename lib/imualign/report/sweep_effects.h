#pragma once
// What a sweep answers, per swept parameter and per model x axis x component: the unit medians (one value per
// phantom study, see sweep_results.h) summarised per level, a test of the parameter's effect and its size.
//   grid / random choice: Kruskal-Wallis across the levels, pooled over the other parameters (the effects table),
//                         and stratified by the other grid parameters' level combinations (H summed within strata,
//                         stratified_kruskal_wallis.h) where every stratum holds 2 or more units per level;
//                         effect size epsilon^2 = H / (N - 1).
//   random numeric:       Spearman rho between the drawn value and the unit medians; effect size |rho|.
// p-values are Holm-adjusted across the parameters of one model x axis x component. Effects are ranked by the
// share of rank variance the parameter explains: epsilon^2 for Kruskal-Wallis, rho^2 for Spearman (both are
// squared rank correlations, so the two kinds rank on one scale).
#include <cstddef>
#include <string>
#include <vector>

#include "imualign/report/descriptives.h"
#include "imualign/report/sweep_results.h"

namespace imualign::report {

/// Unit medians of one group: a level of a grid/choice parameter, or a half of the draws of a numeric one.
struct SweepGroupSummary {
  std::string label;   ///< level as in sweep.csv, or "lower half" / "upper half"
  double value = 0.0;  ///< numeric level (NaN for names); for halves, the median drawn value
  Summary summary;     ///< of the unit medians (degrees)
};

struct SweepEffect {
  std::size_t parameter = 0;  ///< index into SweepResults::parameters
  std::size_t series = 0;     ///< index into SweepResults::series
  std::string key;            ///< parameter key
  SweepParameterKind kind = SweepParameterKind::grid;
  std::string model, axis;
  Component component = Component::total;
  int levels = 0;           ///< levels present (random numeric: distinct drawn values)
  std::size_t n_units = 0;  ///< units with a value of this series
  bool computed = false;
  std::string method;      ///< test and branch, or why it was not computed
  double statistic = 0.0;  ///< H (Kruskal-Wallis) or rho (Spearman); NaN when not computed
  double df = 0.0;         ///< k - 1 (Kruskal-Wallis), NaN for Spearman
  double p = 0.0, p_adjusted = 0.0;
  double effect = 0.0;                         ///< epsilon^2 or |rho|
  std::string effect_measure;                  ///< "epsilon_squared" | "abs_rho"
  double strength = 0.0;                       ///< ranking key: epsilon^2 or rho^2 (0 when not computed)
  std::vector<SweepGroupSummary> groups;       ///< per level (or the two halves of the draws)
  double median_low = 0.0, median_high = 0.0;  ///< smallest and largest group median (degrees)
  std::string group_low, group_high;           ///< their labels

  // Stratified Kruskal-Wallis (grid and choice parameters; see the header comment).
  bool stratified_computed = false;
  std::string stratified_method;
  double stratified_h = 0.0, stratified_df = 0.0, stratified_p = 0.0, stratified_p_adjusted = 0.0;
  double stratified_epsilon_squared = 0.0;
  int strata_used = 0, strata_skipped = 0;
};

/// One effect per parameter x series, parameters in plan order within each series (series order of
/// SweepResults::series); p_adjusted filled (Holm within each series; NaN when not computed).
std::vector<SweepEffect> sweep_effects(const SweepResults& results);

/// Indices of the effects, strongest first (computed effects by strength, then the rest; ties in plan order).
std::vector<std::size_t> rank_effects(const std::vector<SweepEffect>& effects);

/// Header line of sweep-effects.csv (no line end).
extern const char* const kSweepEffectsCsvHeader;
/// sweep-effects.csv: one row per effect, in rank order.
std::string sweep_effects_csv(const std::vector<SweepEffect>& effects);

/// A p-value as the sweep report prints it: "0.123", "4.6e-05" below 0.001 (a sweep's p-values span many orders
/// of magnitude, and their order is what a reader compares), "n/a" for NaN.
std::string format_sweep_p(double p);

/// The unit medians of a series for the units whose value is finite, with each unit's index into results.units.
struct SeriesValues {
  std::vector<double> values;
  std::vector<std::size_t> units;
};
SeriesValues series_values(const SweepResults& results, std::size_t series);

}  // namespace imualign::report
