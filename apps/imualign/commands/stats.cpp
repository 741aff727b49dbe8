// imualign stats results/windows.csv [--plan analysis.yaml] [--out DIR]: the statistical analysis of
// Weygers et al. 2021, Section 2.7, on a per-window error table (docs/statistics.md).
#include <cstdio>
#include <filesystem>
#include <memory>

#include "commands/command.h"
#include "imualign/core/error.h"
#include "imualign/io/tables/stats_writer.h"
#include "imualign/io/tables/windows_table.h"
#include "imualign/io/yaml/analysis_plan_yaml.h"
#include "imualign/report/sweep_results.h"

namespace imualign::cli {
namespace {

struct StatsCommandOptions {
  std::string windows;  ///< results/windows.csv
  std::string plan;     ///< empty: the paper's plan (config/analysis.yaml holds the same values)
  std::string out;      ///< empty: the folder of `windows`
};

const CommandRegistration stats_registration{
    "stats",
    "Run the statistical analysis plan on a per-window error table (writes stats.csv, stats.json, "
    "descriptives.csv)",
    [](CLI::App& sub, const GlobalOptions& global) -> std::function<int()> {
      auto options = std::make_shared<StatsCommandOptions>();
      sub.add_option("windows", options->windows, "Per-window error table (results/windows.csv)")->required();
      sub.add_option("--plan", options->plan, "Analysis plan YAML (default: the paper's plan, config/analysis.yaml)");
      sub.add_option("--out", options->out, "Output folder (default: beside the input table)");
      return [options, &global] {
        if (report::is_sweep_table(options->windows)) {
          // The paper's plan pools every row; in a sweep that mixes cells (and treats dependent windows as a sample).
          std::filesystem::path folder = std::filesystem::path(options->windows).parent_path();
          if (folder.empty()) folder = ".";
          throw InputError(options->windows, 1,
                           "this is a sweep table (written by `imualign sweep`), not one study's windows.csv: the "
                           "paper's analysis plan would mix its cells; run `imualign report " +
                               folder.string() + "` for the sweep's effects per parameter");
        }
        const stats::AnalysisPlan plan =
            options->plan.empty() ? builtin_analysis_plan() : read_analysis_plan_file(options->plan);
        const stats::WindowsTable table = read_windows_table(options->windows);
        const stats::AnalysisResults results = stats::run_analysis_plan(table, plan);
        std::filesystem::path out = options->out;
        if (out.empty()) out = std::filesystem::path(options->windows).parent_path();
        if (out.empty()) out = ".";
        write_stats(out, results, plan, options->windows);
        if (!global.quiet) {
          int significant = 0, not_computed = 0;
          for (const auto& row : results.tests) {
            significant += row.significant;
            not_computed += !row.computed;
          }
          std::fprintf(stderr,
                       "stats: %d rows (%d not converged, included), %zu tests (%d significant at %g, %d not "
                       "computed) -> %s\n",
                       results.rows_total, results.rows_unconverged, results.tests.size(), significant, plan.alpha,
                       not_computed, (out / "stats.csv").string().c_str());
          if (!results.models_skipped.empty() && global.verbose)
            for (const auto& m : results.models_skipped)
              std::fprintf(stderr, "stats: model %s named by the plan is not in the table; skipped\n", m.c_str());
        }
        return kSuccess;
      };
    }};

}  // namespace
}  // namespace imualign::cli
