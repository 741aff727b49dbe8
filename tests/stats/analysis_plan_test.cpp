#include "imualign/stats/analysis_plan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "imualign/core/error.h"
#include "imualign/stats/kruskal_wallis.h"
#include "imualign/stats/mann_whitney.h"
#include "imualign/stats/shapiro_wilk.h"
#include "stats/synthetic_windows.h"

namespace imualign::stats {
namespace {

using imualign::testing::synthetic_windows;
using imualign::testing::SyntheticWindowsOptions;

std::vector<const StatRow*> rows_of(const AnalysisResults& r, const std::string& test) {
  std::vector<const StatRow*> out;
  for (const StatRow& row : r.tests)
    if (row.test == test) out.push_back(&row);
  return out;
}

std::vector<double> select(const WindowsTable& t, const std::string& model, const std::string& axis,
                           const std::string& component) {
  std::vector<double> v;
  for (const WindowsRow& r : t.rows)
    if (r.model == model && r.axis == axis) v.push_back(absolute_error(r, component));
  return v;
}

TEST(AnalysisPlan, PaperPlanProducesTheExpectedFamilyOfTests) {
  const WindowsTable table = synthetic_windows();
  const AnalysisResults r = run_analysis_plan(table, paper_analysis_plan());
  // Mann-Whitney: 1 (hinge models) + 4 (frontal vs transverse, each model) + 1 (femur vs tibia) + 1 (tibia planes).
  EXPECT_EQ(rows_of(r, "mann_whitney").size(), 7u);
  // Kruskal-Wallis: (2 femur-only models x 3 components + 2 two-axes models x 2 axes x 3 components) x 3 factors.
  EXPECT_EQ(rows_of(r, "kruskal_wallis").size(), (2 * 3 + 2 * 2 * 3) * 3u);
  EXPECT_EQ(r.rows_total, static_cast<int>(table.rows.size()));
  EXPECT_EQ(r.rows_unconverged, static_cast<int>(table.rows.size()) / 17);
  EXPECT_TRUE(r.models_skipped.empty());
  for (const StatRow& row : r.tests) {
    SCOPED_TRACE(row.test + " " + row.model + " " + row.axis + " " + row.component + " " + row.factor);
    EXPECT_TRUE(row.computed) << row.method;
    const double p = std::isfinite(row.p_adjusted) ? row.p_adjusted : row.p;
    EXPECT_EQ(row.significant, p < 0.05);
  }
}

TEST(AnalysisPlan, MannWhitneyRowsAreTheTestOfTheSelectedAbsoluteErrors) {
  const WindowsTable table = synthetic_windows();
  const AnalysisResults r = run_analysis_plan(table, paper_analysis_plan());
  const StatRow& hinge = *rows_of(r, "mann_whitney").front();
  EXPECT_EQ(hinge.factor, "model");
  EXPECT_EQ(hinge.group_a, "hinge_norm");
  EXPECT_EQ(hinge.group_b, "hinge_rotation");
  EXPECT_EQ(hinge.axis, "femur_flexion");
  EXPECT_EQ(hinge.component, "total");
  const MannWhitneyResult expected = mann_whitney(select(table, "hinge_norm", "femur_flexion", "total"),
                                                  select(table, "hinge_rotation", "femur_flexion", "total"));
  EXPECT_EQ(hinge.n_a, 72);
  EXPECT_EQ(hinge.n_b, 72);
  EXPECT_EQ(hinge.statistic, expected.u);
  EXPECT_EQ(hinge.p, expected.p_value);
  EXPECT_EQ(hinge.effect, expected.effect_r);
  // Planted: hinge_rotation errors are 1.5 deg larger.
  EXPECT_TRUE(hinge.significant);

  bool found_planes = false;
  for (const StatRow* row : rows_of(r, "mann_whitney"))
    if (row->model == "two_axes" && row->axis == "tibia_rotation") {
      found_planes = true;
      EXPECT_EQ(row->factor, "component");
      EXPECT_EQ(row->group_a, "frontal");
      EXPECT_EQ(row->group_b, "sagittal");
      const MannWhitneyResult e = mann_whitney(select(table, "two_axes", "tibia_rotation", "frontal"),
                                               select(table, "two_axes", "tibia_rotation", "sagittal"));
      EXPECT_EQ(row->p, e.p_value);
    }
  EXPECT_TRUE(found_planes);
}

TEST(AnalysisPlan, PostHocTestsFollowExactlyTheSignificantKruskalWallisTests) {
  const AnalysisResults r = run_analysis_plan(synthetic_windows(), paper_analysis_plan());
  int significant = 0;
  for (std::size_t i = 0; i < r.tests.size(); ++i) {
    const StatRow& kw = r.tests[i];
    if (kw.test != "kruskal_wallis") continue;
    std::size_t j = i + 1;
    std::multiset<std::string> post;
    for (; j < r.tests.size() && r.tests[j].test != "kruskal_wallis"; ++j) {
      post.insert(r.tests[j].test);
      EXPECT_EQ(r.tests[j].model, kw.model);
      EXPECT_EQ(r.tests[j].factor, kw.factor);
      EXPECT_EQ(r.tests[j].component, kw.component);
    }
    if (kw.significant) {
      ++significant;
      const std::size_t pairs = kw.factor == "rom_deg" ? 1 : 3;
      EXPECT_EQ(post.count("dunn_holm"), pairs);
      EXPECT_EQ(post.count("dunn_bonferroni"), pairs);
      EXPECT_EQ(post.count("brown_forsythe_means"), 1u);
      EXPECT_EQ(post.count("brown_forsythe_variances"), 1u);
    } else {
      EXPECT_TRUE(post.empty());
    }
  }
  // Planted: hinge_norm's horizontal-plane windows are 4 deg worse (total and transverse components).
  bool plane_effect_found = false;
  for (const StatRow* kw : rows_of(r, "kruskal_wallis"))
    if (kw->model == "hinge_norm" && kw->factor == "plane" && kw->component == "transverse")
      plane_effect_found = kw->significant && kw->p < 1e-6;
  EXPECT_TRUE(plane_effect_found);
  EXPECT_GE(significant, 2);
}

TEST(AnalysisPlan, ShapiroWilkCoversEveryComparedGroupOnce) {
  const WindowsTable table = synthetic_windows();
  const AnalysisResults r = run_analysis_plan(table, paper_analysis_plan());
  std::set<std::string> keys;
  for (const StatRow* sw : rows_of(r, "shapiro_wilk")) {
    EXPECT_TRUE(keys.insert(sw->model + sw->axis + sw->component + sw->factor + sw->group_a).second);
  }
  // Mann-Whitney groups: hinge_norm/hinge_rotation total, 4 x {frontal, transverse}, two_axes femur and tibia
  // total, two_axes tibia frontal and sagittal: 2 + 8 + 2 + 2 = 14; Kruskal-Wallis levels: 18
  // model x axis x component selections x (3 + 3 + 2) levels.
  EXPECT_EQ(keys.size(), 14u + 18u * 8u);
  const StatRow& first = *rows_of(r, "shapiro_wilk").front();
  const ShapiroWilkResult e = shapiro_wilk(select(table, first.model, first.axis, first.component));
  EXPECT_EQ(first.statistic, e.w);
  EXPECT_EQ(first.p, e.p_value);
}

TEST(AnalysisPlan, AbsentModelsAreSkippedQuietly) {
  SyntheticWindowsOptions o;
  o.models = {"hinge_norm", "hinge_rotation"};
  const AnalysisResults r = run_analysis_plan(synthetic_windows(o), paper_analysis_plan());
  EXPECT_EQ(rows_of(r, "mann_whitney").size(), 3u);  // hinge vs hinge, frontal vs transverse for each
  for (const StatRow& row : r.tests) EXPECT_TRUE(row.model.empty() || row.model.rfind("hinge", 0) == 0) << row.model;
  EXPECT_EQ(r.models_skipped, std::vector<std::string>{"two_axes"});
}

TEST(AnalysisPlan, UnconvergedWindowsAreIncludedAndCounted) {
  SyntheticWindowsOptions with, without;
  with.unconverged_every = 5;
  without.unconverged_every = 0;
  const AnalysisResults a = run_analysis_plan(synthetic_windows(with), paper_analysis_plan());
  const AnalysisResults b = run_analysis_plan(synthetic_windows(without), paper_analysis_plan());
  EXPECT_GT(a.rows_unconverged, 0);
  EXPECT_EQ(b.rows_unconverged, 0);
  ASSERT_EQ(a.tests.size(), b.tests.size());
  for (std::size_t i = 0; i < a.tests.size(); ++i) EXPECT_EQ(a.tests[i].p, b.tests[i].p);  // same data, flag only
}

TEST(AnalysisPlan, DataThatCannotSupportATestGivesANotComputedRow) {
  WindowsTable table = synthetic_windows();
  for (WindowsRow& r : table.rows) r.rom_deg = 60.0;  // one RoM level only
  const AnalysisResults r = run_analysis_plan(table, paper_analysis_plan());
  int one_level = 0;
  for (const StatRow* kw : rows_of(r, "kruskal_wallis"))
    if (kw->factor == "rom_deg") {
      EXPECT_FALSE(kw->computed);
      EXPECT_FALSE(kw->significant);
      EXPECT_TRUE(std::isnan(kw->p));
      EXPECT_NE(kw->method.find("1 level"), std::string::npos) << kw->method;
      ++one_level;
    }
  EXPECT_EQ(one_level, 18);
}

TEST(AnalysisPlan, DescriptivesPerGroupAndLevel) {
  const WindowsTable table = synthetic_windows();
  const AnalysisResults r = run_analysis_plan(table, paper_analysis_plan());
  // 18 selections x (1 overall + 8 levels).
  EXPECT_EQ(r.descriptives.size(), 18u * 9u);
  const DescriptiveRow& d = r.descriptives.front();
  EXPECT_EQ(d.factor, "all");
  const Descriptives e = describe(select(table, d.model, d.axis, d.component));
  EXPECT_EQ(d.values.n, 72);
  EXPECT_EQ(d.values.median, e.median);
  EXPECT_EQ(d.values.q3, e.q3);
  EXPECT_GE(d.values.min, 0.0);  // absolute errors
}

TEST(AnalysisPlan, HolmAdjustmentOfTheMannWhitneyFamilyIsOptional) {
  AnalysisPlan plan = paper_analysis_plan();
  plan.mann_whitney_adjust = PAdjust::holm;
  const AnalysisResults r = run_analysis_plan(synthetic_windows(), plan);
  for (const StatRow* row : rows_of(r, "mann_whitney")) EXPECT_GE(row->p_adjusted, row->p);
}

TEST(AnalysisPlan, InvalidPlansAreRejected) {
  AnalysisPlan plan = paper_analysis_plan();
  plan.factors.push_back("temperature");
  EXPECT_THROW(run_analysis_plan(synthetic_windows(), plan), InputError);
  plan = paper_analysis_plan();
  plan.comparisons[0].a.component = "sagittal";  // femur_flexion has no sagittal error
  EXPECT_THROW(plan.validate(), InputError);
  plan = paper_analysis_plan();
  plan.alpha = 0.0;
  EXPECT_THROW(plan.validate(), InputError);
}

}  // namespace
}  // namespace imualign::stats
