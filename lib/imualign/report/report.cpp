#include "imualign/report/report.h"

#include <fmt/format.h>

#include <cmath>
#include <map>
#include <set>

#include "imualign/core/error.h"
#include "imualign/io/tables/atomic_output.h"
#include "imualign/report/descriptives.h"
#include "imualign/report/paper_values.h"
#include "imualign/report/report_table.h"
#include "imualign/report/angles_figure.h"
#include "imualign/report/trust_figure.h"
#include "imualign/report/results_tables.h"

namespace imualign::report {
namespace {

std::string mean_sd_text(const Summary& s) {
  if (s.n == 0) return "—";
  if (!std::isfinite(s.sd)) return fmt::format("{:.2f} ± n/a", s.mean);
  return fmt::format("{:.2f} ± {:.2f}", s.mean, s.sd);
}

std::string median_iqr_text(const Summary& s) {
  if (s.n == 0) return "—";
  return fmt::format("{:.2f} [{:.2f}, {:.2f}]", s.median, s.q1, s.q3);
}

std::string num(double v, int decimals = 2) {
  if (!std::isfinite(v)) return "n/a";
  return fmt::format("{:.{}f}", v, decimals);
}

std::string p_cell_text(double p) {
  if (!std::isfinite(p)) return "n/a";
  return p < 0.001 ? "< 0.001" : fmt::format("{:.3f}", p);
}

Cell p_cell(const StatRow* row, bool adjusted = false) {
  if (!row) return {"not tested", "", "", ""};
  const double p = adjusted ? row->p_adjusted : row->p;
  return {p_cell_text(p), fmt::format("stats:{}:{}", row->line, adjusted ? "p_adjusted" : "p"), "", ""};
}

Cell paper_cell(const PaperValues& paper, const std::string& key) {
  const PaperCell* c = paper.cell(key);
  if (!c) return {"—", "", "", ""};
  return {fmt::format("{:.2f} ± {:.2f}", c->mean_deg, c->sd_deg), "paper:" + key, c->source, ""};
}

Cell summary_cell(const std::vector<WindowRow>& windows, const GroupKey& g) {
  const Summary s = summarize(absolute_errors(windows, g));
  return {mean_sd_text(s), "desc:" + cell_key(g.model, g.axis, to_string(g.component), g.factor, g.level), "", ""};
}

// The comparison the paper reports next to a headline cell, as a stats.csv query.
std::pair<std::string, StatQuery> headline_comparison(const std::string& model, const std::string& axis, Component c) {
  if (c == Component::total) {
    if (model == "hinge_norm" || model == "hinge_rotation")
      return {"Eq. (2) vs Eq. (3)", {"mann_whitney", "", axis, "total", "", "hinge_norm", "hinge_rotation"}};
    return {"femur vs tibia axis", {"mann_whitney", model, "", "total", "", "femur_flexion", "tibia_rotation"}};
  }
  if (axis == "tibia_rotation")
    return {"frontal vs sagittal", {"mann_whitney", model, axis, "", "", "frontal", "sagittal"}};
  return {"frontal vs transverse", {"mann_whitney", model, axis, "", "", "frontal", "transverse"}};
}

std::vector<Component> components_of(const std::string& axis) {
  std::vector<Component> out{Component::total};
  for (Component c : plane_components(axis)) out.push_back(c);
  return out;
}

Table headline_table(const ResultsFolder& r, const PaperValues& paper) {
  Table t;
  t.id = "headline";
  t.title = "Headline: absolute errors over all windows";
  t.intro =
      "Absolute angular error of each estimated axis and of its plane components (degrees, mean ± SD over all "
      "windows of the model), with the Mann–Whitney U comparison the paper reports beside it and the paper's "
      "published values (Weygers et al. 2021, Section 3).";
  t.header = {"Model",      "Axis", "Component", "n", "Mean ± SD (°)", "Median [IQR] (°)", "Paper mean ± SD (°)",
              "Comparison", "p",    "Paper p"};
  const std::vector<StatRow> no_stats;
  const std::vector<StatRow>& stats = r.stats ? *r.stats : no_stats;
  for (const auto& [model, axis] : model_axes(r.windows)) {
    if (!is_paper_model_name(model)) continue;  // in the "beyond the paper" table
    for (Component c : components_of(axis)) {
      const GroupKey g{model, axis, c, "", ""};
      const Summary s = summarize(absolute_errors(r.windows, g));
      const std::string key = cell_key(model, axis, to_string(c));
      const auto [label, query] = headline_comparison(model, axis, c);
      const StatRow* row = find_stat(stats, query);
      const PaperComparison* pc = paper.comparison(key);
      t.rows.push_back({{model_label(model), "", "", ""},
                        {axis_label(axis), "", "", ""},
                        {to_string(c), "", "", ""},
                        {std::to_string(s.n), "n:" + key, "", ""},
                        {mean_sd_text(s), "desc:" + key, "", ""},
                        {median_iqr_text(s), "median:" + key, "", ""},
                        paper_cell(paper, key),
                        {label, "", "", ""},
                        p_cell(row),
                        pc ? Cell{"p " + pc->p, "", pc->source, ""} : Cell{"—", "", "", ""}});
    }
  }
  return t;
}

// The models beyond Weygers et al. 2021 (knee_2dof), apart from the paper's: same error summaries, no paper values.
// Empty (and left out of the report) when the study ran only the paper's models.
Table beyond_paper_table(const ResultsFolder& r) {
  Table t;
  t.id = "beyond-paper";
  t.title = "Beyond the paper: absolute errors of models not in Weygers et al. 2021";
  t.intro =
      "Models this tool adds to the paper's (opt-in through `models:` in study.yaml; docs/models.md): knee_2dof fits "
      "a femur flexion axis and a tibia rotation axis jointly (flexion + axial rotation). Absolute angular error of "
      "each estimated axis and of its plane components (degrees, over all windows of the model); the paper "
      "published no values for them.";
  t.header = {"Model", "Axis", "Component", "n", "Mean ± SD (°)", "Median [IQR] (°)", "Comparison", "p"};
  const std::vector<StatRow> no_stats;
  const std::vector<StatRow>& stats = r.stats ? *r.stats : no_stats;
  for (const auto& [model, axis] : model_axes(r.windows)) {
    if (is_paper_model_name(model)) continue;
    for (Component c : components_of(axis)) {
      const GroupKey g{model, axis, c, "", ""};
      const Summary s = summarize(absolute_errors(r.windows, g));
      const std::string key = cell_key(model, axis, to_string(c));
      const auto [label, query] = headline_comparison(model, axis, c);
      t.rows.push_back({{model_label(model), "", "", ""},
                        {axis_label(axis), "", "", ""},
                        {to_string(c), "", "", ""},
                        {std::to_string(s.n), "n:" + key, "", ""},
                        {mean_sd_text(s), "desc:" + key, "", ""},
                        {median_iqr_text(s), "median:" + key, "", ""},
                        {label, "", "", ""},
                        p_cell(find_stat(stats, query))});
    }
  }
  return t;
}

// The trust verdict per model and axis (docs/models.md, "Uncertainty and trust"): how many rows are of each
// word, and the median error of the `ok` rows against that of the others. Empty for a windows.csv without trust.
Table trust_table(const ResultsFolder& r) {
  Table t;
  t.id = "trust";
  t.title = "Trust: which estimates the data support";
  t.intro =
      "Each row of windows.csv carries a verdict from its uncertainty (axis_sd_deg), its residual against gyroscope "
      "noise (residual_ratio) and any second minimum: ok, weak_excitation, model_mismatch, ambiguous or no_motion, "
      "and inconsistent for an axis far from the study's consensus of the same model and bone "
      "(consensus_angle_deg); a window the pipeline could not fit (too few valid frames) is not_fitted. Rows without "
      "motion or not fitted "
      "have no axis and no error (rules and calibration on 200 phantom studies in docs/models.md). Median absolute "
      "error (degrees) of the ok rows and of the rest; a verdict the data bear out puts the large errors in the "
      "second group.";
  const std::vector<std::string> words = {"ok",           "weak_excitation", "model_mismatch", "ambiguous",
                                          "inconsistent", "no_motion",       "not_fitted"};
  t.header = {"Model", "Axis", "n"};
  for (const std::string& w : words) t.header.push_back(w);
  t.header.push_back("median error, ok (°)");
  t.header.push_back("median error, not ok (°)");
  t.header.push_back("median axis_sd_deg (°)");
  auto median = [](std::vector<double> v) -> std::string {
    if (v.empty()) return "—";
    std::sort(v.begin(), v.end());
    const std::size_t n = v.size();
    return fmt::format("{:.2f}", n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]));
  };
  for (const auto& [model, axis] : model_axes(r.windows)) {
    std::map<std::string, int> counts;
    std::vector<double> ok_err, other_err, sd;
    int n = 0;
    for (const WindowRow& w : r.windows) {
      if (w.model != model || w.axis != axis || w.trust.empty()) continue;
      ++n;
      ++counts[w.trust];
      if (w.err_deg) (w.trust == "ok" ? ok_err : other_err).push_back(*w.err_deg);
      if (w.axis_sd_deg) sd.push_back(*w.axis_sd_deg);
    }
    if (n == 0) continue;
    const std::string key = model + "/" + axis;
    std::vector<Cell> row = {{model_label(model), "", "", ""}, {axis_label(axis), "", "", ""},
                             {std::to_string(n), "trust-n:" + key, "", ""}};
    for (const std::string& w : words) row.push_back({std::to_string(counts[w]), "trust-" + w + ":" + key, "", ""});
    row.push_back({median(ok_err), "trust-ok-median:" + key, "", ""});
    row.push_back({median(other_err), "trust-other-median:" + key, "", ""});
    row.push_back({median(sd), "trust-sd-median:" + key, "", ""});
    t.rows.push_back(std::move(row));
  }
  return t;
}

