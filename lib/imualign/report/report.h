#pragma once
// The study report: summary.md, a self-contained report.html (inline SVG and CSS, well-formed XHTML) and
// figures/*.svg, regenerated from the tables of a results folder without rerunning any model.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "imualign/report/figures.h"
#include "imualign/report/findings.h"

namespace imualign::report {

struct ReportOptions {
  std::filesystem::path paper_values;  ///< overrides the built-in values (see resolve_paper_values); empty: none
  /// How the report names the results folder; empty: run.json's configuration.output, else the folder's name.
  std::string results_label;
  FindingsOptions findings{};
  FigureOptions figures{};
  std::string title = "imualign: inertial-sensor-to-bone alignment, in-vitro validation";
  /// Called once, just before angles.csv is read (after the tables and the other figures are built): a caller
  /// still writing angles.csv on another thread waits for it here (`imualign run`). Empty: nothing to wait for.
  std::function<void()> wait_for_angles;
  void validate() const;
};

struct ReportFiles {
  std::filesystem::path summary_md, report_html;
  std::vector<std::filesystem::path> figures;
  std::vector<FindingResult> findings;  ///< the "Paper findings" rows, as written
};

/// Reads results_dir (windows.csv required; stats.csv, descriptives.csv, alignment.csv, run.json when present)
/// and writes summary.md, report.html and figures/*.svg into it, all or nothing.
/// Throws InputError for a missing windows.csv, a broken table or a missing/broken paper values file.
ReportFiles write_report(const std::filesystem::path& results_dir, const ReportOptions& options = {});

}  // namespace imualign::report
