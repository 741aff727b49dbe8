// The report's own numerical pieces: descriptives against R, the CSV reader, and the rule that decides whether
// a paper finding is reproduced (direction AND significance; 'no effect' iff p >= alpha; never silently passed).
#include "imualign/report/findings.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "imualign/core/error.h"
#include "imualign/report/descriptives.h"

namespace imualign::report {
namespace {

// Summaries are sums of a few doubles: agreement with R's printed 7+ digits.
constexpr double kTight = 1e-9;

TEST(Summarize, MatchesRQuantileType7AndSampleSd) {
  // R: x <- c(1, 2, 3, 4, 10); mean(x) 4; sd(x) 3.535533906; quantile(x) 1 2 3 4 10
  const Summary s = summarize({10, 2, 1, 4, 3});
  EXPECT_EQ(s.n, 5u);
  EXPECT_NEAR(s.mean, 4.0, kTight);
  EXPECT_NEAR(s.sd, 3.5355339059327378, kTight);
  EXPECT_NEAR(s.q1, 2.0, kTight);
  EXPECT_NEAR(s.median, 3.0, kTight);
  EXPECT_NEAR(s.q3, 4.0, kTight);
  // R: quantile(c(1, 2, 3, 4)) 1.00 1.75 2.50 3.25 4.00
  const Summary e = summarize({4, 3, 2, 1});
  EXPECT_NEAR(e.q1, 1.75, kTight);
  EXPECT_NEAR(e.median, 2.5, kTight);
  EXPECT_NEAR(e.q3, 3.25, kTight);
  EXPECT_TRUE(std::isnan(summarize({7}).sd));
  EXPECT_EQ(summarize({}).n, 0u);
}

TEST(TextCsv, QuotedFieldsAndBadRowCount) {
  const TextTable t = parse_text_csv("a,b,c\n1,\"x, \"\"y\"\"\",3\n", "t.csv");
  ASSERT_EQ(t.rows.size(), 1u);
  EXPECT_EQ(t.rows[0][1], "x, \"y\"");
  try {
    parse_text_csv("a,b\n1,2\n1,2,3\n", "t.csv");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "t.csv");
    EXPECT_EQ(e.line(), 3);
  }
}

WindowRow row(const std::string& model, const std::string& plane, double total, double transverse, double frontal) {
  WindowRow w;
  w.trial = "T_" + plane;
  w.plane = plane;
  w.excitation = "slow";
  w.rom_deg = "60";
  w.model = model;
  w.axis = "femur_flexion";
  w.err_deg = total;
  w.err_transverse_deg = transverse;
  w.err_frontal_deg = frontal;
  return w;
}

StatRow stat(const std::string& test, const std::string& model, const std::string& component, const std::string& factor,
             const std::string& a, const std::string& b, double p) {
  StatRow s;
  s.test = test;
  s.model = model;
  s.axis = "femur_flexion";
  s.component = component;
  s.factor = factor;
  s.group_a = a;
  s.group_b = b;
  s.p = p;
  s.p_adjusted = test.rfind("dunn", 0) == 0 ? p : std::nan("");
  return s;
}

const FindingResult& finding(const std::vector<FindingResult>& all, const std::string& id) {
  const auto it = std::find_if(all.begin(), all.end(), [&](const FindingResult& f) { return f.id == id; });
  if (it == all.end()) throw std::runtime_error("no finding " + id);
  return *it;
}

class FindingRule : public ::testing::Test {
 protected:
  void SetUp() override {
    // Eq. (2) errs 20°, Eq. (3) 8°; Eq. (3) transverse 2° in the mixed plane, 6° otherwise; frontal 12°.
    for (const char* plane : {"vertical", "horizontal", "mixed"})
      for (int i = 0; i < 4; ++i) {
        windows.push_back(row("hinge_norm", plane, 20 + i, 5, 15));
        const double tr = std::string(plane) == "mixed" ? 2 + 0.1 * i : 6 + 0.1 * i;
        windows.push_back(row("hinge_rotation", plane, 8 + i, tr, -(12 + 0.1 * i)));
      }
    paper.findings["eq2_worse_than_eq3"] = {"sentence", "26.07 vs 8.58", "Sec. 3 P1S1"};
  }
  std::vector<WindowRow> windows;
  PaperValues paper;
};

TEST_F(FindingRule, DirectionAndSignificanceBothRequired) {
  std::vector<StatRow> stats{stat("mann_whitney", "", "total", "model", "hinge_rotation", "hinge_norm", 1e-5)};
  EXPECT_TRUE(finding(evaluate_findings(windows, stats, paper), "eq2_worse_than_eq3").reproduced)
      << "groups match in either order";
  EXPECT_EQ(finding(evaluate_findings(windows, stats, paper), "eq2_worse_than_eq3").sentence, "sentence");

  stats[0].p = 0.2;
  const FindingResult ns = finding(evaluate_findings(windows, stats, paper), "eq2_worse_than_eq3");
  EXPECT_FALSE(ns.reproduced);
  EXPECT_NE(ns.reason.find("not significant"), std::string::npos) << ns.reason;

  stats[0].p = 1e-5;
  for (WindowRow& w : windows)
    if (w.model == "hinge_norm") w.err_deg = 1.0;  // now Eq. (2) errs less: significant, wrong direction
  const FindingResult reversed = finding(evaluate_findings(windows, stats, paper), "eq2_worse_than_eq3");
  EXPECT_FALSE(reversed.reproduced);
  EXPECT_NE(reversed.reason.find("direction reversed"), std::string::npos) << reversed.reason;
}

TEST_F(FindingRule, MissingStatsRowIsNotReproducedWithReason) {
  const std::vector<FindingResult> all = evaluate_findings(windows, {}, paper);
  EXPECT_EQ(all.size(), 11u) << "every finding is listed even without stats.csv";
  for (const FindingResult& f : all) {
    EXPECT_FALSE(f.reproduced) << f.id;
    EXPECT_NE(f.reason.find("no stats.csv"), std::string::npos) << f.id;
  }
}

TEST_F(FindingRule, NoEffectNeedsEveryComponentNonSignificant) {
  std::vector<StatRow> stats;
  for (const char* c : {"total", "transverse", "frontal"})
    stats.push_back(stat("kruskal_wallis", "hinge_rotation", c, "rom_deg", "", "", 0.4));
  EXPECT_TRUE(finding(evaluate_findings(windows, stats, paper), "eq3_no_rom_effect").reproduced);
  stats[1].p = 0.01;
  const FindingResult f = finding(evaluate_findings(windows, stats, paper), "eq3_no_rom_effect");
  EXPECT_FALSE(f.reproduced);
  EXPECT_NE(f.reason.find("femur transverse"), std::string::npos) << f.reason;
  ASSERT_EQ(f.p_values.size(), 3u);
  EXPECT_DOUBLE_EQ(f.p_values[1], 0.01);
}

TEST_F(FindingRule, LevelAmongThreeNeedsOmnibusAndEveryPostHocPair) {
  std::vector<StatRow> stats{stat("kruskal_wallis", "hinge_rotation", "transverse", "plane", "", "", 1e-4)};
  const std::string id = "eq3_mixed_plane_lowers_transverse";
  FindingResult f = finding(evaluate_findings(windows, stats, paper), id);
  EXPECT_FALSE(f.reproduced) << "post hoc rows missing";
  EXPECT_NE(f.reason.find("no dunn_holm post hoc row"), std::string::npos) << f.reason;

  stats.push_back(stat("dunn_holm", "hinge_rotation", "transverse", "plane", "vertical", "mixed", 0.001));
  stats.push_back(stat("dunn_holm", "hinge_rotation", "transverse", "plane", "mixed", "horizontal", 0.2));
  f = finding(evaluate_findings(windows, stats, paper), id);
  EXPECT_FALSE(f.reproduced) << "mixed vs horizontal not significant";
  stats.back().p_adjusted = 0.003;
  EXPECT_TRUE(finding(evaluate_findings(windows, stats, paper), id).reproduced);

  // Bonferroni rows of the same pairs do not override Holm ones.
  StatRow bonf = stats.back();
  bonf.test = "dunn_bonferroni";
  bonf.p_adjusted = 0.9;
  stats.push_back(bonf);
  EXPECT_TRUE(finding(evaluate_findings(windows, stats, paper), id).reproduced);
}

TEST(FormatP, ThresholdAndDecimals) {
  EXPECT_EQ(format_p(0.0004), "< 0.001");
  EXPECT_EQ(format_p(0.0456), "= 0.046");
  EXPECT_EQ(format_p(std::nan("")), "n/a");
}

TEST(FindingsOptions, RejectsBadAlpha) {
  FindingsOptions o;
  o.alpha = 1.5;
  EXPECT_THROW(o.validate(), InputError);
}

}  // namespace
}  // namespace imualign::report