std::vector<Table> breakdown_tables(const ResultsFolder& r, const PaperValues& paper) {
  std::vector<Table> tables;
  for (const auto& [model, axis] : model_axes(r.windows)) {
    Table t;
    t.id = fmt::format("breakdown-{}-{}", model, axis);
    t.title = fmt::format("By protocol factor: {}, {}", model_label(model), axis_label(axis));
    t.intro =
        "Absolute errors (degrees, mean ± SD) per level of each protocol factor, with the paper's values "
        "where its text gives them (the data behind Figs. 4 and 6).";
    t.header = {"Factor", "Level", "n"};
    const std::vector<Component> comps = components_of(axis);
    for (Component c : comps) {
      t.header.push_back(to_string(c) + " (°)");
      t.header.push_back("paper " + to_string(c) + " (°)");
    }
    for (const std::string& factor : protocol_factors()) {
      for (const std::string& level : factor_levels(r.windows, factor)) {
        const GroupKey total{model, axis, Component::total, factor, level};
        std::vector<Cell> row{{factor_label(factor), "", "", ""},
                              {level_label(factor, level), "", "", ""},
                              {std::to_string(absolute_errors(r.windows, total).size()),
                               "n:" + cell_key(model, axis, "total", factor, level), "", ""}};
        for (Component c : comps) {
          row.push_back(summary_cell(r.windows, {model, axis, c, factor, level}));
          row.push_back(paper_cell(paper, cell_key(model, axis, to_string(c), factor, level)));
        }
        t.rows.push_back(std::move(row));
      }
    }
    tables.push_back(std::move(t));
  }
  return tables;
}

