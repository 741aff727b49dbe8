// Sweep figures, drawn with PLplot's svg device (one plinit()..plend1() stream per figure; see svg_page.h).
#include "imualign/report/sweep_figures.h"

#include <fmt/format.h>
#include <plplot/plplot.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include "imualign/report/svg_page.h"

namespace imualign::report {
namespace {

using namespace plot;

constexpr int kPanelFigureWidth = 960;  // three panels side by side, as the study report's factor figures
constexpr int kPanelFigureHeight = 440;
constexpr int kHeatWidth = 640;
constexpr int kHeatHeight = 480;
constexpr double kLogAxisMinRatio = 10.0;  // levels spanning a factor of 10 or more are drawn on a log10 axis
constexpr double kJitter = 0.08;           // half-width of the dots' spread around a level, in level spacings
constexpr int kDotSymbol = 17;             // PLplot filled circle
constexpr int kMeanSymbol = 2;             // PLplot "+" for the mean

// x positions of a parameter's levels: the numbers (log10 when so chosen) or 0..k-1 for names.
struct LevelAxis {
  std::vector<double> x;
  bool numeric = false, log = false;
  double lo = 0, hi = 1;
};

LevelAxis level_axis(const SweepParameter& p) {
  LevelAxis a;
  a.numeric = p.numeric;
  if (p.numeric) {
    const auto [mn, mx] = std::minmax_element(p.level_values.begin(), p.level_values.end());
    a.log = *mn > 0 && *mx / *mn >= kLogAxisMinRatio;
    for (double v : p.level_values) a.x.push_back(a.log ? std::log10(v) : v);
    const auto [lo, hi] = std::minmax_element(a.x.begin(), a.x.end());
    a.lo = *lo;
    a.hi = *hi;
  } else {
    for (std::size_t i = 0; i < p.levels.size(); ++i) a.x.push_back(static_cast<double>(i));
    a.lo = -0.5;
    a.hi = static_cast<double>(p.levels.size()) - 0.5;
  }
  return a;
}

double spacing(const LevelAxis& a) {
  if (a.x.size() < 2) return 1.0;
  std::vector<double> s = a.x;
  std::sort(s.begin(), s.end());
  double d = std::numeric_limits<double>::infinity();
  for (std::size_t i = 1; i < s.size(); ++i) d = std::min(d, s[i] - s[i - 1]);
  return std::isfinite(d) && d > 0 ? d : 1.0;
}

// Deterministic spread of the dots of one level: the i-th of n evenly over [-1, 1].
double spread(std::size_t i, std::size_t n) {
  return n < 2 ? 0.0 : -1.0 + 2.0 * static_cast<double>(i) / static_cast<double>(n - 1);
}

// Unit dots as small filled diamonds: a polygon is a quarter of the SVG bytes of a PLplot symbol (a text glyph in
// its own clip group), which matters with hundreds of units per panel.
void dots(const std::vector<PLFLT>& xs, const std::vector<PLFLT>& ys, double x_range, double y_range) {
  constexpr double kDotFraction = 0.006;  // dot half-size as a fraction of the panel's width and height
  const double hx = kDotFraction * x_range, hy = kDotFraction * y_range * 1.05;
  for (std::size_t i = 0; i < xs.size(); ++i) {
    const PLFLT px[4] = {xs[i] - hx, xs[i], xs[i] + hx, xs[i]}, py[4] = {ys[i], ys[i] - hy, ys[i], ys[i] + hy};
    plfill(4, px, py);
  }
}

std::vector<std::size_t> series_of(const SweepResults& r, const std::string& model, const std::string& axis) {
  std::vector<std::size_t> out;
  for (std::size_t s = 0; s < r.series.size(); ++s)
    if (r.series[s].model == model && r.series[s].axis == axis) out.push_back(s);
  return out;
}

std::vector<std::pair<std::string, std::string>> model_axes_of(const SweepResults& r) {
  std::vector<std::pair<std::string, std::string>> out;
  for (const SweepSeries& s : r.series)
    if (std::find(out.begin(), out.end(), std::make_pair(s.model, s.axis)) == out.end())
      out.emplace_back(s.model, s.axis);
  return out;
}

const SweepEffect* find_effect(const std::vector<SweepEffect>& effects, std::size_t parameter, std::size_t series) {
  for (const SweepEffect& e : effects)
    if (e.parameter == parameter && e.series == series) return &e;
  return nullptr;
}

double y_top(const std::vector<double>& values) {
  double top = 1.0;  // at least 1°, so a near-perfect estimator still shows a readable axis
  for (double v : values) top = std::max(top, v);
  return 1.1 * top;
}

void panel_frame(std::size_t k, std::size_t panels, double& x0, double& x1) {
  constexpr double left = 0.07, right = 0.99, gap = 0.05;
  const double w = (right - left - gap * static_cast<double>(panels - 1)) / static_cast<double>(panels);
  x0 = left + static_cast<double>(k) * (w + gap);
  x1 = x0 + w;
}

std::string level_svg(const std::string& id, const std::string& title, const SweepResults& r,
                      const std::vector<SweepEffect>& effects, std::size_t p, const std::vector<std::size_t>& series) {
  const SweepParameter& param = r.parameters[p];
  LevelAxis ax = level_axis(param);
  const double dx = kJitter * spacing(ax);
  if (ax.numeric) {  // room for the dots left of the first level and the mean whisker right of the last
    const double pad = std::max(0.08 * (ax.hi - ax.lo), 4.0 * dx);
    ax.lo -= pad;
    ax.hi += pad;
  }
  SvgPage page(kPanelFigureWidth, kPanelFigureHeight);
  plschr(0, 0.85);
  for (std::size_t k = 0; k < series.size(); ++k) {
    const std::size_t s = series[k];
    const SeriesValues sv = series_values(r, s);
    const SweepEffect* e = find_effect(effects, p, s);
    std::vector<double> tops = sv.values;
    if (e)
      for (const auto& g : e->groups)
        if (g.summary.n > 1) tops.push_back(g.summary.mean + g.summary.sd);
    double x0 = 0, x1 = 0;
    panel_frame(k, series.size(), x0, x1);
    plvpor(x0, x1, 0.27, 0.86);
    const double top = y_top(tops);
    plwind(ax.lo, ax.hi, 0.0, top);

    // Unit medians, spread around their level.
    std::vector<std::vector<double>> by_level(param.levels.size());
    for (std::size_t i = 0; i < sv.values.size(); ++i)
      by_level[static_cast<std::size_t>(r.cells[r.units[sv.units[i]].cell][p].level)].push_back(sv.values[i]);
    plcol0(kLightGrey);
    for (std::size_t l = 0; l < by_level.size(); ++l) {
      std::vector<PLFLT> xs, ys;
      for (std::size_t i = 0; i < by_level[l].size(); ++i) {
        xs.push_back(ax.x[l] - 2.5 * dx + dx * spread(i, by_level[l].size()));
        ys.push_back(by_level[l][i]);
      }
      dots(xs, ys, ax.hi - ax.lo, top);
    }
    if (e) {
      const int colour = series_colour(k);
      std::vector<PLFLT> mx, med, q1, q3;
      for (std::size_t l = 0; l < e->groups.size(); ++l) {
        const Summary& g = e->groups[l].summary;
        if (g.n == 0) continue;
        mx.push_back(ax.x[l]);
        med.push_back(g.median);
        q1.push_back(g.q1);
        q3.push_back(g.q3);
      }
      // IQR: a band between the levels on a numeric axis, a bar per category.
      plcol0(kTranslucentBase + colour);
      if (ax.numeric && mx.size() >= 2) {
        std::vector<PLFLT> bx(mx.begin(), mx.end()), by(q3.begin(), q3.end());
        for (std::size_t i = mx.size(); i-- > 0;) {
          bx.push_back(mx[i]);
          by.push_back(q1[i]);
        }
        plfill(static_cast<PLINT>(bx.size()), bx.data(), by.data());
      } else {
        for (std::size_t i = 0; i < mx.size(); ++i) {
          const PLFLT rx[4] = {mx[i] - 1.5 * dx, mx[i] + 1.5 * dx, mx[i] + 1.5 * dx, mx[i] - 1.5 * dx};
          const PLFLT ry[4] = {q1[i], q1[i], q3[i], q3[i]};
          plfill(4, rx, ry);
        }
      }
      plcol0(colour);
      plwidth(2.5);
      if (ax.numeric && mx.size() >= 2) plline(static_cast<PLINT>(mx.size()), mx.data(), med.data());
      plwidth(1.0);
      plpoin(static_cast<PLINT>(mx.size()), mx.data(), med.data(), kDotSymbol);
      // Mean ± SD, beside the median.
      plcol0(kBlack);
      for (std::size_t l = 0; l < e->groups.size(); ++l) {
        const Summary& g = e->groups[l].summary;
        if (g.n == 0) continue;
        const PLFLT xm[1] = {ax.x[l] + 2.5 * dx}, ym[1] = {g.mean};
        plpoin(1, xm, ym, kMeanSymbol);
        if (g.n > 1 && std::isfinite(g.sd)) {
          const PLFLT lo[1] = {std::max(0.0, g.mean - g.sd)}, hi[1] = {g.mean + g.sd};
          plerry(1, xm, lo, hi);
        }
      }
    }
    plcol0(kBlack);
    if (ax.numeric) {
      plbox(ax.log ? "bcnstl" : "bcnst", 0, 0, "bcnstv", 0, 0);
    } else {
      plbox("bc", 0, 0, "bcnstv", 0, 0);
      for (std::size_t l = 0; l < param.levels.size(); ++l)
        plmtex("b", 1.3, (ax.x[l] - ax.lo) / (ax.hi - ax.lo), 0.5, param.levels[l].c_str());
    }
    plmtex("t", 0.8, 0.5, 0.5, fmt::format("{} error", to_string(r.series[s].component)).c_str());
    plmtex("b", 2.6, 0.5, 0.5, param.key.c_str());
    if (k == 0) plmtex("l", 3.2, 0.5, 0.5, "unit median |error| (°)");
    if (e) {
      plschr(0, 0.7);
      plmtex("b", 5.6, 0.5, 0.5,
             e->computed ? fmt::format("Kruskal–Wallis p = {}, ε² = {:.3f}", format_sweep_p(e->p), e->effect).c_str()
                         : "Kruskal–Wallis: not computed");
      plschr(0, 0.85);
    }
  }
  plvpor(0, 1, 0, 1);
  plwind(0, 1, 0, 1);
  plschr(0, 1.0);
  plptex(0.5, 0.95, 1, 0, 0.5, title.c_str());
  return page.finish(id);
}

std::string scatter_svg(const std::string& id, const std::string& title, const SweepResults& r,
                        const std::vector<SweepEffect>& effects, std::size_t p,
                        const std::vector<std::size_t>& series) {
  const SweepParameter& param = r.parameters[p];
  SvgPage page(kPanelFigureWidth, kPanelFigureHeight);
  plschr(0, 0.85);
  const double pad = 0.04 * std::max(param.hi - param.lo, 1e-12);
  for (std::size_t k = 0; k < series.size(); ++k) {
    const std::size_t s = series[k];
    const SeriesValues sv = series_values(r, s);
    std::vector<double> x;
    for (std::size_t u : sv.units) x.push_back(r.cells[r.units[u].cell][p].value);
    double x0 = 0, x1 = 0;
    panel_frame(k, series.size(), x0, x1);
    plvpor(x0, x1, 0.27, 0.86);
    const double top = y_top(sv.values);
    plwind(param.lo - pad, param.hi + pad, 0.0, top);
    plcol0(kGrey);
    dots(x, sv.values, param.hi - param.lo + 2 * pad, top);
    const std::size_t window = std::max(kRunningMedianMinUnits, x.size() / kRunningMedianFraction);
    const auto rm = running_median(x, sv.values, window);
    std::vector<PLFLT> rx, ry;
    for (const auto& [a, b] : rm) {
      rx.push_back(a);
      ry.push_back(b);
    }
    plcol0(series_colour(k));
    plwidth(2.5);
    if (rx.size() >= 2) plline(static_cast<PLINT>(rx.size()), rx.data(), ry.data());
    plwidth(1.0);
    plcol0(kBlack);
    plbox("bcnst", 0, 0, "bcnstv", 0, 0);
    plmtex("t", 0.8, 0.5, 0.5, fmt::format("{} error", to_string(r.series[s].component)).c_str());
    plmtex("b", 2.6, 0.5, 0.5, fmt::format("{} (drawn)", param.key).c_str());
    if (k == 0) plmtex("l", 3.2, 0.5, 0.5, "unit median |error| (°)");
    if (const SweepEffect* e = find_effect(effects, p, s)) {
      plschr(0, 0.7);
      plmtex("b", 5.6, 0.5, 0.5,
             e->computed ? fmt::format("Spearman ρ = {:.3f}, p = {}", e->statistic, format_sweep_p(e->p)).c_str()
                         : "Spearman: not computed");
      plschr(0, 0.85);
    }
  }
  plvpor(0, 1, 0, 1);
  plwind(0, 1, 0, 1);
  plschr(0, 1.0);
  plptex(0.5, 0.95, 1, 0, 0.5, title.c_str());
  return page.finish(id);
}

std::string heat_svg(const std::string& id, const std::string& title, const SweepParameter& a, const SweepParameter& b,
                     const std::vector<std::vector<double>>& median) {
  SvgPage page(kHeatWidth, kHeatHeight);
  // Sequential colour map for the cells: light yellow (low) to dark blue (high).
  const PLFLT pos[2] = {0.0, 1.0}, red[2] = {1.0, 0.03}, green[2] = {0.97, 0.19}, blue[2] = {0.80, 0.42};
  plscmap1n(256);
  plscmap1l(1, 2, pos, red, green, blue, nullptr);
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (const auto& row : median)
    for (double v : row)
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
      }
  const double range = hi > lo ? hi - lo : 1.0;
  plschr(0, 0.85);
  plvpor(0.22, 0.95, 0.2, 0.86);
  const double nx = static_cast<double>(a.levels.size()), ny = static_cast<double>(b.levels.size());
  plwind(0, nx, 0, ny);
  for (std::size_t i = 0; i < a.levels.size(); ++i)
    for (std::size_t jj = 0; jj < b.levels.size(); ++jj) {
      const double v = median[i][jj];
      const double xi = static_cast<double>(i), yj = static_cast<double>(jj);
      const PLFLT rx[4] = {xi, xi + 1, xi + 1, xi}, ry[4] = {yj, yj, yj + 1, yj + 1};
      const double t = std::isfinite(v) ? (v - lo) / range : 0.0;
      if (std::isfinite(v)) {
        plcol1(t);
      } else {
        plcol0(kLightGrey);
      }
      plfill(4, rx, ry);
      plcol0(t > 0.55 ? 0 : kBlack);  // white text on dark cells
      plptex(xi + 0.5, yj + 0.5, 1, 0, 0.5, std::isfinite(v) ? fmt::format("{:.2f}°", v).c_str() : "—");
    }
  plcol0(kBlack);
  plbox("bc", 0, 0, "bc", 0, 0);
  for (std::size_t i = 0; i < a.levels.size(); ++i)
    plmtex("b", 1.3, (static_cast<double>(i) + 0.5) / nx, 0.5, a.levels[i].c_str());
  for (std::size_t jj = 0; jj < b.levels.size(); ++jj)
    plmtex("lv", 0.8, (static_cast<double>(jj) + 0.5) / ny, 1.0, b.levels[jj].c_str());
  plmtex("b", 3.0, 0.5, 0.5, a.key.c_str());
  plmtex("t", 1.0, 0.5, 0.5, fmt::format("y: {}", b.key).c_str());
  plvpor(0, 1, 0, 1);
  plwind(0, 1, 0, 1);
  plschr(0, 1.0);
  plptex(0.5, 0.95, 1, 0, 0.5, title.c_str());
  return page.finish(id);
}

}  // namespace

