#include "imualign/report/sweep_report.h"

#include <fmt/format.h>

#include <cmath>

#include "imualign/core/error.h"
#include "imualign/io/tables/atomic_output.h"
#include "imualign/report/report_table.h"
#include "imualign/report/sweep_figures.h"

namespace imualign::report {
namespace {

std::string deg(double v) {
  return std::isfinite(v) ? fmt::format("{:.2f}", v) : "—";
}

std::string fixed_num(double v, int decimals) {
  return std::isfinite(v) ? fmt::format("{:.{}f}", v, decimals) : "—";
}

std::string effect_key(const SweepEffect& e, const std::string& field) {
  return fmt::format("effect:{}:{}:{}:{}:{}", e.key, e.model, e.axis, to_string(e.component), field);
}

std::string test_name(const SweepEffect& e) {
  return e.kind == SweepParameterKind::random_numeric ? "Spearman ρ" : "Kruskal–Wallis H";
}

std::string measure_label(const SweepEffect& e) {
  return e.effect_measure == "abs_rho" ? "|ρ|" : "ε²";
}

std::string range_text(const SweepEffect& e) {
  if (!std::isfinite(e.median_low)) return "—";
  return fmt::format("{} ({}) – {} ({})", deg(e.median_low), e.group_low, deg(e.median_high), e.group_high);
}

Table largest_effects_table(const std::vector<SweepEffect>& ranked, std::size_t top) {
  Table t;
  t.id = "largest-effects";
  t.title = "Largest effects";
  t.intro = fmt::format(
      "The {} strongest of {} parameter × model × axis × component effects, ranked by the share of rank variance "
      "the parameter explains (ε² for Kruskal–Wallis, ρ² for Spearman). Effect = ε² or |ρ|; p Holm-adjusted across "
      "the parameters of one model × axis × component; group medians = the lowest and highest median of the unit "
      "medians over the parameter's levels (for a random number: the lower and upper half of its draws). All rows: "
      "sweep-effects.csv.",
      std::min(top, ranked.size()), ranked.size());
  t.header = {"#",
              "Parameter",
              "Model",
              "Axis",
              "Component",
              "Test",
              "Statistic",
              "p",
              "p (Holm)",
              "Effect",
              "Group medians (°): lowest – highest",
              "Units"};
  std::size_t i = 0;
  for (const SweepEffect& e : ranked) {
    if (i >= top || !e.computed) break;
    ++i;
    t.rows.push_back({{std::to_string(i), "", "", ""},
                      {e.key, fmt::format("rank:{}", i), "", ""},
                      {model_label(e.model), "", "", ""},
                      {axis_label(e.axis), "", "", ""},
                      {to_string(e.component), "", "", ""},
                      {test_name(e), "", "", ""},
                      {fixed_num(e.statistic, 3), effect_key(e, "statistic"), "", ""},
                      {format_sweep_p(e.p), effect_key(e, "p"), "", ""},
                      {format_sweep_p(e.p_adjusted), effect_key(e, "p_adjusted"), "", ""},
                      {fmt::format("{} = {}", measure_label(e), fixed_num(e.effect, 3)), effect_key(e, "effect"), "", ""},
                      {range_text(e), effect_key(e, "median_range"), "", ""},
                      {std::to_string(e.n_units), effect_key(e, "n_units"), "", ""}});
  }
  return t;
}

Table plan_table(const SweepResults& r) {
  Table t;
  t.id = "plan";
  t.title = "The sweep";
  t.intro = "From sweep.json beside sweep.csv: enough to trace this report back to its sweep and rerun any unit.";
  t.header = {"Item", "Value"};
  auto row = [&](const std::string& item, const std::string& value, const std::string& key = "") {
    t.rows.push_back({{item, "", "", ""}, {value, key, "", ""}});
  };
  row("sweep file", r.sweep_file);
  row("plan hash", r.plan_hash, "plan:plan_hash");
  row("base preset", r.preset);
  row("sweep seed", std::to_string(r.seed), "plan:seed");
  row("seeding", r.seeding == "common" ? "common (replicate r of every cell shares its seed)"
                                       : "per_unit (every unit its own seed)");
  std::string models;
  for (const std::string& m : r.models) models += (models.empty() ? "" : ", ") + m;
  row("models", models);
  row("cells", std::to_string(r.cell_count), "plan:cells");
  row("replicates per cell", std::to_string(r.replicates), "plan:replicates");
  if (r.random_count > 0) row("random draws per grid combination", std::to_string(r.random_count));
  row("units (phantom studies) in the plan", std::to_string(r.unit_count), "plan:unit_count");
  row("units in sweep.csv", std::to_string(r.units.size()), "plan:units");
  row("rows of sweep.csv", std::to_string(r.rows), "plan:rows");
  std::size_t trials = 0;
  for (const SweepUnitResult& u : r.units) trials += u.trials;
  row("phantom trials", std::to_string(trials), "plan:trials");
  row("rows whose model did not converge (included)", std::to_string(r.unconverged_rows), "plan:unconverged");
  row("status", r.status + (r.shard_count > 1 ? fmt::format(", shard {}/{}", r.shard_index, r.shard_count) : ""));
  row("time taken",
      r.elapsed_s ? fmt::format("{:.1f} s", *r.elapsed_s) : "not recorded (sweep.json of an older imualign)");
  for (const auto& [key, value] : r.fixed) row("fixed: " + key, value);
  for (const SweepParameter& p : r.parameters) {
    std::string levels;
    if (p.kind == SweepParameterKind::random_numeric) {
      levels = fmt::format("uniform on [{}, {}]", p.lo, p.hi);
    } else {
      for (const std::string& l : p.levels) levels += (levels.empty() ? "" : ", ") + l;
      if (p.kind == SweepParameterKind::random_choice) levels = "uniform choice of " + levels;
    }
    row(fmt::format("swept ({}): {}", to_string(p.kind), p.key), levels);
  }
  return t;
}

Table cell_table(const SweepResults& r) {
  Table t;
  t.id = "cells";
  t.title = "Cells";
  t.intro = "Every cell of the plan with its parameter values (sweep.json) and the units of it found in sweep.csv.";
  t.header = {"Cell"};
  for (const SweepParameter& p : r.parameters) t.header.push_back(p.key);
  t.header.push_back("Units");
  std::vector<std::size_t> units_of(r.cell_count, 0);
  for (const SweepUnitResult& u : r.units) ++units_of[u.cell];
  for (std::size_t c = 0; c < r.cell_count; ++c) {
    std::vector<Cell> row{{std::to_string(c), "", "", ""}};
    for (std::size_t p = 0; p < r.parameters.size(); ++p) {
      const SweepCellValue& v = r.cells[c][p];
      row.push_back({r.parameters[p].kind == SweepParameterKind::random_numeric
                         ? fmt::format("{:.4g}", v.value)
                         : r.parameters[p].levels[static_cast<std::size_t>(v.level)],
                     "", "", ""});
    }
    row.push_back({fmt::format("{} of {}", units_of[c], r.replicates), fmt::format("cell:{}:units", c), "", ""});
    t.rows.push_back(std::move(row));
  }
  return t;
}

Table levels_table(const SweepResults& r, const std::vector<SweepEffect>& effects, std::size_t p) {
  const SweepParameter& param = r.parameters[p];
  Table t;
  t.id = "levels-" + file_fragment(param.key);
  t.title = fmt::format("{}: unit medians per {}", param.key,
                        param.kind == SweepParameterKind::random_numeric ? "half of the draws" : "level");
  t.intro = param.kind == SweepParameterKind::random_numeric
                ? "Units split at the median drawn value (lower half: the floor(n/2) smallest draws); per half, the "
                  "median [IQR] and mean ± SD of the units' median absolute errors (degrees). The test (Spearman ρ) "
                  "uses every drawn value."
                : "Per level, the median [IQR] and mean ± SD of the units' median absolute errors (degrees), pooled "
                  "over the other parameters' levels.";
  t.header = {"Model",        "Axis",
              "Component",    param.kind == SweepParameterKind::random_numeric ? "Draws" : "Level",
              "Units",        "Median [IQR] (°)",
              "Mean ± SD (°)"};
  for (const SweepEffect& e : effects) {
    if (e.parameter != p) continue;
    for (const SweepGroupSummary& g : e.groups) {
      const std::string base =
          fmt::format("level:{}:{}:{}:{}:{}", e.key, e.model, e.axis, to_string(e.component), g.label);
      const Summary& s = g.summary;
      const std::string label = param.kind == SweepParameterKind::random_numeric
                                    ? fmt::format("{} (median draw {:.4g})", g.label, g.value)
                                    : g.label;
      t.rows.push_back(
          {{model_label(e.model), "", "", ""},
           {axis_label(e.axis), "", "", ""},
           {to_string(e.component), "", "", ""},
           {label, "", "", ""},
           {std::to_string(s.n), base + ":n", "", ""},
           {s.n ? fmt::format("{} [{}, {}]", deg(s.median), deg(s.q1), deg(s.q3)) : "—", base + ":median_iqr", "", ""},
           {s.n ? fmt::format("{} ± {}", deg(s.mean), s.n > 1 ? deg(s.sd) : "n/a") : "—", base + ":mean_sd", "", ""}});
    }
  }
  return t;
}

Table tests_table(const std::vector<SweepEffect>& effects) {
  Table t;
  t.id = "tests";
  t.title = "Tests per parameter";
  t.intro =
      "Every parameter × model × axis × component, on unit medians. Pooled: Kruskal–Wallis across the levels, "
      "pooled over the other parameters (grid and random choices), or Spearman ρ against the drawn value (random "
      "numbers). Stratified: Kruskal–Wallis within each combination of the other grid parameters' levels, H and df "
      "summed (strata with fewer than 2 units per level are left out). p Holm-adjusted across the parameters of one "
      "model × axis × component, pooled and stratified families separately.";
  t.header = {"Parameter",
              "Model",
              "Axis",
              "Component",
              "Units",
              "Test",
              "Statistic",
              "df",
              "p",
              "p (Holm)",
              "Effect",
              "Stratified H (df)",
              "Stratified p",
              "Stratified p (Holm)",
              "Method"};
  for (const SweepEffect& e : effects) {
    t.rows.push_back(
        {{e.key, "", "", ""},
         {model_label(e.model), "", "", ""},
         {axis_label(e.axis), "", "", ""},
         {to_string(e.component), "", "", ""},
         {std::to_string(e.n_units), "", "", ""},
         {test_name(e), "", "", ""},
         {fixed_num(e.statistic, 3), effect_key(e, "statistic"), "", ""},
         {fixed_num(e.df, 0), "", "", ""},
         {format_sweep_p(e.p), effect_key(e, "p"), "", ""},
         {format_sweep_p(e.p_adjusted), effect_key(e, "p_adjusted"), "", ""},
         {e.computed ? fmt::format("{} = {}", measure_label(e), fixed_num(e.effect, 3)) : "—", effect_key(e, "effect"), "",
          ""},
         {e.stratified_computed ? fmt::format("{} ({})", fixed_num(e.stratified_h, 3), fixed_num(e.stratified_df, 0)) : "—",
          effect_key(e, "stratified_h"), "", ""},
         {format_sweep_p(e.stratified_p), effect_key(e, "stratified_p"), "", ""},
         {format_sweep_p(e.stratified_p_adjusted), effect_key(e, "stratified_p_adjusted"), "", ""},
         {e.computed ? e.method : "not computed: " + e.method, "", e.stratified_method, ""}});
  }
  return t;
}

constexpr const char* kObservationNote =
    "Unit of observation: one phantom study (a unit = one cell × one replicate). For each model × axis × component, a "
    "unit contributes one value, the median absolute error over its windows; the windows of one phantom study share "
    "its specimen and noise and are not independent, so they are never treated as a sample. The replicates of a cell "
    "(and, pooled, the cells of the other parameters' levels) are the sample. Windows whose model did not converge "
    "are included, as in the study report.";

constexpr const char* kClaims =
    "What the statistics claim: a small p says that the unit medians are not exchangeable across the levels of the "
    "parameter (Kruskal–Wallis) or are monotonically associated with its drawn value (Spearman), in this simulated "
    "phantom, for this base preset and the ranges swept. ε² and ρ² say how much of the rank variation of the unit "
    "medians the parameter accounts for; the group medians say by how many degrees. What they do not claim: "
    "anything beyond the phantom (a sweep is a simulation study, not a validation in specimens); anything about "
    "levels not swept (no interpolation or extrapolation); that a parameter with a large p has no effect (few "
    "replicates have little power); or that effects add up — the pooled tests average over the other parameters, "
    "so look at the stratified tests and the heat maps for interactions. Holm adjustment controls the family-wise "
    "error within one model × axis × component only; with many series, some small p-values arise by chance.";

std::string folder_label(const std::filesystem::path& dir) {
  std::filesystem::path p = dir.lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p.filename().string();
}

}  // namespace

void SweepReportOptions::validate() const {
  require(top_effects >= 1, "sweep report: top_effects must be at least 1");
}

SweepReportFiles write_sweep_report(const std::filesystem::path& sweep_dir, const SweepReportOptions& options) {
  options.validate();
  const SweepResults r = read_sweep_results(sweep_dir);
  const std::vector<SweepEffect> effects = sweep_effects(r);
  std::vector<SweepEffect> ranked;
  for (std::size_t i : rank_effects(effects)) ranked.push_back(effects[i]);

  std::vector<Table> tables{largest_effects_table(ranked, options.top_effects), plan_table(r)};
  for (std::size_t p = 0; p < r.parameters.size(); ++p) tables.push_back(levels_table(r, effects, p));
  tables.push_back(tests_table(effects));
  tables.push_back(cell_table(r));

  std::vector<Figure> figures = sweep_parameter_figures(r, effects);
  const std::size_t parameter_figures = figures.size();
  for (Figure& f : sweep_heat_maps(r)) figures.push_back(std::move(f));

  std::vector<std::string> notes{kObservationNote};
  if (r.status != "complete" || r.units.size() < r.unit_count)
    notes.push_back(fmt::format("This sweep is {}: {} of its {} units are in sweep.csv{}; the report covers those.",
                                r.status, r.units.size(), r.unit_count,
                                r.shard_count > 1 ? fmt::format(" (shard {}/{})", r.shard_index, r.shard_count) : ""));
  if (r.parameters.empty())
    notes.push_back(
        "The sweep varies no parameter (every grid key has one level and there is no random section): "
        "there are no effects to test.");

  const std::string label = folder_label(sweep_dir);
  std::string html =
      "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n"
      "<title>" +
      escape_xml(options.title) + "</title>\n<style>" + kReportCss + "</style>\n</head>\n<body>\n";
  html += "<h1>" + escape_xml(options.title) + "</h1>\n";
  html += fmt::format("<p>Sweep folder: <code>{}</code>, sweep file <code>{}</code>, plan {}; {} units, {} rows.</p>\n",
                      escape_xml(label), escape_xml(r.sweep_file), escape_xml(r.plan_hash), r.units.size(), r.rows);
  std::string md = fmt::format("# {}\n\nSweep folder: `{}`, sweep file `{}`, plan {}; {} units, {} rows.\n\n",
                               options.title, label, r.sweep_file, r.plan_hash, r.units.size(), r.rows);
  for (const std::string& n : notes) {
    html += "<p class=\"note\">" + escape_xml(n) + "</p>\n";
    md += n + "\n\n";
  }
  html += "<nav><ul>";
  for (const Table& t : tables)
    html += fmt::format("<li><a href=\"#{}\">{}</a></li>", escape_xml(t.id), escape_xml(t.title));
  html +=
      "<li><a href=\"#figures\">Figures</a></li><li><a href=\"#interactions\">Interactions</a></li>"
      "<li><a href=\"#claims\">What the statistics claim</a></li></ul></nav>\n";
  for (const Table& t : tables) {
    html += html_table(t);
    md += md_table(t);
  }
  auto figure_html = [&](const Figure& f) {
    return fmt::format(
        "<figure id=\"{}\" class=\"{}\">\n{}\n<figcaption><b>{}</b>. {} (<a href=\"figures/{}\">figures/{}</a>)"
        "</figcaption>\n</figure>\n",
        escape_xml(f.id), f.file_name.rfind("sweep_heat_", 0) == 0 ? "heat" : "wide", inline_svg(f.svg),
        escape_xml(f.title), escape_xml(f.caption), escape_xml(f.file_name), escape_xml(f.file_name));
  };
  auto figure_md = [](const Figure& f) {
    return fmt::format("![{}](figures/{})\n\n*{}.* {}\n\n", f.title, f.file_name, f.title, f.caption);
  };
  html += "<section id=\"figures\">\n<h2>Figures per parameter</h2>\n<div class=\"figures\">\n";
  md += "## Figures per parameter\n\n";
  for (std::size_t i = 0; i < parameter_figures; ++i) {
    html += figure_html(figures[i]);
    md += figure_md(figures[i]);
  }
  html += "</div>\n</section>\n<section id=\"interactions\">\n<h2>Interactions</h2>\n";
  md += "## Interactions\n\n";
  const std::string heat_intro =
      parameter_figures == figures.size()
          ? "Fewer than two grid parameters with two or more levels: no interaction heat maps."
          : "One heat map per pair of grid parameters and model × axis (total error): the median over units of the "
            "unit medians per level pair.";
  html += "<p>" + escape_xml(heat_intro) + "</p>\n<div class=\"figures\">\n";
  md += heat_intro + "\n\n";
  for (std::size_t i = parameter_figures; i < figures.size(); ++i) {
    html += figure_html(figures[i]);
    md += figure_md(figures[i]);
  }
  html += "</div>\n</section>\n";
  html += std::string("<section id=\"claims\">\n<h2>What the statistics claim</h2>\n<p>") + escape_xml(kClaims) +
          "</p>\n<p>" + escape_xml(kObservationNote) + "</p>\n</section>\n</body>\n</html>\n";
  md += std::string("## What the statistics claim\n\n") + kClaims + "\n";

  AtomicOutputBatch batch(sweep_dir);
  SweepReportFiles files;
  for (const Figure& f : figures) {
    batch.add("figures/" + f.file_name, f.svg);
    files.figures.push_back(sweep_dir / "figures" / f.file_name);
  }
  batch.add("sweep-effects.csv", sweep_effects_csv(effects));
  batch.add("sweep-summary.md", md);
  batch.add("sweep-report.html", html);
  batch.commit();
  files.report_html = sweep_dir / "sweep-report.html";
  files.summary_md = sweep_dir / "sweep-summary.md";
  files.effects_csv = sweep_dir / "sweep-effects.csv";
  files.effects = std::move(ranked);
  files.units = r.units.size();
  return files;
}

}  // namespace imualign::report