Table kruskal_table(const ResultsFolder& r) {
  Table t;
  t.id = "kruskal-wallis";
  t.title = "Kruskal–Wallis tests per protocol factor";
  t.intro = "Tie-corrected H with df = k − 1 and χ² p-value, effect size ε² = H/(N − 1) (from stats.csv).";
  t.header = {"Model", "Axis", "Factor", "Component", "N", "H", "df", "p", "ε²", "p < α"};
  if (!r.stats) return t;
  for (const auto& [model, axis] : model_axes(r.windows))
    for (const std::string& factor : protocol_factors())
      for (Component c : components_of(axis)) {
        const StatRow* row = find_stat(*r.stats, {"kruskal_wallis", model, axis, to_string(c), factor, "", ""});
        if (!row) continue;
        const std::string k = fmt::format("stats:{}:", row->line);
        t.rows.push_back({{model_label(model), "", "", ""},
                          {axis_label(axis), "", "", ""},
                          {factor_label(factor), "", "", ""},
                          {to_string(c), "", "", ""},
                          {num(row->n_a, 0), "", "", ""},
                          {num(row->statistic), k + "statistic", "", ""},
                          {num(row->df, 0), "", "", ""},
                          p_cell(row),
                          {num(row->effect, 3), k + "effect", "", ""},
                          {row->significant ? "yes" : "no", "", "", row->significant ? "yes" : "no"}});
      }
  return t;
}

Table post_hoc_table(const ResultsFolder& r, const FindingsOptions& options) {
  Table t;
  t.id = "post-hoc";
  t.title = "Post hoc pairwise comparisons";
  t.intro = fmt::format(
      "Rows of stats.csv with test '{}' (Dunn's test, tie-corrected, Holm-adjusted p) and the Brown–Forsythe test "
      "of equal means (F*, Satterthwaite df) where stats.csv holds it; computed where the Kruskal–Wallis test "
      "was significant.",
      options.post_hoc_test);
  t.header = {"Test", "Model", "Axis", "Factor", "Component", "Groups", "Statistic", "p", "p adjusted"};
  if (!r.stats) return t;
  for (const StatRow& row : *r.stats) {
    if (row.test != options.post_hoc_test && row.test != "brown_forsythe_means") continue;
    t.rows.push_back({{row.test, "", "", ""},
                      {model_label(row.model), "", "", ""},
                      {axis_label(row.axis), "", "", ""},
                      {factor_label(row.factor), "", "", ""},
                      {row.component, "", "", ""},
                      {row.group_b.empty() ? row.group_a : row.group_a + " vs " + row.group_b, "", "", ""},
                      {num(row.statistic), fmt::format("stats:{}:statistic", row.line), "", ""},
                      p_cell(&row),
                      std::isfinite(row.p_adjusted) ? p_cell(&row, true) : Cell{"—", "", "", ""}});
  }
  return t;
}

