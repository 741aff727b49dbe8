#include "imualign/report/trust_figure.h"

#include <fmt/format.h>
#include <plplot/plplot.h>

#include <algorithm>
#include <cmath>

#include "imualign/report/descriptives.h"
#include "imualign/report/svg_page.h"

namespace imualign::report {
namespace {

using plot::kBlack;
using plot::kLightGrey;
using plot::SvgPage;

constexpr int kTrustColumns = 4;           // panels per row
constexpr int kTrustPanelWidth = 240;      // SVG user units per panel
constexpr int kTrustPanelHeight = 230;
constexpr int kTrustDotSymbol = 17;        // PLplot filled circle
constexpr double kMinSdDeg = 1e-3;    // log axis floor: uncertainties below it are drawn at it
constexpr double kMaxSdDeg = 90.0;    // the largest axis_sd_deg (axis_uncertainty.h)
constexpr int kOkColour = plot::kFirstSeries;          // blue
constexpr int kOtherColour = plot::kFirstSeries + 1;   // vermillion

}  // namespace

std::optional<Figure> trust_figure(const std::vector<WindowRow>& windows) {
  std::vector<std::pair<std::string, std::string>> panels;
  for (const auto& ma : model_axes(windows)) {
    const bool any = std::any_of(windows.begin(), windows.end(), [&](const WindowRow& w) {
      return w.model == ma.first && w.axis == ma.second && !w.trust.empty() && w.axis_sd_deg && w.err_deg;
    });
    if (any) panels.push_back(ma);
  }
  if (panels.empty()) return std::nullopt;
  const int columns = std::min<int>(kTrustColumns, static_cast<int>(panels.size()));
  const int rows = (static_cast<int>(panels.size()) + kTrustColumns - 1) / kTrustColumns;
  Figure f;
  f.id = "fig-trust";
  f.file_name = "trust_error_vs_uncertainty.svg";
  f.title = "Error against predicted uncertainty";
  f.caption =
      "Each window's absolute angular error (err_deg, against the anatomical axis, so it includes the fixed "
      "offset between the mechanical and the anatomical axis) against its predicted 1-σ uncertainty axis_sd_deg "
      "(log scale); blue: trust ok, vermillion: any other verdict. One panel per model and axis.";
  SvgPage page(kTrustPanelWidth * columns, kTrustPanelHeight * rows + 40);
  const double title_band = 40.0 / (kTrustPanelHeight * rows + 40);
  for (std::size_t k = 0; k < panels.size(); ++k) {
    const auto& [model, axis] = panels[k];
    std::vector<double> ok_x, ok_y, other_x, other_y;
    double top = 1.0;
    for (const WindowRow& w : windows) {
      if (w.model != model || w.axis != axis || w.trust.empty() || !w.axis_sd_deg || !w.err_deg) continue;
      const double x = std::log10(std::clamp(*w.axis_sd_deg, kMinSdDeg, kMaxSdDeg));
      (w.trust == "ok" ? ok_x : other_x).push_back(x);
      (w.trust == "ok" ? ok_y : other_y).push_back(*w.err_deg);
      top = std::max(top, *w.err_deg);
    }
    const int c = static_cast<int>(k) % kTrustColumns, r = static_cast<int>(k) / kTrustColumns;
    const double cell_w = 1.0 / columns, cell_h = (1.0 - title_band) / rows;
    const double x0 = c * cell_w + 0.22 * cell_w, x1 = (c + 1) * cell_w - 0.04 * cell_w;
    const double y1 = 1.0 - title_band - r * cell_h - 0.16 * cell_h, y0 = 1.0 - title_band - (r + 1) * cell_h + 0.2 * cell_h;
    plschr(0, 0.7);
    plvpor(x0, x1, y0, y1);
    plwind(std::log10(kMinSdDeg), std::log10(kMaxSdDeg), 0.0, 1.1 * top);
    plcol0(kLightGrey);
    plbox("g", 0, 0, "g", 0, 0);
    plcol0(kOtherColour);
    if (!other_x.empty()) plpoin(static_cast<PLINT>(other_x.size()), other_x.data(), other_y.data(), kTrustDotSymbol);
    plcol0(kOkColour);
    if (!ok_x.empty()) plpoin(static_cast<PLINT>(ok_x.size()), ok_x.data(), ok_y.data(), kTrustDotSymbol);
    plcol0(kBlack);
    plbox("bcnstl", 0, 0, "bcnstv", 0, 0);
    plmtex("t", 1.9, 0.5, 0.5, model_label(model).c_str());
    plmtex("t", 0.6, 0.5, 0.5, axis_label(axis).c_str());
    plmtex("b", 2.6, 0.5, 0.5, "axis_sd_deg (°)");
    if (c == 0) plmtex("l", 3.2, 0.5, 0.5, "|error| (°)");
  }
  plot::page_title(f.title, title_band);
  f.svg = page.finish(f.id);
  return f;
}

}  // namespace imualign::report
