#include "imualign/report/findings.h"

#include <fmt/format.h>

#include <cmath>
#include <variant>

#include "imualign/core/error.h"
#include "imualign/report/descriptives.h"

namespace imualign::report {
namespace {

// Group A errs more than group B: Mann–Whitney (or any two-group test) row plus the direction of the means.
struct Greater {
  StatQuery test;
  GroupKey more, less;
  std::string more_label, less_label;
};
// A protocol factor has no effect: Kruskal–Wallis p >= alpha.
struct NoEffect {
  GroupKey group;  ///< model, axis, component, factor (level unused)
};
// One level of a factor errs less (lowest) or more (highest) than each other level.
struct Extreme {
  GroupKey group;  ///< level = the level the paper singles out
  bool lowest = true;
};
using Check = std::variant<Greater, NoEffect, Extreme>;

struct FindingSpec {
  std::string id;
  std::vector<Check> checks;
};

GroupKey key(const std::string& model, const std::string& axis, Component c, const std::string& factor = {},
             const std::string& level = {}) {
  return GroupKey{model, axis, c, factor, level};
}

std::vector<FindingSpec> finding_specs() {
  using C = Component;
  const std::string h2 = "hinge_norm", h3 = "hinge_rotation", ta = "two_axes";
  const std::string fem = "femur_flexion", tib = "tibia_rotation";
  std::vector<FindingSpec> specs;
  specs.push_back({"eq2_worse_than_eq3",
                   {Greater{{"mann_whitney", "", fem, "total", "", h2, h3},
                            key(h2, fem, C::total),
                            key(h3, fem, C::total),
                            "Eq. (2)",
                            "Eq. (3)"}}});
  specs.push_back({"eq3_frontal_gt_transverse",
                   {Greater{{"mann_whitney", h3, fem, "", "", "frontal", "transverse"},
                            key(h3, fem, C::frontal),
                            key(h3, fem, C::transverse),
                            "frontal",
                            "transverse"}}});
  for (const auto& [id, factor] :
       {std::pair{"eq3_no_rom_effect", "rom_deg"}, {"eq3_no_excitation_effect", "excitation"}})
    specs.push_back({id,
                     {NoEffect{key(h3, fem, C::total, factor)}, NoEffect{key(h3, fem, C::transverse, factor)},
                      NoEffect{key(h3, fem, C::frontal, factor)}}});
  specs.push_back(
      {"eq3_mixed_plane_lowers_transverse", {Extreme{key(h3, fem, C::transverse, "plane", "mixed"), true}}});
  specs.push_back(
      {"eq3_horizontal_plane_raises_frontal", {Extreme{key(h3, fem, C::frontal, "plane", "horizontal"), false}}});
  specs.push_back({"two_axes_tibia_worse_than_femur",
                   {Greater{{"mann_whitney", ta, "", "total", "", fem, tib},
                            key(ta, tib, C::total),
                            key(ta, fem, C::total),
                            "tibia axis",
                            "femur axis"}}});
  specs.push_back({"two_axes_femur_frontal_gt_transverse",
                   {Greater{{"mann_whitney", ta, fem, "", "", "frontal", "transverse"},
                            key(ta, fem, C::frontal),
                            key(ta, fem, C::transverse),
                            "frontal",
                            "transverse"}}});
  specs.push_back(
      {"two_axes_no_excitation_effect",
       {NoEffect{key(ta, fem, C::total, "excitation")}, NoEffect{key(ta, fem, C::transverse, "excitation")},
        NoEffect{key(ta, fem, C::frontal, "excitation")}, NoEffect{key(ta, tib, C::total, "excitation")},
        NoEffect{key(ta, tib, C::sagittal, "excitation")}, NoEffect{key(ta, tib, C::frontal, "excitation")}}});
  specs.push_back({"two_axes_rom110_lowers_frontal",
                   {Extreme{key(ta, fem, C::frontal, "rom_deg", "110"), true},
                    Extreme{key(ta, tib, C::frontal, "rom_deg", "110"), true}}});
  specs.push_back({"two_axes_mixed_plane_lowers_tibia_sagittal_femur_frontal",
                   {Extreme{key(ta, tib, C::sagittal, "plane", "mixed"), true},
                    Extreme{key(ta, fem, C::frontal, "plane", "mixed"), true}}});
  return specs;
}

std::string mean_sd(const Summary& s) {
  if (s.n == 0) return "no windows";
  return fmt::format("{:.2f} ± {:.2f}°", s.mean, s.sd);
}

std::string component_name(const GroupKey& g) {
  return fmt::format("{} {}", g.axis == "tibia_rotation" ? "tibia" : "femur", to_string(g.component));
}

bool same_groups(const StatRow& r, const std::string& a, const std::string& b) {
  return (r.group_a == a && r.group_b == b) || (r.group_a == b && r.group_b == a);
}

// Evaluation state of one finding.
struct Outcome {
  std::vector<std::string> study, p_text, reasons;
  std::vector<double> p_values;
};

void check(const Greater& g, const std::vector<WindowRow>& windows, const std::vector<StatRow>& stats,
           const FindingsOptions& o, Outcome& out) {
  const Summary more = summarize(absolute_errors(windows, g.more));
  const Summary less = summarize(absolute_errors(windows, g.less));
  out.study.push_back(fmt::format("{} {} vs {} {}", g.more_label, mean_sd(more), g.less_label, mean_sd(less)));
  if (more.n == 0 || less.n == 0) {
    out.reasons.push_back(fmt::format("no windows for {} or {}", g.more_label, g.less_label));
    return;
  }
  if (!(more.mean > less.mean))
    out.reasons.push_back(fmt::format("direction reversed: {} mean is not above {}", g.more_label, g.less_label));
  const StatRow* row = find_stat(stats, g.test);
  if (!row) {
    out.reasons.push_back(
        fmt::format("no {} row for {} vs {} in stats.csv", g.test.test, g.test.group_a, g.test.group_b));
    return;
  }
  out.p_values.push_back(row->p);
  out.p_text.push_back(fmt::format("Mann–Whitney p {}", format_p(row->p)));
  if (!(row->p < o.alpha)) out.reasons.push_back(fmt::format("not significant (p {})", format_p(row->p)));
}

const StatRow* kruskal_row(const std::vector<StatRow>& stats, const GroupKey& g) {
  return find_stat(stats, {"kruskal_wallis", g.model, g.axis, to_string(g.component), g.factor, "", ""});
}

void check(const NoEffect& n, const std::vector<WindowRow>&, const std::vector<StatRow>& stats,
           const FindingsOptions& o, Outcome& out) {
  const StatRow* row = kruskal_row(stats, n.group);
  const std::string what = component_name(n.group);
  if (!row) {
    out.reasons.push_back(fmt::format("no Kruskal–Wallis row for {} in stats.csv", what));
    return;
  }
  out.p_values.push_back(row->p);
  out.study.push_back(fmt::format("{}: H = {:.2f}", what, row->statistic));
  out.p_text.push_back(fmt::format("{}: Kruskal–Wallis p {}", what, format_p(row->p)));
  if (!(row->p >= o.alpha)) out.reasons.push_back(fmt::format("{} differs (p {})", what, format_p(row->p)));
}

void check(const Extreme& e, const std::vector<WindowRow>& windows, const std::vector<StatRow>& stats,
           const FindingsOptions& o, Outcome& out) {
  const std::vector<std::string> levels = factor_levels(windows, e.group.factor);
  const Summary target = summarize(absolute_errors(windows, e.group));
  const std::string what = component_name(e.group);
  std::string study = fmt::format("{}: {} {}", what, level_label(e.group.factor, e.group.level), mean_sd(target));
  if (target.n == 0) {
    out.study.push_back(study);
    out.reasons.push_back(fmt::format("no windows at {} {}", factor_label(e.group.factor), e.group.level));
    return;
  }
  std::vector<std::string> others;
  for (const std::string& level : levels) {
    if (level == e.group.level) continue;
    GroupKey other = e.group;
    other.level = level;
    const Summary s = summarize(absolute_errors(windows, other));
    study += fmt::format(", {} {}", level_label(e.group.factor, level), mean_sd(s));
    if (e.lowest ? !(target.mean < s.mean) : !(target.mean > s.mean))
      out.reasons.push_back(
          fmt::format("{}: {} is not {} than {}", what, e.group.level, e.lowest ? "lower" : "higher", level));
    others.push_back(level);
  }
  out.study.push_back(study);
  if (others.empty()) {
    out.reasons.push_back(fmt::format("only one level of {}", factor_label(e.group.factor)));
    return;
  }
  const StatRow* kw = kruskal_row(stats, e.group);
  if (!kw) {
    out.reasons.push_back(
        fmt::format("no Kruskal–Wallis row for {} ({}) in stats.csv", what, factor_label(e.group.factor)));
    return;
  }
  out.p_values.push_back(kw->p);
  std::string p_text = fmt::format("{}: Kruskal–Wallis p {}", what, format_p(kw->p));
  if (!(kw->p < o.alpha)) out.reasons.push_back(fmt::format("{}: not significant (p {})", what, format_p(kw->p)));
  if (others.size() >= 2 && kw->p < o.alpha) {  // more than two levels: the post hoc test decides each pair
    for (const std::string& level : others) {
      const StatRow* ph = find_stat(stats, {o.post_hoc_test, e.group.model, e.group.axis, to_string(e.group.component),
                                            e.group.factor, e.group.level, level});
      if (!ph) {
        out.reasons.push_back(
            fmt::format("{}: no {} post hoc row for {} vs {}", what, o.post_hoc_test, e.group.level, level));
        continue;
      }
      const double p = std::isfinite(ph->p_adjusted) ? ph->p_adjusted : ph->p;
      out.p_values.push_back(p);
      p_text += fmt::format("; {} {}–{} p_adj {}", o.post_hoc_test, e.group.level, level, format_p(p));
      if (!(p < o.alpha))
        out.reasons.push_back(fmt::format("{}: post hoc {} vs {} not significant", what, e.group.level, level));
    }
  }
  out.p_text.push_back(p_text);
}

std::string join(const std::vector<std::string>& parts, const char* sep) {
  std::string s;
  for (std::size_t i = 0; i < parts.size(); ++i) s += (i ? sep : "") + parts[i];
  return s;
}

}  // namespace

void FindingsOptions::validate() const {
  require(alpha > 0 && alpha < 1, "findings: alpha must lie in (0, 1)");
  require(!post_hoc_test.empty(), "findings: post_hoc_test must name a stats.csv test");
}

std::string format_p(double p) {
  if (!std::isfinite(p)) return "n/a";
  if (p < 0.001) return "< 0.001";
  return fmt::format("= {:.3f}", p);
}

const StatRow* find_stat(const std::vector<StatRow>& stats, const StatQuery& q) {
  const StatRow* best = nullptr;
  for (const StatRow& r : stats) {
    if (r.test != q.test) continue;
    if (!q.model.empty() && !r.model.empty() && r.model != q.model) continue;
    if (!q.axis.empty() && !r.axis.empty() && r.axis != q.axis) continue;
    if (!q.component.empty() && !r.component.empty() && r.component != q.component) continue;
    if (!q.factor.empty() && r.factor != q.factor) continue;
    if (!q.group_a.empty() && !same_groups(r, q.group_a, q.group_b)) continue;
    // Several adjustments of the same pair: prefer Holm, the uniformly more powerful of the two.
    if (!best || (r.method.find("holm") != std::string::npos && best->method.find("holm") == std::string::npos))
      best = &r;
  }
  return best;
}

std::vector<FindingResult> evaluate_findings(const std::vector<WindowRow>& windows, const std::vector<StatRow>& stats,
                                             const PaperValues& paper, const FindingsOptions& options) {
  options.validate();
  std::vector<FindingResult> results;
  for (const FindingSpec& spec : finding_specs()) {
    FindingResult r;
    r.id = spec.id;
    if (const auto it = paper.findings.find(spec.id); it != paper.findings.end()) {
      r.sentence = it->second.sentence;
      r.paper = it->second.paper;
      r.source = it->second.source;
    } else {
      r.sentence = spec.id;
      r.paper = "not in paper-values.yaml";
    }
    Outcome out;
    for (const Check& c : spec.checks) std::visit([&](const auto& v) { check(v, windows, stats, options, out); }, c);
    if (stats.empty()) out.reasons.insert(out.reasons.begin(), "no stats.csv in the results folder");
    r.study = join(out.study, "; ");
    r.p_text = out.p_text.empty() ? "n/a" : join(out.p_text, "; ");
    r.p_values = out.p_values;
    r.reproduced = out.reasons.empty();
    r.reason = join(out.reasons, "; ");
    results.push_back(std::move(r));
  }
  return results;
}

}  // namespace imualign::report