Table findings_table(const std::vector<FindingResult>& findings, const FindingsOptions& options) {
  Table t;
  t.id = "paper-findings";
  t.title = "Paper findings";
  t.intro = fmt::format(
      "One row per finding of the paper's Results section. Reproduced = the difference of mean absolute errors "
      "points the paper's way and p < {} (with every post hoc pair p_adjusted < {} for a level singled out among "
      "three); for a 'no effect' finding, every p ≥ {}. See docs/report.md.",
      options.alpha, options.alpha, options.alpha);
  t.header = {"#", "Finding (paper's sentence)", "Paper", "This study", "p (this study)", "Reproduced", "Why not"};
  int i = 0;
  for (const FindingResult& f : findings) {
    t.rows.push_back({{std::to_string(++i), "", "", ""},
                      {f.sentence, "", f.source, ""},
                      {f.paper, "", "", ""},
                      {f.study, "finding:" + f.id + ":study", "", ""},
                      {f.p_text, "finding:" + f.id + ":p", "", ""},
                      {f.reproduced ? "yes" : "no", "finding:" + f.id + ":reproduced", "", f.reproduced ? "yes" : "no"},
                      {f.reason, "", "", ""}});
  }
  return t;
}

Table alignment_table(const ResultsFolder& r) {
  Table t;
  t.id = "alignment";
  t.title = "Sensor-to-cluster alignment quality";
  t.intro =
      "From alignment.csv: RMS residual of the angular-velocity fit (rad/s), gyroscope bias (rad/s) and the "
      "angle between each trial's rotation and the pooled one (degrees).";
  if (!r.alignment) {
    t.intro += " No alignment.csv in the results folder.";
    return t;
  }
  const TextTable& a = *r.alignment;
  const std::vector<std::string> wanted{"trial",  "trial_or_pooled", "bone",   "rms_rad_s",    "angle_to_pooled_deg",
                                        "bias_x", "bias_y",          "bias_z", "samples_used", "converged"};
  std::vector<int> cols;
  for (const std::string& w : wanted)
    if (const int c = a.column(w); c >= 0) {
      cols.push_back(c);
      t.header.push_back(w);
    }
  if (cols.empty())
    for (std::size_t c = 0; c < a.header.size(); ++c) {
      cols.push_back(static_cast<int>(c));
      t.header.push_back(a.header[c]);
    }
  for (const auto& row : a.rows) {
    std::vector<Cell> cells;
    for (int c : cols) {
      std::string v = row[static_cast<std::size_t>(c)];
      char* end = nullptr;
      const double d = std::strtod(v.c_str(), &end);
      if (!v.empty() && end && *end == '\0' && v.find_first_of(".eE") != std::string::npos)
        v = fmt::format("{:.4g}", d);
      cells.push_back({v, "", "", ""});
    }
    t.rows.push_back(std::move(cells));
  }
  return t;
}

Table flagged_table(const ResultsFolder& r) {
  Table t;
  t.id = "flagged";
  t.title = "Flagged windows";
  t.intro =
      "Windows flagged by the pipeline (run.json) and windows whose model did not converge (windows.csv); "
      "all are included in the tables above, as in the paper's analysis of all windows.";
  t.header = {"Trial", "Window", "Model", "Axis", "Reason"};
  auto field = [](const nlohmann::json& j, const char* k) -> std::string {
    if (!j.contains(k) || j[k].is_null()) return "";
    return j[k].is_string() ? j[k].get<std::string>() : j[k].dump();
  };
  if (r.run) {
    for (const char* key : {"flagged", "flagged_windows"})
      if (r.run->contains(key) && (*r.run)[key].is_array())
        for (const auto& f : (*r.run)[key])
          t.rows.push_back({{field(f, "trial"), "", "", ""},
                            {field(f, "window"), "", "", ""},
                            {field(f, "model"), "", "", ""},
                            {field(f, "axis"), "", "", ""},
                            {field(f, "reason"), "", "", ""}});
  }
  for (const WindowRow& w : r.windows)
    if (!w.converged)
      t.rows.push_back({{w.trial, "", "", ""},
                        {std::to_string(w.window), "", "", ""},
                        {w.model, "", "", ""},
                        {w.axis, "", "", ""},
                        {fmt::format("not converged (windows.csv line {})", w.line), "", "", ""}});
  return t;
}

