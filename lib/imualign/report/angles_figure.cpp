#include "imualign/report/angles_figure.h"

#include <fmt/format.h>
#include <plplot/plplot.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include "imualign/report/svg_page.h"

namespace imualign::report {
namespace {

using plot::kBlack;
using plot::kLightGrey;
using plot::SvgPage;

constexpr int kColumns = 3;          // panels per row
constexpr int kPanelWidth = 300;     // SVG user units per panel
constexpr int kPanelHeight = 230;
constexpr int kMaxPointsPerLine = kPanelWidth;  // samples drawn per curve: one per SVG unit of the panel width
constexpr int kImuColour = plot::kFirstSeries;  // blue

}  // namespace

std::optional<Figure> knee_angles_figure(const std::vector<KneeAngleCurves>& trials) {
  // Per trial: the IMU-only flexion moved onto the optical one by its mean difference, with the sign of their
  // correlation (the IMU-only sign rule has nothing to go by on even swings), over the samples both have.
  struct Panel {
    const KneeAngleCurves* curves;
    double sign, offset, rmse, r;
  };
  std::vector<Panel> panels;
  bool any_optical = false;
  for (const KneeAngleCurves& t : trials) {
    double se = 0, so = 0;
    int n = 0;
    for (std::size_t k = 0; k < t.time_s.size(); ++k)
      if (std::isfinite(t.flexion_deg[k]) && std::isfinite(t.optical_flexion_deg[k])) se += t.flexion_deg[k], so += t.optical_flexion_deg[k], ++n;
    if (n < 2) {
      // No optical angle (a marker-free study, or a trial without valid poses): the IMU-only flexion alone.
      if (std::any_of(t.flexion_deg.begin(), t.flexion_deg.end(), [](double v) { return std::isfinite(v); }))
        panels.push_back({&t, 1.0, 0.0, std::nan(""), std::nan("")});
      continue;
    }
    any_optical = true;
    const double me = se / n, mo = so / n;
    double see = 0, soo = 0, seo = 0;
    for (std::size_t k = 0; k < t.time_s.size(); ++k)
      if (std::isfinite(t.flexion_deg[k]) && std::isfinite(t.optical_flexion_deg[k])) {
        const double e = t.flexion_deg[k] - me, o = t.optical_flexion_deg[k] - mo;
        see += e * e, soo += o * o, seo += e * o;
      }
    const double r = see > 0 && soo > 0 ? seo / std::sqrt(see * soo) : 0.0;
    const double sign = r < 0 ? -1.0 : 1.0;
    double sdd = 0;
    for (std::size_t k = 0; k < t.time_s.size(); ++k)
      if (std::isfinite(t.flexion_deg[k]) && std::isfinite(t.optical_flexion_deg[k])) {
        const double d = sign * (t.flexion_deg[k] - me) - (t.optical_flexion_deg[k] - mo);
        sdd += d * d;
      }
    panels.push_back({&t, sign, sign * me - mo, std::sqrt(sdd / n), std::abs(r)});
  }
  if (panels.empty()) return std::nullopt;

  Figure f;
  f.id = "fig-knee-angles";
  f.file_name = "knee_angles.svg";
  f.title = any_optical ? "IMU-only against optical knee flexion" : "IMU-only knee flexion";
  f.caption =
      "Per trial, the optical Grood & Suntay flexion (black) and the IMU-only flexion (blue) over time, from "
      "angles.csv. The IMU-only angle is drawn less its mean difference to the optical one and with the sign of "
      "their correlation; a panel marked \"sign flipped\" is one where the IMU-only sign rule chose the other sign. "
      "Each panel gives the RMSE after removing the offset and |r| (the table \"Knee angles\"). A panel without "
      "optical angles shows the IMU-only flexion as written to angles.csv (relative to the trial's first sample).";
  const int columns = std::min<int>(kColumns, static_cast<int>(panels.size()));
  const int rows = (static_cast<int>(panels.size()) + kColumns - 1) / kColumns;
  SvgPage page(kPanelWidth * columns, kPanelHeight * rows + 40);
  const double title_band = 40.0 / (kPanelHeight * rows + 40);
  for (std::size_t p = 0; p < panels.size(); ++p) {
    const Panel& panel = panels[p];
    const KneeAngleCurves& t = *panel.curves;
    const std::size_t step = std::max<std::size_t>(1, t.time_s.size() / kMaxPointsPerLine);
    std::vector<double> x, y_opt, y_imu;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo, t0 = lo, t1 = -lo;
    for (std::size_t k = 0; k < t.time_s.size(); k += step) {
      if (!std::isfinite(t.time_s[k])) continue;
      x.push_back(t.time_s[k]);
      y_opt.push_back(t.optical_flexion_deg[k]);
      y_imu.push_back(panel.sign * t.flexion_deg[k] - panel.offset);
      t0 = std::min(t0, t.time_s[k]);
      t1 = std::max(t1, t.time_s[k]);
      for (double v : {y_opt.back(), y_imu.back()})
        if (std::isfinite(v)) lo = std::min(lo, v), hi = std::max(hi, v);
    }
    if (!(hi > lo)) hi = lo + 1.0;
    if (!(t1 > t0)) t1 = t0 + 1.0;
    const double pad = 0.08 * (hi - lo);
    const int c = static_cast<int>(p) % kColumns, r = static_cast<int>(p) / kColumns;
    const double cell_w = 1.0 / columns, cell_h = (1.0 - title_band) / rows;
    // Room above each panel for its two title lines and below for the time axis' numbers and label.
    const double x0 = c * cell_w + 0.2 * cell_w, x1 = (c + 1) * cell_w - 0.05 * cell_w;
    const double y1 = 1.0 - title_band - r * cell_h - 0.22 * cell_h;
    const double y0 = 1.0 - title_band - (r + 1) * cell_h + 0.27 * cell_h;
    plschr(0, 0.65);
    plvpor(x0, x1, y0, y1);
    plwind(t0, t1, lo - pad, hi + pad);
    plcol0(kLightGrey);
    plbox("g", 0, 0, "g", 0, 0);
    // Curves break at missing samples (empty cells), never drawn across a gap.
    auto draw = [&](const std::vector<double>& y, int colour) {
      plcol0(colour);
      std::size_t k = 0;
      while (k < y.size()) {
        while (k < y.size() && !std::isfinite(y[k])) ++k;
        std::size_t e = k;
        while (e < y.size() && std::isfinite(y[e])) ++e;
        if (e - k >= 2) plline(static_cast<PLINT>(e - k), x.data() + k, y.data() + k);
        k = e;
      }
    };
    plwidth(1.5);
    draw(y_opt, kBlack);
    draw(y_imu, kImuColour);
    plwidth(1.0);
    plcol0(kBlack);
    plbox("bcnst", 0, 0, "bcnstv", 0, 0);
    plmtex("t", 1.8, 0.5, 0.5, fmt::format("{}{}", t.trial, panel.sign < 0 ? " (sign flipped)" : "").c_str());
    plmtex("t", 0.6, 0.5, 0.5,
           std::isfinite(panel.rmse) ? fmt::format("RMSE {:.2f}°, |r| {:.4f}", panel.rmse, panel.r).c_str()
                                     : "IMU only (no optical angle)");
    plmtex("b", 2.6, 0.5, 0.5, "time (s)");
    if (c == 0) plmtex("l", 3.2, 0.5, 0.5, "flexion (°)");
  }
  plot::page_title(f.title, title_band);
  f.svg = page.finish(f.id);
  return f;
}

}  // namespace imualign::report
