#pragma once
// The statistical analysis of Weygers et al. (2021, Section 2.7) as data (AnalysisPlan) and its runner over the
// per-window error table. All tests are on ABSOLUTE errors of one component: total (err_deg), transverse, frontal,
// sagittal. Rows whose model did not converge are included (the paper excludes none) and counted.
#include <string>
#include <vector>

#include "imualign/stats/descriptives.h"
#include "imualign/stats/mann_whitney.h"
#include "imualign/stats/p_adjust.h"
#include "imualign/stats/stat_row.h"
#include "imualign/stats/windows_table.h"

namespace imualign::stats {

/// Selects one group of absolute errors: all windows of one model, axis and component.
struct GroupSelector {
  std::string model;      ///< a model name, or "each": the comparison is repeated for every model in the table
  std::string axis;       ///< femur_flexion | tibia_rotation
  std::string component;  ///< total | transverse | frontal | sagittal
};

/// One Mann-Whitney comparison a vs b. With model "each" on both sides, one test per model present.
struct MannWhitneyComparison {
  std::string name;  ///< for messages and docs
  GroupSelector a;
  GroupSelector b;
};

struct AnalysisPlan {
  double alpha = 0.05;                             ///< significance level, paper: p < 0.05
  bool shapiro_wilk = true;                        ///< Shapiro-Wilk for every group that a test below compares
  MannWhitneyOptions mann_whitney;                 ///< R's wilcox.test defaults
  PAdjust mann_whitney_adjust = PAdjust::none;     ///< across all Mann-Whitney rows; paper: none
  std::vector<MannWhitneyComparison> comparisons;  ///< paper: see paper_analysis_plan()
  std::vector<std::string> factors;                ///< Kruskal-Wallis factors: plane, excitation, rom_deg
  std::vector<std::string> kruskal_models;         ///< models to test per factor; empty = every model present
  std::vector<std::string> components = {"total", "transverse", "frontal", "sagittal"};
  bool post_hoc_dunn = true;                      ///< Dunn with Holm and Bonferroni
  bool post_hoc_brown_forsythe_means = true;      ///< Brown-Forsythe F* (the paper's reading, see docs)
  bool post_hoc_brown_forsythe_variances = true;  ///< median-centred Levene
  bool post_hoc_only_if_significant = true;       ///< post hoc only where Kruskal-Wallis p < alpha
  /// Throws InputError naming the field for an unknown model/axis/component/factor or alpha outside (0, 1).
  void validate() const;
};

/// The paper's plan; config/analysis.yaml spells out the same values.
AnalysisPlan paper_analysis_plan();

/// Descriptives of one group; factor/level are "all" for the whole model x axis x component group.
struct DescriptiveRow {
  std::string model;
  std::string axis;
  std::string component;
  std::string factor;
  std::string level;
  Descriptives values;
};

struct AnalysisResults {
  std::vector<StatRow> tests;  ///< Shapiro-Wilk, then Mann-Whitney, then each Kruskal-Wallis with its post hoc rows
  std::vector<DescriptiveRow> descriptives;
  double alpha = 0.05;
  int rows_total = 0;                       ///< rows of the table
  int rows_unconverged = 0;                 ///< of which converged == false (included in every test)
  int values_missing = 0;                   ///< non-finite errors where the component applies (left out)
  std::vector<std::string> models_present;  ///< in table order of first appearance
  std::vector<std::string> models_skipped;  ///< named by the plan but absent from the table
};

/// Runs the plan. A test the data cannot support (too few values, all tied, one level) becomes a row with
/// computed == false and the reason in `method`; plan errors throw InputError.
AnalysisResults run_analysis_plan(const WindowsTable& table, const AnalysisPlan& plan);

/// Components that exist for an axis: femur_flexion {total, transverse, frontal}, tibia_rotation
/// {total, frontal, sagittal}.
bool component_applies(const std::string& axis, const std::string& component);

/// Absolute error of `component` in a row (NaN where it does not apply or is missing).
double absolute_error(const WindowsRow& row, const std::string& component);

}  // namespace imualign::stats