// The IMU-only flexion against the optical Grood & Suntay flexion per trial (run.json `knee_angles`); empty
// without that key (knee-angle stage off, or a results folder from before it).
Table knee_angles_table(const ResultsFolder& r) {
  Table t;
  t.id = "knee-angles";
  t.title = "Knee angles: IMU-only against optical flexion";
  t.intro =
      "Per trial, the flexion of the IMU-only path (the two IMUs alone: Eq. (2) consensus axes, 6D orientations, "
      "heading from the hinge constraint) against the Grood & Suntay flexion of the optical frames, over the samples "
      "both have (angles.csv). Offset: mean of IMU-only minus optical; RMSE after removing it; Pearson r. \"As "
      "produced\" is the angle with the sign the IMU-only rule chose (the longer tail is flexion), which has nothing "
      "to go by on excitations that swing evenly; \"sign agrees\" says whether it chose the optical sign. \"Sign "
      "corrected\" takes the sign from the optical angle, which only a study with markers can.";
  t.header = {"Trial", "n", "sign agrees", "offset, as produced (°)", "RMSE, as produced (°)", "r, as produced",
              "offset, sign corrected (°)", "RMSE, sign corrected (°)", "r, sign corrected", "note"};
  if (!r.run || !r.run->contains("knee_angles") || !(*r.run)["knee_angles"].is_array()) return t;
  auto number = [](const nlohmann::json& j, const char* key, int decimals) -> std::string {
    return j.contains(key) && j[key].is_number() ? fmt::format("{:.{}f}", j[key].get<double>(), decimals) : "—";
  };
  for (const auto& row : (*r.run)["knee_angles"]) {
    if (!row.is_object() || !row.contains("as_produced") || !row.contains("sign_corrected")) continue;
    const std::string trial = row.value("trial", std::string("?"));
    const auto& a = row["as_produced"];
    const auto& c = row["sign_corrected"];
    t.rows.push_back({{trial, "", "", ""},
                      {a.contains("samples") ? a["samples"].dump() : "—", "angles-n:" + trial, "", ""},
                      {row.value("sign_agrees", false) ? "yes" : "no", "angles-sign:" + trial, "", ""},
                      {number(a, "offset_deg", 2), "", "", ""},
                      {number(a, "rmse_deg", 2), "angles-rmse:" + trial, "", ""},
                      {number(a, "correlation", 4), "angles-r:" + trial, "", ""},
                      {number(c, "offset_deg", 2), "", "", ""},
                      {number(c, "rmse_deg", 2), "angles-rmse-corrected:" + trial, "", ""},
                      {number(c, "correlation", 4), "angles-r-corrected:" + trial, "", ""},
                      {row.value("note", std::string()), "", "", ""}});
  }
  return t;
}

Table timing_table(const ResultsFolder& r) {
  Table t;
  t.id = "timing";
  t.title = "Run: versions and timing";
  t.header = {"Item", "Value"};
  if (!r.run) {
    t.intro = "No run.json in the results folder.";
    return t;
  }
  if (r.run->contains("versions") && (*r.run)["versions"].is_object())
    for (const auto& [k, v] : (*r.run)["versions"].items())
      t.rows.push_back({{"version: " + k, "", "", ""}, {v.is_string() ? v.get<std::string>() : v.dump(), "", "", ""}});
  if (r.run->contains("timing") && (*r.run)["timing"].is_array())
    for (const auto& s : (*r.run)["timing"])
      if (s.contains("stage") && s.contains("seconds") && s["seconds"].is_number())
        t.rows.push_back({{"time: " + s["stage"].get<std::string>(), "", "", ""},
                          {fmt::format("{:.3f} s", s["seconds"].get<double>()), "", "", ""}});
  if (r.run->contains("windows")) t.rows.push_back({{"windows", "", "", ""}, {(*r.run)["windows"].dump(), "", "", ""}});
  return t;
}

// Differences between descriptives.csv (from the stats stage) and the report's own numbers from windows.csv.
// Marker-free studies: each trial's consensus axis per model and bone (consensus.csv), with its spread over the
// windows and its agreement with Eq. (2)'s.
Table consensus_table(const ResultsFolder& r) {
  Table t;
  t.id = "consensus";
  t.title = "Consensus axes per trial (IMU only)";
  t.intro =
      "From consensus.csv: the robust combination (sign-free geometric median) of the windows' axes, in the sensor "
      "frame of its bone; of the windows whose verdict is ok, else of the identifiable ones (trusted = no). Spread: "
      "median and 90th-percentile angle of the windows to it (degrees); agreement: angle to Eq. (2)'s consensus "
      "(degrees). Without markers there is no truth to give errors against.";
  if (!r.consensus) {
    t.intro += " No consensus.csv in the results folder.";
    return t;
  }
  const TextTable& c = *r.consensus;
  t.header = {"Trial", "Model", "Axis", "axis in sensor frame", "windows (ok)", "trusted", "spread median (°)",
              "spread p90 (°)", "agreement with Eq. (2) (°)"};
  const auto cell = [&](const std::vector<std::string>& row, const char* name) -> std::string {
    const int k = c.column(name);
    return k >= 0 ? row[static_cast<std::size_t>(k)] : std::string();
  };
  const auto number = [](const std::string& v) {
    if (v.empty()) return std::string("—");
    char* end = nullptr;
    const double d = std::strtod(v.c_str(), &end);
    return end && *end == '\0' ? fmt::format("{:.2f}", d) : v;
  };
  for (const auto& row : c.rows) {
    const std::string key = cell(row, "trial") + "/" + cell(row, "model") + "/" + cell(row, "axis");
    const std::string x = cell(row, "sensor_x"), y = cell(row, "sensor_y"), z = cell(row, "sensor_z");
    const std::string axis = x.empty() ? "—" : fmt::format("({}, {}, {})", number(x), number(y), number(z));
    t.rows.push_back({{cell(row, "trial"), "", "", ""},
                      {model_label(cell(row, "model")), "", "", ""},
                      {axis_label(cell(row, "axis")), "", "", ""},
                      {axis, "consensus-axis:" + key, "", ""},
                      {cell(row, "windows_used") + " (" + cell(row, "windows_ok") + ")", "", "", ""},
                      {cell(row, "trusted") == "1" ? "yes" : "no", "consensus-trusted:" + key, "", ""},
                      {number(cell(row, "spread_median_deg")), "consensus-spread:" + key, "", ""},
                      {number(cell(row, "spread_p90_deg")), "", "", ""},
                      {number(cell(row, "agreement_with_hinge_norm_deg")), "consensus-agreement:" + key, "", ""}});
  }
  return t;
}

