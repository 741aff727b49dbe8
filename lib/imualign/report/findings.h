#pragma once
// The "Paper findings" table: each finding of the paper's Results section tested on this study's tables.
// Decision rule (docs/report.md): a difference finding is reproduced when the difference of mean absolute errors
// (from windows.csv) points the paper's way AND the test's p < alpha (stats.csv; for a level against the other
// levels of a factor with more than two levels, also every post hoc p_adjusted < alpha); a 'no effect' finding is
// reproduced when every p >= alpha. A missing test row makes the finding not reproduced, with the reason.
#include <string>
#include <vector>

#include "imualign/report/paper_values.h"
#include "imualign/report/results_tables.h"

namespace imualign::report {

struct FindingsOptions {
  double alpha = 0.05;                      ///< significance level (paper: p < 0.05)
  std::string post_hoc_test = "dunn_holm";  ///< stats.csv `test` of the post hoc rows for level comparisons
  void validate() const;
};

struct FindingResult {
  std::string id;
  std::string sentence, paper, source;  ///< from paper-values.yaml
  std::string study;                    ///< this study's numbers, e.g. "26.07 ± 20.74° vs 8.58 ± 7.86°"
  std::string p_text;                   ///< this study's p-values, e.g. "p = 0.003 (Mann–Whitney)"
  std::vector<double> p_values;         ///< the p-values that entered the rule, in p_text order
  bool reproduced = false;
  std::string reason;  ///< why not reproduced (or "" when reproduced)
};

/// Evaluates every finding; stats may be empty (then every finding is not reproduced: "no stats.csv").
std::vector<FindingResult> evaluate_findings(const std::vector<WindowRow>& windows, const std::vector<StatRow>& stats,
                                             const PaperValues& paper, const FindingsOptions& options = {});

/// Finds the stats.csv row of a test; empty fields of the query match anything, groups match in either order.
struct StatQuery {
  std::string test, model, axis, component, factor, group_a, group_b;
};
const StatRow* find_stat(const std::vector<StatRow>& stats, const StatQuery& query);

/// "< 0.001" below 0.001, else three decimals.
std::string format_p(double p);

}  // namespace imualign::report
