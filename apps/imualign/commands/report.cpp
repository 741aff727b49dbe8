// `imualign report RESULTS_DIR`: regenerates summary.md, report.html and figures/ from the tables of a results
// folder, without rerunning any model; given a sweep folder (sweep.csv + sweep.json), writes the sweep report
// (sweep-report.html, sweep-summary.md, sweep-effects.csv, figures/sweep_*.svg).
#include "imualign/report/report.h"

#include <cstdio>
#include <filesystem>

#include "commands/command.h"
#include "imualign/report/sweep_report.h"

namespace imualign::cli {
namespace {

struct ReportCommandOptions {
  std::string results_dir;
  std::string paper_values;  ///< empty: config/paper-values.yaml found beside the binary
  std::string group_factor = "plane";
};

const CommandRegistration kRegistration{
    "report",
    "Write summary.md, report.html and figures/ from an existing results folder (or the sweep report of a sweep "
    "folder)",
    [](CLI::App& sub, const GlobalOptions& global) -> std::function<int()> {
      auto opts = std::make_shared<ReportCommandOptions>();
      sub.add_option("results_dir", opts->results_dir,
                     "Results folder holding windows.csv (and stats.csv, ...), or a sweep folder (sweep.csv + "
                     "sweep.json)")
          ->required();
      sub.add_option("--paper-values", opts->paper_values, "The paper's published values (config/paper-values.yaml)");
      sub.add_option("--group-by", opts->group_factor, "Trial groups of the axis figures")
          ->check(CLI::IsMember({"plane", "excitation", "rom_deg"}));
      return [opts, &global]() {
        std::filesystem::path dir = opts->results_dir;
        if (dir.filename() == "sweep.csv") dir = dir.parent_path().empty() ? "." : dir.parent_path();
        if (report::is_sweep_folder(dir)) {
          const report::SweepReportFiles files = report::write_sweep_report(dir);
          if (!global.quiet) {
            std::printf("sweep report: %s (%zu units, %zu effects, %zu figures)\n", files.report_html.string().c_str(),
                        files.units, files.effects.size(), files.figures.size());
            if (!files.effects.empty() && files.effects.front().computed) {
              const report::SweepEffect& e = files.effects.front();
              std::printf("largest effect: %s on %s %s %s (p = %s)\n", e.key.c_str(), e.model.c_str(), e.axis.c_str(),
                          report::to_string(e.component).c_str(), report::format_sweep_p(e.p).c_str());
            }
          }
          return kSuccess;
        }
        report::ReportOptions options;
        options.paper_values = opts->paper_values;
        options.figures.group_factor = opts->group_factor;
        const report::ReportFiles files = report::write_report(opts->results_dir, options);
        if (!global.quiet) {
          std::size_t reproduced = 0;
          for (const auto& f : files.findings) reproduced += f.reproduced ? 1 : 0;
          std::printf("report: %s (%zu figures); paper findings reproduced: %zu of %zu\n",
                      files.report_html.string().c_str(), files.figures.size(), reproduced, files.findings.size());
        }
        return kSuccess;
      };
    }};

}  // namespace
}  // namespace imualign::cli