// Marker-free studies: the IMU-only path's decisions per trial (run.json `imu_only`).
Table imu_only_table(const ResultsFolder& r) {
  Table t;
  t.id = "imu-only";
  t.title = "IMU-only decisions per trial";
  t.intro =
      "The tibia axis's sign against the femur's is the one whose relative orientation leaves the smaller off-axis "
      "relative rate (\"residual\"), or the one whose flexion stays on one side of the first sample (\"one-sided "
      "range\": a knee bends one way from extension), which decides unless the residuals are a factor 2 apart "
      "against it (\"conflict\"); a knee turning about one horizontal axis, as in straight gait, leaves the "
      "residuals within a few per cent. When neither tells, the sign is ambiguous and the relative heading and the "
      "flexion angle may be mirrored. The flexion sign makes the larger excursion from the first "
      "sample positive (the recording starts near extension). Flexion range from angles.csv's IMU-only flexion "
      "(relative to the first sample, degrees).";
  if (!r.run || !r.run->contains("imu_only") || !(*r.run)["imu_only"].is_array()) return t;
  t.header = {"Trial", "tibia sign", "ambiguous", "decided by", "off-axis residual +/− (rad/s)", "flexion sign",
              "flexion range (°)", "windows without motion", "gyroscope noise (rad/s)"};
  const auto number = [](const nlohmann::json& v, const char* format) {
    return v.is_number() ? fmt::format(fmt::runtime(format), v.get<double>()) : std::string("—");
  };
  for (const auto& row : (*r.run)["imu_only"]) {
    const std::string trial = row.value("trial", "");
    t.rows.push_back(
        {{trial, "", "", ""},
         {row.contains("tibia_sign") ? row["tibia_sign"].dump() : "—", "imu-only-sign:" + trial, "", ""},
         {row.value("tibia_sign_ambiguous", false) ? "yes" : "no", "imu-only-ambiguous:" + trial, "", ""},
         {row.value("tibia_sign_rule", std::string("—")), "imu-only-sign-rule:" + trial, "", ""},
         {number(row.value("sign_residual_plus_rad_s", nlohmann::json()), "{:.3g}") + " / " +
              number(row.value("sign_residual_minus_rad_s", nlohmann::json()), "{:.3g}"),
          "", "", ""},
         {row.contains("flexion_sign") ? row["flexion_sign"].dump() : "—", "", "", ""},
         {number(row.value("flexion_min_deg", nlohmann::json()), "{:.1f}") + " to " +
              number(row.value("flexion_max_deg", nlohmann::json()), "{:.1f}"),
          "imu-only-flexion:" + trial, "", ""},
         {row.contains("windows_without_motion") ? row["windows_without_motion"].dump() : "—", "", "", ""},
         {number(row.value("gyro_noise_rad_s", nlohmann::json()), "{:.3g}") + " (" +
              row.value("gyro_noise_source", std::string()) + ")",
          "", "", ""}});
  }
  return t;
}

