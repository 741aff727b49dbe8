// Reading windows.csv and analysis.yaml, writing stats.csv / stats.json / descriptives.csv, and the
// `imualign stats` command end to end.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "imualign/core/error.h"
#include "imualign/core/file_read.h"
#include "imualign/io/yaml/analysis_plan_yaml.h"
#include "imualign/io/tables/stats_writer.h"
#include "imualign/io/tables/windows_table.h"
#include "stats/fixtures.h"
#include "stats/synthetic_windows.h"

namespace imualign {
namespace {

using imualign::testing::synthetic_windows;
using imualign::testing::to_windows_csv;

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::filesystem::path scratch(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() /
      ("imualign_stats_test_" + name + "_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

TEST(WindowsTable, CsvRoundTripGivesTheSameAnalysis) {
  const stats::WindowsTable original = synthetic_windows();
  const stats::WindowsTable read = parse_windows_table(to_windows_csv(original), "windows.csv");
  ASSERT_EQ(read.rows.size(), original.rows.size());
  for (std::size_t i = 0; i < read.rows.size(); ++i) {
    EXPECT_EQ(read.rows[i].converged, original.rows[i].converged) << i;
    EXPECT_EQ(read.rows[i].line, static_cast<long>(i) + 2);
    EXPECT_EQ(std::isnan(read.rows[i].err_sagittal_deg), std::isnan(original.rows[i].err_sagittal_deg));
  }
  const auto a = stats::run_analysis_plan(original, stats::paper_analysis_plan());
  const auto b = stats::run_analysis_plan(read, stats::paper_analysis_plan());
  ASSERT_EQ(a.tests.size(), b.tests.size());
  for (std::size_t i = 0; i < a.tests.size(); ++i) EXPECT_EQ(a.tests[i].p, b.tests[i].p) << i;
}

// The whole plan on a committed windows.csv against the same tests done in base R (make_fixtures.R).
TEST(AnalysisPlanEndToEnd, MatchesRReferenceOnSyntheticWindowsCsv) {
  constexpr double kStatRelTol = 1e-9;  // same formulas; rank sums and W differ from R by rounding only
  constexpr double kPRelTol = 1e-6;     // the bar for p-values
  const stats::WindowsTable table =
      read_windows_table(testing::source_path("tests/stats/fixtures/windows_synthetic.csv"));
  const stats::AnalysisResults results = stats::run_analysis_plan(table, stats::paper_analysis_plan());
  std::map<std::string, const stats::StatRow*> by_key;
  for (const stats::StatRow& r : results.tests)
    by_key[r.test + "|" + r.model + "|" + r.axis + "|" + r.component + "|" + r.factor + "|" + r.group_a + "|" +
           r.group_b] = &r;
  const auto reference = testing::read_fixture("plan_reference.csv");
  ASSERT_EQ(reference.size(), 205u);
  testing::WorstRelative worst_stat("plan statistics"), worst_p("plan p-values");
  for (const auto& ref : reference) {
    const std::string key = ref.at("test") + "|" + ref.at("model") + "|" + ref.at("axis") + "|" + ref.at("component") +
                            "|" + ref.at("factor") + "|" + ref.at("group_a") + "|" + ref.at("group_b");
    SCOPED_TRACE(key);
    const auto it = by_key.find(key);
    ASSERT_NE(it, by_key.end());
    EXPECT_TRUE(testing::near_relative(it->second->statistic, testing::num(ref, "statistic"), kStatRelTol));
    EXPECT_TRUE(testing::near_relative(it->second->p, testing::num(ref, "p"), kPRelTol));
    worst_stat.add(it->second->statistic, testing::num(ref, "statistic"));
    worst_p.add(it->second->p, testing::num(ref, "p"));
  }
}

TEST(WindowsTable, ErrorsNameFileAndLine) {
  const std::string header =
      "trial,plane,excitation,rom_deg,window,start,model,axis,x,y,z,err_deg,err_transverse_deg,err_frontal_deg,"
      "err_sagittal_deg,sensor_x,sensor_y,sensor_z,cost,iterations,converged\n";
  const std::string good = "T1,vertical,slow,60,0,0,hinge_norm,femur_flexion,1,0,0,2.5,1.0,-2.0,,0,0,1,0.1,5,1\n";
  EXPECT_NO_THROW(parse_windows_table(header + good, "w.csv"));
  auto expect_error = [&](const std::string& text, long line, const std::string& fragment) {
    try {
      parse_windows_table(text, "w.csv");
      ADD_FAILURE() << "no error for: " << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), "w.csv");
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error("trial,plane\nT1,vertical\n", 1, "missing column 'excitation'");
  expect_error(header + good + "T1,vertical,slow,60,1,0,hinge_norm,femur_flexion,1,0,0,abc,1,2,,0,0,1,0,5,1\n", 3,
               "err_deg");
  expect_error(header + good + "T1,vertical,slow,60,1,0,hinge_norm,femur_flexion,1,0,0,2,1,2,,0,0,1,0,5,maybe\n", 3,
               "converged");
  expect_error(header + "T1,vertical,slow,60,1,0,seel,femur_flexion,1,0,0,2,1,2,,0,0,1,0,5,1\n", 2, "unknown model");
  expect_error(header + "T1,vertical,slow,60,1,0,hinge_norm,femur_flexion,1,0,0,2,1,2\n", 2, "fields");
  expect_error(header + "T1,vertical,slow,,1,0,hinge_norm,femur_flexion,1,0,0,2,1,2,,0,0,1,0,5,1\n", 2, "rom_deg");
  EXPECT_THROW(read_windows_table("/nonexistent/windows.csv"), InputError);
}

TEST(AnalysisPlanYaml, ConfigFileIsThePapersPlan) {
  const stats::AnalysisPlan file = read_analysis_plan_file(testing::source_path("config/analysis.yaml"));
  const stats::AnalysisPlan paper = stats::paper_analysis_plan();
  EXPECT_EQ(analysis_plan_to_json(file), analysis_plan_to_json(paper));
}

TEST(AnalysisPlanYaml, BuiltInCopyIsTheConfigFile) {
  // The binary carries config/analysis.yaml byte for byte, and its plan is the paper's.
  EXPECT_EQ(std::string(embedded_analysis_yaml()),
            read_text_file(testing::source_path("config/analysis.yaml"), "config/analysis.yaml"));
  EXPECT_EQ(analysis_plan_to_json(builtin_analysis_plan()), analysis_plan_to_json(stats::paper_analysis_plan()));
}

TEST(AnalysisPlanYaml, OverridesAndUnknownKeys) {
  const YamlDocument doc = YamlDocument::parse(
      "analysis:\n  alpha: 0.01\n  mann_whitney:\n    adjust: holm\n    comparisons:\n"
      "      - name: x\n        a: {model: two_axes, axis: tibia_rotation, component: total}\n"
      "        b: {model: two_axes_pca, axis: tibia_rotation, component: total}\n"
      "  kruskal_wallis:\n    factors: [plane]\n    post_hoc: {brown_forsythe_variances: false}\n",
      "plan.yaml");
  const stats::AnalysisPlan plan = parse_analysis_plan(doc, doc.root()["analysis"]);
  EXPECT_EQ(plan.alpha, 0.01);
  EXPECT_EQ(plan.mann_whitney_adjust, stats::PAdjust::holm);
  ASSERT_EQ(plan.comparisons.size(), 1u);
  EXPECT_EQ(plan.comparisons[0].b.model, "two_axes_pca");
  EXPECT_EQ(plan.factors, std::vector<std::string>{"plane"});
  EXPECT_FALSE(plan.post_hoc_brown_forsythe_variances);
  EXPECT_TRUE(plan.post_hoc_dunn);

  auto expect_error = [](const std::string& text, long line, const std::string& fragment) {
    const YamlDocument d = YamlDocument::parse(text, "plan.yaml");
    try {
      parse_analysis_plan(d, d.root()["analysis"]);
      ADD_FAILURE() << "no error for: " << text;
    } catch (const InputError& e) {
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error("analysis:\n  alpha: 0.05\n  alhpa: 0.01\n", 3, "unknown key 'alhpa'");
  expect_error("analysis:\n  kruskal_wallis:\n    post_hoc: {tukey: true}\n", 3, "tukey");
  expect_error("analysis:\n  kruskal_wallis:\n    factors: [plane, speed]\n", 3, "speed");
  expect_error(
      "analysis:\n  mann_whitney:\n    comparisons:\n      - name: x\n"
      "        a: {model: two_axes, axis: femur_flexion, component: sagittal}\n"
      "        b: {model: two_axes, axis: femur_flexion, component: total}\n",
      5, "does not exist");
}

TEST(StatsWriter, WritesTheThreeFilesWithExactHeaders) {
  const auto dir = scratch("writer");
  const stats::AnalysisPlan plan = stats::paper_analysis_plan();
  const stats::AnalysisResults results = stats::run_analysis_plan(synthetic_windows(), plan);
  write_stats(dir, results, plan, "windows.csv");
  const std::string csv = slurp(dir / "stats.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), kStatsCsvHeader);
  EXPECT_EQ(static_cast<std::size_t>(std::count(csv.begin(), csv.end(), '\n')), results.tests.size() + 1);
  const std::string desc = slurp(dir / "descriptives.csv");
  EXPECT_EQ(desc.substr(0, desc.find('\n')), kDescriptivesCsvHeader);
  const nlohmann::json json = nlohmann::json::parse(slurp(dir / "stats.json"));
  EXPECT_EQ(json["tests"].size(), results.tests.size());
  EXPECT_EQ(json["descriptives"].size(), results.descriptives.size());
  EXPECT_EQ(json["input"]["rows_unconverged"], results.rows_unconverged);
  EXPECT_EQ(json["tests"][0]["p"].get<double>(), results.tests[0].p);
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".partial"), std::string::npos) << entry.path();
  std::filesystem::remove_all(dir);
}

TEST(StatsCommand, RunsThePlanBesideTheInputAndReportsBadInputWithExitCode2) {
  const char* binary = std::getenv("IMUALIGN_BINARY");
  if (binary == nullptr) GTEST_SKIP() << "IMUALIGN_BINARY not set (run through ctest)";
  const auto dir = scratch("cli");
  { std::ofstream(dir / "windows.csv") << to_windows_csv(synthetic_windows()); }
  const std::string cmd = std::string(binary) + " -q stats " + (dir / "windows.csv").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const std::string csv = slurp(dir / "stats.csv");
  EXPECT_EQ(csv.substr(0, csv.find('\n')), kStatsCsvHeader);
  EXPECT_TRUE(std::filesystem::exists(dir / "stats.json"));
  EXPECT_TRUE(std::filesystem::exists(dir / "descriptives.csv"));

  std::ofstream(dir / "bad.csv") << "trial,plane\nT1,vertical\n";
  const std::string bad = std::string(binary) + " -q stats " + (dir / "bad.csv").string() + " --out " +
                          (dir / "out").string() + " 2>/dev/null";
  const int status = std::system(bad.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_FALSE(std::filesystem::exists(dir / "out" / "stats.csv"));
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace imualign
