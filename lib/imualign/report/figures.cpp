// Figures are drawn with PLplot (Debian libplplot-dev), svg device: real <text> labels, one file per figure.
// PLplot keeps global state, so each figure is one plinit()..plend1() stream; not thread-safe, like the report.
#include "imualign/report/figures.h"

#include <fmt/format.h>
#include <plplot/plplot.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <numbers>

#include "imualign/core/error.h"
#include "imualign/io/tables/csv.h"
#include "imualign/report/descriptives.h"
#include "imualign/report/findings.h"
#include "imualign/report/svg_page.h"
#include "imualign/core/numeric_constants.h"

namespace imualign::report {
namespace {

using namespace plot;

// In-plane coordinates of an axis figure: u along the truth axis, v the other axis of the plane.
struct Projection {
  std::string u_label, v_label, plane_label;
};
Projection projection(const std::string& axis, Component c) {
  if (axis == "tibia_rotation") {
    const std::string u = "along K#uA#d (tibia rotation truth axis), unit-vector component";
    if (c == Component::sagittal) return {u, "along J#uA#d (anterior), unit vector", "tibia sagittal plane"};
    return {u, "along I#uA#d (right), unit vector", "tibia frontal plane"};
  }
  const std::string u = "along I#uA#d (femur flexion truth axis), unit-vector component";
  if (c == Component::transverse) return {u, "along J#uA#d (anterior), unit vector", "femur transverse plane"};
  return {u, "along K#uA#d (superior), unit vector", "femur frontal plane"};
}

struct AxisSeries {
  std::string label;
  Summary signed_deg;
  int colour;
};

std::string axis_svg(const std::string& id, const std::string& title, const std::vector<AxisSeries>& series,
                     const Projection& proj, int width) {
  // Half-height of the plotted strip (unit-vector units) at least 0.35: flatter pages make PLplot, which sizes
  // text by the page's smaller side, print unreadably small labels.
  constexpr double kMinHalfHeight = 0.35;
  constexpr double kReadableHeight = 560.0;  // page height (user units) whose default PLplot text reads well
  double reach_deg = 5.0;                    // at least ±5°, so a perfect estimate still shows a readable strip
  double mean_sum = 0;
  for (const AxisSeries& s : series) {
    const double sd = std::isfinite(s.signed_deg.sd) ? s.signed_deg.sd : 0.0;
    reach_deg = std::max(reach_deg, std::abs(s.signed_deg.mean) + sd);
    mean_sum += s.signed_deg.mean;
  }
  reach_deg = std::min(reach_deg, 180.0);
  const double v_max = reach_deg >= 90 ? 1.1 : std::max(kMinHalfHeight, 1.15 * std::sin(reach_deg * kDegToRad));
  const double u_min = reach_deg > 90 ? -1.05 * std::sin((reach_deg - 90) * kDegToRad) - 0.05 : 0.0;
  const double u_max = 1.18;
  const double plot_w = width - 150.0;
  const int height = static_cast<int>(std::clamp(plot_w * 2 * v_max / (u_max - u_min) + 150.0, 300.0, 900.0));

  SvgPage page(width, height);
  const double text = std::max(1.0, kReadableHeight / height);  // same printed text size on shorter pages
  plschr(0, 0.9 * text);
  plvpor(0.12, 0.97, 0.14, 0.90);
  plwind(u_min, u_max, -v_max, v_max);
  plvasp(2 * v_max / (u_max - u_min));  // equal scales: angles on the page are true angles
  plwind(u_min, u_max, -v_max, v_max);

  // Reference rays every 5° or 10°, labelled at their tips, so the reader can read angles off the page.
  const double step = reach_deg <= 20 ? 5.0 : (reach_deg <= 60 ? 10.0 : 30.0);
  plcol0(kLightGrey);
  pllsty(3);
  for (double a = -std::floor(reach_deg / step) * step; a <= reach_deg + 1e-9; a += step) {
    if (std::abs(a) < 1e-9) continue;
    const double c = std::cos(a * kDegToRad), s = std::sin(a * kDegToRad);
    const double r = std::min(1.1, std::abs(s) > 1e-12 ? 0.97 * v_max / std::abs(s) : 1.1);
    line(0, 0, r * c, r * s);
    plschr(0, 0.65 * text);
    plptex(r * c, r * s, c, s, -0.1, fmt::format("{:g}°", a).c_str());
    plschr(0, 0.9 * text);
  }
  pllsty(1);

  for (const AxisSeries& s : series) {  // ±SD bands first, lines on top; the all-windows series is a line only
    if (s.signed_deg.n == 0 || !std::isfinite(s.signed_deg.sd) || s.colour == kGrey) continue;
    constexpr int kArc = 48;
    std::vector<PLFLT> x{0.0}, y{0.0};
    for (int i = 0; i <= kArc; ++i) {
      const double a = (s.signed_deg.mean - s.signed_deg.sd + 2 * s.signed_deg.sd * i / kArc) * kDegToRad;
      x.push_back(std::cos(a));
      y.push_back(std::sin(a));
    }
    plcol0(kTranslucentBase + s.colour);
    plfill(static_cast<PLINT>(x.size()), x.data(), y.data());
  }
  std::vector<std::string> texts;
  std::vector<PLINT> opts, colours, styles;
  std::vector<PLFLT> widths;
  for (const AxisSeries& s : series) {
    if (s.signed_deg.n == 0) continue;
    const double a = s.signed_deg.mean * kDegToRad;
    plcol0(s.colour);
    plwidth(2.5);
    line(0, 0, std::cos(a), std::sin(a));
    texts.push_back(
        std::isfinite(s.signed_deg.sd)
            ? fmt::format("{}: {:.2f} ± {:.2f}° (n = {})", s.label, s.signed_deg.mean, s.signed_deg.sd, s.signed_deg.n)
            : fmt::format("{}: {:.2f}° (n = {})", s.label, s.signed_deg.mean, s.signed_deg.n));
    opts.push_back(PL_LEGEND_LINE);
    colours.push_back(s.colour);
    styles.push_back(1);
    widths.push_back(2.5);
  }
  plcol0(kBlack);
  plwidth(3.0);
  pllsty(2);
  line(0, 0, 1.0, 0);
  pllsty(1);
  const PLFLT tip_x[1] = {1.0}, tip_y[1] = {0.0};
  plpoin(1, tip_x, tip_y, 17);
  texts.push_back("truth axis");
  opts.push_back(PL_LEGEND_LINE);
  colours.push_back(kBlack);
  styles.push_back(2);
  widths.push_back(3.0);
  plwidth(1.0);

  plcol0(kBlack);
  plbox("bcnst", 0, 0, "bcnstv", 0, 0);
  pllab(proj.u_label.c_str(), proj.v_label.c_str(), title.c_str());

  std::vector<const char*> text_ptrs;
  for (const auto& t : texts) text_ptrs.push_back(t.c_str());
  const auto n = static_cast<PLINT>(texts.size());
  std::vector<PLINT> text_colours(texts.size(), kBlack), zeros(texts.size(), 0);
  std::vector<PLFLT> ones(texts.size(), 1.0);
  PLFLT legend_w = 0, legend_h = 0;
  const PLINT position = PL_POSITION_INSIDE | PL_POSITION_LEFT | (mean_sum >= 0 ? PL_POSITION_BOTTOM : PL_POSITION_TOP);
  pllegend(&legend_w, &legend_h, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX, position, 0.02, 0.02, 0.08, 0, kBlack,
           1, 0, 0, n, opts.data(), 1.0, 0.75 * text, 1.8, 0.0, text_colours.data(), text_ptrs.data(), nullptr, nullptr,
           nullptr, nullptr, colours.data(), styles.data(), widths.data(), nullptr, nullptr, nullptr, nullptr);
  return page.finish(id);
}

// Figs. 4/6: panels of grouped bars (levels on x, components as bars) with SD whiskers.
std::string factor_svg(const std::string& id, const std::string& title, const std::vector<WindowRow>& windows,
                       const std::vector<StatRow>& stats, const std::string& model, const std::string& axis,
                       int width) {
  std::vector<Component> components{Component::total};
  for (Component c : plane_components(axis)) components.push_back(c);
  const auto& factors = protocol_factors();

  double y_max = 1.0;
  for (const std::string& factor : factors)
    for (const std::string& level : factor_levels(windows, factor))
      for (Component c : components) {
        const Summary s = summarize(absolute_errors(windows, {model, axis, c, factor, level}));
        if (s.n > 0) y_max = std::max(y_max, s.mean + (std::isfinite(s.sd) ? s.sd : 0.0));
      }
  y_max *= 1.12;

  const int height = 500;
  SvgPage page(width, height);
  plschr(0, 0.9);
  const double left = 0.08, right = 0.99, gap = 0.035;
  const double panel_w =
      (right - left - gap * static_cast<double>(factors.size() - 1)) / static_cast<double>(factors.size());
  for (std::size_t f = 0; f < factors.size(); ++f) {
    const std::string& factor = factors[f];
    const std::vector<std::string> levels = factor_levels(windows, factor);
    const double x0 = left + static_cast<double>(f) * (panel_w + gap);
    plvpor(x0, x0 + panel_w, 0.30, 0.84);
    plwind(0, static_cast<double>(levels.size()), 0, y_max);
    const double bar_w = 0.8 / static_cast<double>(components.size());
    for (std::size_t l = 0; l < levels.size(); ++l) {
      for (std::size_t k = 0; k < components.size(); ++k) {
        const Summary s = summarize(absolute_errors(windows, {model, axis, components[k], factor, levels[l]}));
        if (s.n == 0) continue;
        const double bx = static_cast<double>(l) + 0.1 + bar_w * static_cast<double>(k);
        const PLFLT rx[4] = {bx, bx + bar_w, bx + bar_w, bx}, ry[4] = {0, 0, s.mean, s.mean};
        plcol0(series_colour(k));
        plfill(4, rx, ry);
        if (std::isfinite(s.sd)) {
          plcol0(kBlack);
          const PLFLT ex[1] = {bx + bar_w / 2}, lo[1] = {std::max(0.0, s.mean - s.sd)}, hi[1] = {s.mean + s.sd};
          plerry(1, ex, lo, hi);
        }
      }
      plcol0(kBlack);
      plmtex("b", 1.3, (static_cast<double>(l) + 0.5) / static_cast<double>(levels.size()), 0.5,
             level_label(factor, levels[l]).c_str());
    }
    plcol0(kBlack);
    plbox("bc", 0, 0, f == 0 ? "bcnstv" : "bcstv", 0, 0);
    plmtex("t", 0.8, 0.5, 0.5, factor_label(factor).c_str());
    plschr(0, 0.7);
    plmtex("b", 3.2, 0.5, 0.5, "Kruskal–Wallis p");
    for (std::size_t k = 0; k < components.size(); ++k) {
      const StatRow* row = find_stat(stats, {"kruskal_wallis", model, axis, to_string(components[k]), factor, "", ""});
      plmtex("b", 4.6 + 1.4 * static_cast<double>(k), 0.5, 0.5,
             fmt::format("{} {}", to_string(components[k]), row ? format_p(row->p) : "n/a").c_str());
    }
    plschr(0, 0.9);
    if (f == 0) plmtex("l", 3.2, 0.5, 0.5, "absolute error (°), mean ± SD");
  }

  // Component legend across the top of the page.
  plvpor(left, right, 0.30, 0.84);
  plwind(0, 1, 0, 1);
  std::vector<std::string> texts;
  std::vector<const char*> text_ptrs;
  std::vector<PLINT> opts, box_colours, patterns, text_colours;
  std::vector<PLFLT> scales, line_widths;
  for (std::size_t k = 0; k < components.size(); ++k) texts.push_back(to_string(components[k]) + " error");
  for (std::size_t k = 0; k < components.size(); ++k) {
    text_ptrs.push_back(texts[k].c_str());
    opts.push_back(PL_LEGEND_COLOR_BOX);
    box_colours.push_back(series_colour(k));
    patterns.push_back(0);
    text_colours.push_back(kBlack);
    scales.push_back(0.8);
    line_widths.push_back(1.0);
  }
  PLFLT lw = 0, lh = 0;
  const auto n = static_cast<PLINT>(components.size());
  pllegend(&lw, &lh, 0, PL_POSITION_TOP | PL_POSITION_OUTSIDE, 0.0, 0.08, 0.04, 0, kBlack, 1, 1, n, n, opts.data(), 0.8,
           0.85, 1.5, 0.0, text_colours.data(), text_ptrs.data(), box_colours.data(), patterns.data(), scales.data(),
           line_widths.data(), nullptr, nullptr, nullptr, nullptr, nullptr, nullptr, nullptr);
  plvpor(0, 1, 0, 1);
  plwind(0, 1, 0, 1);
  plschr(0, 1.0);
  plptex(0.5, 0.96, 1, 0, 0.5, title.c_str());
  return page.finish(id);
}

std::string short_model(const std::string& model) {
  return model;
}

}  // namespace

void FigureOptions::validate() const {
  require(group_factor == "plane" || group_factor == "excitation" || group_factor == "rom_deg",
          "figures: group_factor must be plane, excitation or rom_deg");
  require(width_px >= 300 && width_px <= 4000, "figures: width_px must lie in [300, 4000]");
}

std::vector<Figure> axis_figures(const std::vector<WindowRow>& windows, const FigureOptions& options) {
  options.validate();
  std::vector<Figure> figures;
  const std::vector<std::string> levels = factor_levels(windows, options.group_factor);
  for (const auto& [model, axis] : model_axes(windows)) {
    for (Component c : plane_components(axis)) {
      std::vector<AxisSeries> series;
      for (std::size_t i = 0; i < levels.size(); ++i) {
        const Summary s = summarize(signed_errors(windows, {model, axis, c, options.group_factor, levels[i]}));
        if (s.n > 0) series.push_back({level_label(options.group_factor, levels[i]), s, series_colour(i)});
      }
      const Summary all = summarize(signed_errors(windows, {model, axis, c, "", ""}));
      if (all.n == 0) continue;
      series.push_back({"all windows", all, kGrey});
      const Projection proj = projection(axis, c);
      Figure fig;
      fig.id = fmt::format("fig-axis-{}-{}-{}", short_model(model), axis, to_string(c));
      fig.file_name = fmt::format("axis_{}_{}_{}.svg", model, axis, to_string(c));
      fig.title = fmt::format("{}: {}, {}", model_label(model), axis_label(axis), proj.plane_label);
      fig.caption = fmt::format(
          "Mean estimated {} (lines) with ±SD bounds (shaded) of the signed {} error, per {}, projected on the {}; "
          "grey: mean of all windows; the truth axis is the dashed black line. Analogue of the paper's Fig. {}.",
          axis_label(axis), to_string(c), factor_label(options.group_factor), proj.plane_label,
          model.rfind("hinge", 0) == 0 ? "3" : "5");
      fig.svg = axis_svg(fig.id, fig.title, series, proj, options.width_px);
      figures.push_back(std::move(fig));
    }
  }
  return figures;
}

std::vector<Figure> factor_figures(const std::vector<WindowRow>& windows, const std::vector<StatRow>& stats,
                                   const FigureOptions& options) {
  options.validate();
  std::vector<Figure> figures;
  for (const auto& [model, axis] : model_axes(windows)) {
    Figure fig;
    fig.id = fmt::format("fig-factors-{}-{}", model, axis);
    fig.file_name = fmt::format("factors_{}_{}.svg", model, axis);
    fig.title = fmt::format("{}: {}, absolute errors per protocol level", model_label(model), axis_label(axis));
    fig.caption = fmt::format(
        "Absolute error (mean, bars; SD, whiskers) of the {} per level of each protocol factor, for the total "
        "angle and each plane component; Kruskal–Wallis p-values under each panel. Analogue of the paper's Fig. {}.",
        axis_label(axis), model.rfind("hinge", 0) == 0 ? "4" : "6");
    fig.svg = factor_svg(fig.id, fig.title, windows, stats, model, axis, options.width_px * 3 / 2);
    figures.push_back(std::move(fig));
  }
  return figures;
}

std::string inline_svg(const std::string& svg_document) {
  const std::size_t start = svg_document.find("<svg");
  if (start == std::string::npos) throw RuntimeFailure("figure: PLplot output has no <svg> element");
  return svg_document.substr(start);
}

}  // namespace imualign::report
