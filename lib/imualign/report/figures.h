#pragma once
// The report's figures, drawn with PLplot's svg device: analogues of the paper's Figs. 3/5 (mean estimated axis
// with ±SD bounds projected on the anatomical planes, per trial group, truth axis marked) and Figs. 4/6
// (absolute error mean with SD bars per protocol factor level, per plane component).
#include <string>
#include <vector>

#include "imualign/report/results_tables.h"

namespace imualign::report {

struct Figure {
  std::string id;         ///< unique in the report, also the prefix of every SVG id inside it
  std::string file_name;  ///< under results/figures/
  std::string title;
  std::string caption;
  std::string svg;  ///< a complete standalone SVG document
};

struct FigureOptions {
  std::string group_factor = "plane";  ///< trial groups of the axis figures: plane | excitation | rom_deg
  int width_px = 640;                  ///< axis-figure page width, SVG user units (factor figures are 1.5x)
  void validate() const;
};

/// Figs. 3/5 analogues: one figure per model x axis x plane component present in the windows.
std::vector<Figure> axis_figures(const std::vector<WindowRow>& windows, const FigureOptions& options = {});
/// Figs. 4/6 analogues: one figure per model x axis, one panel per protocol factor; the Kruskal–Wallis p of each
/// component (from stats, when present) under each panel.
std::vector<Figure> factor_figures(const std::vector<WindowRow>& windows, const std::vector<StatRow>& stats,
                                   const FigureOptions& options = {});

/// The SVG element alone (XML declaration and DOCTYPE removed), for inline embedding in XHTML.
std::string inline_svg(const std::string& svg_document);

}  // namespace imualign::report