std::vector<std::string> descriptives_check(const ResultsFolder& r) {
  std::vector<std::string> notes;
  if (!r.descriptives) return notes;
  const TextTable& d = *r.descriptives;
  const int cm = d.column("model"), ca = d.column("axis"), cc = d.column("component"), cf = d.column("factor"),
            cl = d.column("level"), cmean = d.column("mean"), cn = d.column("n");
  if (cm < 0 || ca < 0 || cc < 0 || cmean < 0) return {"descriptives.csv lacks model/axis/component/mean columns"};
  constexpr double kPrintedDigitsTolerance = 1e-6;  // descriptives.csv prints >= 7 significant digits
  int checked = 0, mismatched = 0;
  for (std::size_t i = 0; i < d.rows.size(); ++i) {
    const auto& row = d.rows[i];
    const auto comp = parse_component(row[static_cast<std::size_t>(cc)]);
    if (!comp) continue;
    GroupKey g{row[static_cast<std::size_t>(cm)], row[static_cast<std::size_t>(ca)], *comp,
               cf >= 0 ? row[static_cast<std::size_t>(cf)] : "", cl >= 0 ? row[static_cast<std::size_t>(cl)] : ""};
    if (g.factor == "rom_deg") g.level = normalise_rom(g.level);
    if (!g.factor.empty() && g.factor != "plane" && g.factor != "excitation" && g.factor != "rom_deg") continue;
    const Summary s = summarize(absolute_errors(r.windows, g));
    const double mean = std::atof(row[static_cast<std::size_t>(cmean)].c_str());
    const bool n_ok = cn < 0 || std::atof(row[static_cast<std::size_t>(cn)].c_str()) == static_cast<double>(s.n);
    ++checked;
    if (!n_ok || std::abs(mean - s.mean) > kPrintedDigitsTolerance * std::max(1.0, std::abs(mean))) {
      ++mismatched;
      notes.push_back(fmt::format(
          "descriptives.csv line {} ({}) differs from windows.csv: mean {} vs {:.6g}, n {} vs {}",
          TextTable::line_of_row(i), cell_key(g.model, g.axis, to_string(g.component), g.factor, g.level),
          row[static_cast<std::size_t>(cmean)], s.mean, cn >= 0 ? row[static_cast<std::size_t>(cn)] : "?", s.n));
    }
  }
  notes.insert(notes.begin(), fmt::format("descriptives.csv cross-check: {} groups compared with windows.csv, {} "
                                          "differ.",
                                          checked, mismatched));
  return notes;
}

/// The results folder as the report names it: never an absolute path of the machine it ran on, so that two
/// copies of one study give the same report.
std::string results_folder_label(const std::filesystem::path& results_dir, const ResultsFolder& r,
                                 const ReportOptions& options) {
  if (!options.results_label.empty()) return options.results_label;
  if (r.run && r.run->contains("configuration") && (*r.run)["configuration"].contains("output") &&
      (*r.run)["configuration"]["output"].is_string())
    return (*r.run)["configuration"]["output"].get<std::string>();
  std::filesystem::path p = results_dir.lexically_normal();
  if (p.filename().empty()) p = p.parent_path();
  return p.filename().string();
}

}  // namespace

void ReportOptions::validate() const {
  findings.validate();
  figures.validate();
}

