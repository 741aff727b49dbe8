#pragma once
// The sweep report: sweep-report.html (self-contained: inline SVG and CSS, well-formed XHTML), sweep-summary.md
// (same tables), sweep-effects.csv and figures/sweep_*.svg, written into a sweep folder from its sweep.csv and
// sweep.json (docs/sweeps.md, "The sweep report").
#include <filesystem>
#include <string>
#include <vector>

#include "imualign/report/sweep_effects.h"

namespace imualign::report {

struct SweepReportOptions {
  std::string title = "imualign sweep report: axis errors across the swept parameters";
  std::size_t top_effects = 15;  ///< rows of the opening "largest effects" table; default 15, at least 1
  void validate() const;
};

struct SweepReportFiles {
  std::filesystem::path report_html, summary_md, effects_csv;
  std::vector<std::filesystem::path> figures;
  std::vector<SweepEffect> effects;  ///< in rank order, as in sweep-effects.csv
  std::size_t units = 0;
};

/// Reads `sweep_dir` (read_sweep_results) and writes the report files into it, all or nothing.
/// Throws InputError for a malformed sweep.csv or sweep.json (file and line named).
SweepReportFiles write_sweep_report(const std::filesystem::path& sweep_dir, const SweepReportOptions& options = {});

}  // namespace imualign::report