std::string file_fragment(const std::string& key) {
  std::string out;
  for (char c : key) out += (std::isalnum(static_cast<unsigned char>(c)) || c == '_') ? c : '-';
  return out;
}

std::vector<std::pair<double, double>> running_median(const std::vector<double>& x, const std::vector<double>& y,
                                                      std::size_t window) {
  std::vector<std::size_t> order(x.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
  std::vector<std::pair<double, double>> out;
  const std::size_t half = window / 2;
  for (std::size_t k = 0; k < order.size(); ++k) {
    const std::size_t from = k >= half ? k - half : 0;
    const std::size_t to = std::min(order.size(), k + half + 1);
    std::vector<double> w;
    for (std::size_t i = from; i < to; ++i) w.push_back(y[order[i]]);
    out.emplace_back(x[order[k]], summarize(w).median);
  }
  return out;
}

std::vector<Figure> sweep_parameter_figures(const SweepResults& r, const std::vector<SweepEffect>& effects) {
  std::vector<Figure> figures;
  for (std::size_t p = 0; p < r.parameters.size(); ++p) {
    const SweepParameter& param = r.parameters[p];
    const bool scatter = param.kind == SweepParameterKind::random_numeric;
    for (const auto& [model, axis] : model_axes_of(r)) {
      Figure f;
      const std::string kind = scatter ? "scatter" : "level";
      f.id = fmt::format("fig-sweep-{}-{}-{}-{}", kind, file_fragment(param.key), model, axis);
      f.file_name = fmt::format("sweep_{}_{}_{}_{}.svg", kind, file_fragment(param.key), model, axis);
      f.title = fmt::format("{}: {}, {}", param.key, model_label(model), axis_label(axis));
      if (scatter) {
        f.caption = fmt::format(
            "Median absolute error of each unit (one phantom study; grey dots) against its drawn {}, with a running "
            "median (line) of max({}, n/{}) units; one panel per component. Spearman ρ and its p-value under each "
            "panel.",
            param.key, kRunningMedianMinUnits, kRunningMedianFraction);
        f.svg = scatter_svg(f.id, f.title, r, effects, p, series_of(r, model, axis));
      } else {
        f.caption = fmt::format(
            "Median absolute error of each unit (one phantom study; grey dots) per level of {}: median of the units "
            "(coloured {}), IQR (shaded), mean ± SD (black + and whiskers); one panel per component; levels {}. "
            "Kruskal–Wallis p (pooled over the other parameters) and ε² under each panel.",
            param.key, param.numeric ? "line" : "dots",
            param.numeric ? (level_axis(param).log ? "on a log10 axis" : "on a numeric axis") : "as categories");
        f.svg = level_svg(f.id, f.title, r, effects, p, series_of(r, model, axis));
      }
      figures.push_back(std::move(f));
    }
  }
  return figures;
}

std::vector<Figure> sweep_heat_maps(const SweepResults& r) {
  std::vector<Figure> figures;
  std::vector<std::size_t> grid;
  for (std::size_t p = 0; p < r.parameters.size(); ++p)
    if (r.parameters[p].kind == SweepParameterKind::grid) grid.push_back(p);
  for (std::size_t i = 0; i < grid.size(); ++i)
    for (std::size_t j = i + 1; j < grid.size(); ++j) {
      const SweepParameter& a = r.parameters[grid[i]];
      const SweepParameter& b = r.parameters[grid[j]];
      for (std::size_t s = 0; s < r.series.size(); ++s) {
        if (r.series[s].component != Component::total) continue;
        std::vector<std::vector<std::vector<double>>> cells(a.levels.size(),
                                                            std::vector<std::vector<double>>(b.levels.size()));
        const SeriesValues sv = series_values(r, s);
        for (std::size_t k = 0; k < sv.values.size(); ++k) {
          const auto& cell = r.cells[r.units[sv.units[k]].cell];
          cells[static_cast<std::size_t>(cell[grid[i]].level)][static_cast<std::size_t>(cell[grid[j]].level)].push_back(
              sv.values[k]);
        }
        std::vector<std::vector<double>> median(a.levels.size(), std::vector<double>(b.levels.size()));
        for (std::size_t x = 0; x < a.levels.size(); ++x)
          for (std::size_t y = 0; y < b.levels.size(); ++y) median[x][y] = summarize(cells[x][y]).median;
        Figure f;
        const std::string& model = r.series[s].model;
        const std::string& axis = r.series[s].axis;
        f.id = fmt::format("fig-sweep-heat-{}-{}-{}-{}", file_fragment(a.key), file_fragment(b.key), model, axis);
        f.file_name =
            fmt::format("sweep_heat_{}_{}_{}_{}.svg", file_fragment(a.key), file_fragment(b.key), model, axis);
        f.title = fmt::format("{} × {}: {}, {}", a.key, b.key, model_label(model), axis_label(axis));
        f.caption = fmt::format(
            "Median over units of the unit median absolute error (total angle, degrees) per level pair of {} (x) "
            "and {} (y), pooled over the other parameters: where the effect of one parameter depends on the "
            "other's level, rows or columns do not change in parallel.",
            a.key, b.key);
        f.svg = heat_svg(f.id, f.title, a, b, median);
        figures.push_back(std::move(f));
      }
    }
  return figures;
}

}  // namespace imualign::report