ReportFiles write_report(const std::filesystem::path& results_dir, const ReportOptions& options) {
  options.validate();
  ResultsFolder r = read_results_folder(results_dir, AnglesFile::later);
  const PaperValues paper = resolve_paper_values(options.paper_values);
  const std::string results_label = results_folder_label(results_dir, r, options);
  const std::vector<StatRow> no_stats;
  const std::vector<StatRow>& stats = r.stats ? *r.stats : no_stats;

  // A marker-free study has no truth: no errors, findings, paper comparisons or tests on them; its report shows what
  // the IMUs alone give (consensus axes, verdicts, flexion).
  const bool truth = !r.no_truth();
  const std::vector<FindingResult> findings =
      truth ? evaluate_findings(r.windows, stats, paper, options.findings) : std::vector<FindingResult>{};
  std::vector<Table> tables;
  if (truth) {
    tables = {findings_table(findings, options.findings), headline_table(r, paper)};
  if (Table beyond = beyond_paper_table(r); !beyond.rows.empty()) tables.push_back(std::move(beyond));
  if (Table trust = trust_table(r); !trust.rows.empty()) tables.push_back(std::move(trust));
  for (Table& t : breakdown_tables(r, paper)) tables.push_back(std::move(t));
  tables.push_back(kruskal_table(r));
  tables.push_back(post_hoc_table(r, options.findings));
  tables.push_back(alignment_table(r));
  } else {
    tables.push_back(consensus_table(r));
    if (Table imu = imu_only_table(r); !imu.rows.empty()) tables.push_back(std::move(imu));
    if (Table trust = trust_table(r); !trust.rows.empty()) tables.push_back(std::move(trust));
  }
  tables.push_back(flagged_table(r));
  if (Table angles = knee_angles_table(r); truth && !angles.rows.empty()) tables.push_back(std::move(angles));
  tables.push_back(timing_table(r));

  std::vector<Figure> figures;
  if (truth) {
    figures = axis_figures(r.windows, options.figures);
    for (Figure& f : factor_figures(r.windows, stats, options.figures)) figures.push_back(std::move(f));
    if (std::optional<Figure> f = trust_figure(r.windows)) figures.push_back(std::move(*f));
  }
  if (options.wait_for_angles) options.wait_for_angles();
  r.angles = read_knee_angle_curves(results_dir);
  if (r.angles)
    if (std::optional<Figure> f = knee_angles_figure(*r.angles)) figures.push_back(std::move(*f));

  std::vector<std::string> notes = truth ? descriptives_check(r) : std::vector<std::string>{};
  if (!truth)
    notes.push_back(
        "No truth available: the study has no markers or CT landmarks (a marker-free study), so the axes have no "
        "errors, and the paper's comparisons and the statistics of the analysis plan are not computed (stats.json "
        "says so). The axes are in the sensor frames of their bones.");
  else if (!r.stats)
    notes.push_back("No stats.csv in the results folder: p-values and findings are not evaluated.");
  std::size_t unconverged = 0;
  for (const WindowRow& w : r.windows) unconverged += w.converged ? 0 : 1;
  std::set<std::string> trials;
  for (const WindowRow& w : r.windows) trials.insert(w.trial);
  std::size_t without_axis = 0;
  for (const WindowRow& w : r.windows) without_axis += (w.trust == "no_motion" || w.trust == "not_fitted") ? 1 : 0;
  const std::string overview =
      truth ? fmt::format(
                  "{} rows of windows.csv from {} trials; non-converged rows: {}; rows without an axis (no motion or "
                  "not fitted, left out of the statistics): {}. Errors are angles between the estimated and the true "
                  "anatomical axis (paper Eq. (5)); plane components are the signed angles of the axis projected on "
                  "the anatomical planes, summarised here as absolute values.",
                  r.windows.size(), trials.size(), unconverged, without_axis)
            : fmt::format(
                  "{} rows of windows.csv from {} trials of a marker-free study; non-converged rows: {}; rows without "
                  "an axis (no motion or not fitted): {}.",
                  r.windows.size(), trials.size(), unconverged, without_axis);
  std::string figure_only = "Values the paper gives only in figures (left out, not guessed): ";
  for (std::size_t i = 0; i < paper.figure_only.size(); ++i) figure_only += (i ? "; " : "") + paper.figure_only[i];
  figure_only += ".";

  // ---- report.html (well-formed XHTML: every element closed, every entity numeric or XML-predefined) ----
  std::string html =
      "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n"
      "<meta charset=\"utf-8\"/>\n<title>" +
      escape_xml(options.title) + "</title>\n<style>" + kReportCss + "</style>\n</head>\n<body>\n";
  html += "<h1>" + escape_xml(options.title) + "</h1>\n";
  html += "<p>Results folder: <code>" + escape_xml(results_label) +
          "</code>. Paper: " + escape_xml(paper.citation) + " (published values from <code>" +
          escape_xml(paper.source) + "</code>).</p>\n";
  html += "<p>" + escape_xml(overview) + "</p>\n";
  if (truth) html += "<p class=\"note\">" + escape_xml(figure_only) + "</p>\n";
  for (const std::string& n : notes) html += "<p class=\"note\">" + escape_xml(n) + "</p>\n";
  html += "<nav><ul>";
  for (const Table& t : tables)
    html += fmt::format("<li><a href=\"#{}\">{}</a></li>", escape_xml(t.id), escape_xml(t.title));
  html += "<li><a href=\"#figures\">Figures</a></li><li><a href=\"#configuration\">Configuration</a></li></ul></nav>\n";
  std::string md = "# " + options.title + "\n\nResults folder: `" + results_label +
                   "`. Paper: " + paper.citation + ".\n\n" + overview + "\n\n" + (truth ? figure_only + "\n\n" : "");
  for (const std::string& n : notes) md += n + "\n\n";

  for (const Table& t : tables) {
    html += html_table(t);
    md += md_table(t);
  }
  html += "<section id=\"figures\">\n<h2>Figures</h2>\n<div class=\"figures\">\n";
  md += "## Figures\n\n";
  for (const Figure& f : figures) {
    html += fmt::format(
        "<figure id=\"{}\"{}>\n{}\n<figcaption><b>{}</b>. {} (<a href=\"figures/{}\">figures/{}</a>)"
        "</figcaption>\n</figure>\n",
        escape_xml(f.id), f.file_name.rfind("factors_", 0) == 0 ? " class=\"wide\"" : "", inline_svg(f.svg),
        escape_xml(f.title), escape_xml(f.caption), escape_xml(f.file_name), escape_xml(f.file_name));
    md += fmt::format("![{}](figures/{})\n\n*{}.* {}\n\n", f.title, f.file_name, f.title, f.caption);
  }
  html += "</div>\n</section>\n";
  const std::string config =
      r.run && r.run->contains("configuration") ? (*r.run)["configuration"].dump(2) : std::string("(no run.json)");
  html += "<section id=\"configuration\">\n<h2>Configuration of the run</h2>\n<pre>" + escape_xml(config) +
          "</pre>\n</section>\n</body>\n</html>\n";
  md += "## Configuration of the run\n\n```json\n" + config + "\n```\n";

  AtomicOutputBatch batch(results_dir);
  ReportFiles files;
  for (const Figure& f : figures) {
    batch.add("figures/" + f.file_name, f.svg);
    files.figures.push_back(results_dir / "figures" / f.file_name);
  }
  batch.add("summary.md", md);
  batch.add("report.html", html);
  batch.commit();
  files.summary_md = results_dir / "summary.md";
  files.report_html = results_dir / "report.html";
  files.findings = findings;
  return files;
}

}  // namespace imualign::report
