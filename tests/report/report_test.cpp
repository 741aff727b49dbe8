// The report from fixture tables (tests/report/fixtures/results, made by make_fixtures.R): every table and figure
// present, every number equal to the one recomputed here from windows.csv / stats.csv / paper-values.yaml,
// report.html and every SVG well-formed XML, and a headless-browser screenshot that is not blank.
#include "imualign/report/report.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>

#include "imualign/core/error.h"
#include "report/xml_lite.h"
#include "support/command.h"
#include "support/matchers.h"

namespace imualign::report {
namespace {

namespace fs = std::filesystem;
using imualign::testing::parse_xml;
using imualign::testing::XmlElement;

// Means and SDs are printed with 2 decimals: a correct cell is within half a unit of the last digit.
constexpr double kTwoDecimals = 0.005 + 1e-9;
// p-values are printed with 3 decimals.
constexpr double kThreeDecimals = 0.0005 + 1e-9;
// A screenshot with content compresses far worse than a blank page of the same size; 5x is a wide margin
// (measured with the fixture: blank 22 KB, this report 717 KB at 1200 x 4000).
constexpr double kScreenshotContentRatio = 5.0;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> split(const std::string& line, char sep) {
  std::vector<std::string> out;
  std::string cell;
  std::istringstream in(line);
  while (std::getline(in, cell, sep)) out.push_back(cell);
  if (!line.empty() && line.back() == sep) out.push_back("");
  return out;
}

// The fixture CSVs have no quoted fields, so a plain split is an independent reader.
struct Csv {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int col(const std::string& n) const {
    for (std::size_t i = 0; i < header.size(); ++i)
      if (header[i] == n) return static_cast<int>(i);
    return -1;
  }
};
Csv read_csv_plain(const fs::path& p) {
  Csv c;
  std::istringstream in(slurp(p));
  std::string line;
  std::getline(in, line);
  c.header = split(line, ',');
  while (std::getline(in, line))
    if (!line.empty()) c.rows.push_back(split(line, ','));
  return c;
}

// Mean and SD of absolute errors of a group, straight from windows.csv.
std::pair<double, double> expected_mean_sd(const Csv& w, const std::vector<std::string>& key, std::size_t* n_out) {
  const std::string model = key[0], axis = key[1], component = key[2];
  const std::string column = component == "total" ? "err_deg" : "err_" + component + "_deg";
  std::vector<double> v;
  for (const auto& r : w.rows) {
    if (r[w.col("model")] != model || r[w.col("axis")] != axis) continue;
    if (key.size() == 5) {
      const std::string level = r[w.col(key[3])];
      if (key[3] == "rom_deg" ? std::atof(level.c_str()) != std::atof(key[4].c_str()) : level != key[4]) continue;
    }
    const std::string cell = r[w.col(column)];
    if (!cell.empty()) v.push_back(std::abs(std::atof(cell.c_str())));
  }
  double mean = 0;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  double ss = 0;
  for (double x : v) ss += (x - mean) * (x - mean);
  if (n_out) *n_out = v.size();
  return {mean, std::sqrt(ss / (static_cast<double>(v.size()) - 1))};
}

// One report per source, made once and shared by the tests of that source:
//  "fixture": write_report on the committed fixture tables (tests/report/fixtures/results);
//  "sample_trials": `imualign run` on a copy of the committed phantom study, i.e. the whole pipeline in CI.
struct ReportRun {
  fs::path dir;
  ReportFiles files;
};

std::map<std::string, std::unique_ptr<ReportRun>>& report_runs() {
  static std::map<std::string, std::unique_ptr<ReportRun>> runs;
  return runs;
}

const ReportRun& report_run(const std::string& source) {
  auto& runs = report_runs();
  if (auto it = runs.find(source); it != runs.end()) return *it->second;
  auto run = std::make_unique<ReportRun>();
  const fs::path root = fs::temp_directory_path() / ("imualign-report-test-" + source + "-" + std::to_string(::getpid()));
  fs::remove_all(root);
  fs::create_directories(root);
  ReportOptions options;  // the built-in published values: the report needs no file beside the binary
  if (source == "fixture") {
    run->dir = root;
    for (const auto& e : fs::directory_iterator(imualign::testing::source_path("tests/report/fixtures/results")))
      fs::copy_file(e.path(), root / e.path().filename());
    run->files = write_report(root, options);
  } else {
    const fs::path sample = imualign::testing::source_path("sample_trials");
    for (const char* f : {"study.yaml", "specimen.yaml"}) fs::copy_file(sample / f, root / f);
    fs::copy(sample / "trials", root / "trials", fs::copy_options::recursive);
    const auto r = imualign::testing::run_imualign("--quiet run '" + (root / "study.yaml").string() + "'");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    run->dir = root / "results";
    // `imualign report` regenerates the report from the tables alone, byte for byte.
    const std::string html = slurp(run->dir / "report.html");
    const std::string md = slurp(run->dir / "summary.md");
    run->files = write_report(run->dir, options);
    EXPECT_EQ(slurp(run->dir / "report.html"), html);
    EXPECT_EQ(slurp(run->dir / "summary.md"), md);
    // Paths are relative to the study: no absolute path of this machine in the outputs.
    for (const char* f : {"report.html", "summary.md", "run.json"})
      EXPECT_EQ(slurp(run->dir / f).find(root.string()), std::string::npos) << f << " names " << root;
  }
  return *runs.emplace(source, std::move(run)).first->second;
}

// Removes every report folder at exit.
class ReportCleanup : public ::testing::Environment {
 public:
  void TearDown() override {
    for (auto& [source, run] : report_runs())
      fs::remove_all(source == "fixture" ? run->dir : run->dir.parent_path());
  }
};
const auto* const kCleanup = ::testing::AddGlobalTestEnvironment(new ReportCleanup);

class ReportTest : public ::testing::TestWithParam<std::string> {
 protected:
  void SetUp() override {
    const ReportRun& run = report_run(GetParam());
    dir_ = run.dir;
    files_ = &run.files;
  }
  fs::path dir_;
  const ReportFiles* files_ = nullptr;
};
INSTANTIATE_TEST_SUITE_P(Sources, ReportTest, ::testing::Values("fixture", "sample_trials"));

// Tests of the fixture's planted content.
class FixtureReportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ReportRun& run = report_run("fixture");
    dir_ = run.dir;
    files_ = &run.files;
  }
  fs::path dir_;
  const ReportFiles* files_ = nullptr;
};

TEST_P(ReportTest, WritesEveryFileAndFigure) {
  EXPECT_TRUE(fs::is_regular_file(dir_ / "summary.md"));
  EXPECT_TRUE(fs::is_regular_file(dir_ / "report.html"));
  // Both sources: hinge_norm, hinge_rotation (femur), two_axes (femur, tibia): 4 model x axis, 2 planes each -> 8 axis
  // figures, and 4 factor figures; a windows.csv with the trust columns adds the error-vs-uncertainty figure, and
  // an angles.csv (written by run's knee-angle stage) the knee-angle figure.
  const bool has_trust = read_csv_plain(dir_ / "windows.csv").col("trust") >= 0;
  const bool has_angles = fs::is_regular_file(dir_ / "angles.csv");
  ASSERT_EQ(files_->figures.size(), 12u + (has_trust ? 1u : 0u) + (has_angles ? 1u : 0u));
  if (has_trust) {
    EXPECT_TRUE(fs::is_regular_file(dir_ / "figures" / "trust_error_vs_uncertainty.svg"));
  }
  if (has_angles) {
    EXPECT_TRUE(fs::is_regular_file(dir_ / "figures" / "knee_angles.svg"));
  }
  for (const fs::path& f : files_->figures) EXPECT_TRUE(fs::is_regular_file(f)) << f;
  EXPECT_TRUE(fs::is_regular_file(dir_ / "figures" / "axis_hinge_rotation_femur_flexion_transverse.svg"));
  EXPECT_TRUE(fs::is_regular_file(dir_ / "figures" / "axis_two_axes_tibia_rotation_sagittal.svg"));
  EXPECT_TRUE(fs::is_regular_file(dir_ / "figures" / "factors_two_axes_tibia_rotation.svg"));
}

TEST_P(ReportTest, EverySvgIsWellFormedXmlWithLabels) {
  for (const fs::path& f : files_->figures) {
    std::unique_ptr<XmlElement> root;
    ASSERT_NO_THROW(root = parse_xml(slurp(f))) << f;
    EXPECT_EQ(root->name, "svg") << f;
    EXPECT_GE(testing::count_elements(*root, "text"), 10u) << f << ": axis labels, tick labels, title and legend are text";
  }
  const std::string svg = slurp(dir_ / "figures" / "axis_hinge_rotation_femur_flexion_transverse.svg");
  const auto root = parse_xml(svg);
  EXPECT_NE(root->text.find("truth axis"), std::string::npos);
  EXPECT_NE(root->text.find("unit-vector component"), std::string::npos);
  EXPECT_NE(root->text.find("mixed"), std::string::npos);
  const auto bars = parse_xml(slurp(dir_ / "figures" / "factors_hinge_rotation_femur_flexion.svg"));
  EXPECT_NE(bars->text.find("absolute error (°)"), std::string::npos);
  EXPECT_NE(bars->text.find("frontal error"), std::string::npos);
}

TEST_P(ReportTest, HtmlIsWellFormedXhtmlWithEveryTableAndInlineFigure) {
  std::unique_ptr<XmlElement> root;
  ASSERT_NO_THROW(root = parse_xml(slurp(dir_ / "report.html")));
  EXPECT_EQ(root->name, "html");
  const testing::HtmlFacts html = testing::html_facts(*root);
  const std::set<std::string>& ids = html.ids;
  EXPECT_TRUE(html.duplicate_ids.empty()) << "duplicate id " << html.duplicate_ids.front();
  EXPECT_EQ(html.scripts, 0u);
  EXPECT_EQ(html.links, 0u) << "no external stylesheet";
  EXPECT_EQ(html.svgs, files_->figures.size());
  EXPECT_EQ(html.external, 0u) << "self-contained: no network references";
  for (const char* id :
       {"paper-findings", "headline", "breakdown-hinge_norm-femur_flexion", "breakdown-hinge_rotation-femur_flexion",
        "breakdown-two_axes-femur_flexion", "breakdown-two_axes-tibia_rotation", "kruskal-wallis", "post-hoc",
        "alignment", "flagged", "timing", "figures", "configuration"})
    EXPECT_TRUE(ids.count(id)) << "missing section " << id;
}

TEST_P(ReportTest, EveryNumberInTheHtmlEqualsItsSource) {
  const Csv windows = read_csv_plain(dir_ / "windows.csv");
  const std::vector<std::string> stats_lines = [&] {
    std::vector<std::string> lines;
    std::istringstream in(slurp(dir_ / "stats.csv"));
    std::string l;
    while (std::getline(in, l)) lines.push_back(l);
    return lines;
  }();
  const Csv stats = read_csv_plain(dir_ / "stats.csv");
  const YAML::Node paper = YAML::LoadFile(imualign::testing::source_path("config/paper-values.yaml"));

  const auto root = parse_xml(slurp(dir_ / "report.html"));
  std::vector<const XmlElement*> all;
  root->collect(all);
  std::map<std::string, std::size_t> checked;
  for (const XmlElement* e : all) {
    const std::string* key = e->attribute("data-key");
    if (!key) continue;
    const std::vector<std::string> parts = split(*key, ':');
    const std::string kind = parts[0];
    SCOPED_TRACE(*key + " = '" + e->text + "'");
    if (kind == "desc" || kind == "n") {
      const std::vector<std::string> group = split(parts[1], '/');
      std::size_t n = 0;
      const auto [mean, sd] = expected_mean_sd(windows, group, &n);
      if (kind == "n") {
        EXPECT_EQ(e->text, std::to_string(n));
      } else {
        double shown_mean = 0, shown_sd = 0;
        ASSERT_EQ(std::sscanf(e->text.c_str(), "%lf ± %lf", &shown_mean, &shown_sd), 2);
        EXPECT_NEAR(shown_mean, mean, kTwoDecimals);
        EXPECT_NEAR(shown_sd, sd, kTwoDecimals);
      }
    } else if (kind == "stats") {
      const long line = std::stol(parts[1]);
      const std::vector<std::string> row = split(stats_lines.at(static_cast<std::size_t>(line - 1)), ',');
      const double value = std::atof(row.at(static_cast<std::size_t>(stats.col(parts[2]))).c_str());
      if (parts[2] == "p" || parts[2] == "p_adjusted") {
        if (e->text.rfind("< 0.001", 0) == 0) {
          EXPECT_LT(value, 0.001);
        } else {
          EXPECT_NEAR(std::atof(e->text.c_str()), value, kThreeDecimals);
        }
      } else {
        const double tol = parts[2] == "effect" ? kThreeDecimals : kTwoDecimals;
        EXPECT_NEAR(std::atof(e->text.c_str()), value, tol);
      }
    } else if (kind == "paper") {
      const std::vector<std::string> k = split(parts[1], '/');
      bool found = false;
      for (const YAML::Node& c : paper["cells"]) {
        if (c["model"].as<std::string>() != k[0] || c["axis"].as<std::string>() != k[1] ||
            c["component"].as<std::string>() != k[2])
          continue;
        if ((k.size() == 5) != bool(c["factor"])) continue;
        if (k.size() == 5 && (c["factor"].as<std::string>() != k[3] || c["level"].as<std::string>() != k[4])) continue;
        found = true;
        double m = 0, s = 0;
        ASSERT_EQ(std::sscanf(e->text.c_str(), "%lf ± %lf", &m, &s), 2);
        EXPECT_DOUBLE_EQ(m, c["mean_deg"].as<double>());
        EXPECT_DOUBLE_EQ(s, c["sd_deg"].as<double>());
      }
      EXPECT_TRUE(found);
    } else if (kind.rfind("trust-", 0) == 0) {
      // The trust table: counts and medians over the rows of one model and axis. `trust` and `axis_sd_deg` follow
      // `termination`, whose quoted text may hold commas, so they are counted from the end of the row.
      const std::vector<std::string> group = split(parts[1], '/');
      const std::string what = kind.substr(6);
      auto from_end = [&](const std::vector<std::string>& row, const std::string& column) -> const std::string& {
        return row.at(row.size() - (windows.header.size() - static_cast<std::size_t>(windows.col(column))));
      };
      std::size_t n = 0;
      std::vector<double> ok_err, other_err, sd;
      std::map<std::string, std::size_t> words;
      for (const auto& row : windows.rows) {
        if (row[windows.col("model")] != group[0] || row[windows.col("axis")] != group[1]) continue;
        ++n;
        const std::string& trust = from_end(row, "trust");
        ++words[trust];
        (trust == "ok" ? ok_err : other_err).push_back(std::atof(row[windows.col("err_deg")].c_str()));
        sd.push_back(std::atof(from_end(row, "axis_sd_deg").c_str()));
      }
      auto median_of = [](std::vector<double> v) {
        std::sort(v.begin(), v.end());
        return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
      };
      auto expect_median = [&](const std::vector<double>& v) {
        if (v.empty()) {
          EXPECT_EQ(e->text, "—");
        } else {
          EXPECT_NEAR(std::atof(e->text.c_str()), median_of(v), kTwoDecimals);
        }
      };
      if (what == "n") {
        EXPECT_EQ(e->text, std::to_string(n));
      } else if (what == "ok-median") {
        expect_median(ok_err);
      } else if (what == "other-median") {
        expect_median(other_err);
      } else if (what == "sd-median") {
        expect_median(sd);
      } else {
        EXPECT_EQ(e->text, std::to_string(words[what]));
      }
    } else if (kind.rfind("angles-", 0) == 0) {
      // The knee-angle table: run.json `knee_angles`, as produced and sign corrected.
      const nlohmann::json run = nlohmann::json::parse(slurp(dir_ / "run.json"));
      const nlohmann::json* row = nullptr;
      for (const auto& r : run.at("knee_angles"))
        if (r.at("trial") == parts[1]) row = &r;
      ASSERT_NE(row, nullptr);
      const std::string what = kind.substr(7);
      if (what == "n") {
        EXPECT_EQ(e->text, (*row)["as_produced"]["samples"].dump());
      } else if (what == "sign") {
        EXPECT_EQ(e->text, (*row)["sign_agrees"].get<bool>() ? "yes" : "no");
      } else {
        const bool corrected = what.size() > 10 && what.substr(what.size() - 10) == "-corrected";
        const std::string metric = corrected ? what.substr(0, what.size() - 10) : what;
        const nlohmann::json& c = (*row)[corrected ? "sign_corrected" : "as_produced"];
        const double value = c[metric == "rmse" ? "rmse_deg" : "correlation"].get<double>();
        EXPECT_NEAR(std::atof(e->text.c_str()), value, metric == "rmse" ? kTwoDecimals : kThreeDecimals);
      }
    } else if (kind == "finding" || kind == "median") {
      // findings: checked by PaperFindings below; medians: by the library's unit test of summarize().
    } else {
      ADD_FAILURE() << "unknown data-key kind " << kind;
    }
    ++checked[kind];
  }
  // Both sources: 4 model x axis with 3 components each = 12 headline cells, plus 8 levels x 12 breakdown cells.
  EXPECT_EQ(checked["desc"], 12u + 8u * 12u);
  EXPECT_GE(checked["stats"], 40u);
  EXPECT_EQ(checked["paper"], 18u) << "every published cell of paper-values.yaml is shown";
}

TEST_P(ReportTest, MarkdownHeadlineCarriesTheSameNumbers) {
  const Csv windows = read_csv_plain(dir_ / "windows.csv");
  const std::string md = slurp(dir_ / "summary.md");
  const std::size_t start = md.find("## Headline");
  ASSERT_NE(start, std::string::npos);
  std::istringstream in(md.substr(start));
  std::string line;
  const std::map<std::string, std::string> models{{"hinge, Eq. (2)", "hinge_norm"},
                                                  {"hinge, Eq. (3)", "hinge_rotation"},
                                                  {"two axes (Norden, iterative)", "two_axes"}};
  const std::map<std::string, std::string> axes{{"femur flexion axis", "femur_flexion"},
                                                {"tibia rotation axis", "tibia_rotation"}};
  std::size_t rows = 0;
  while (std::getline(in, line)) {
    if (line.rfind("| ", 0) != 0) {
      if (rows > 0) break;
      continue;
    }
    std::vector<std::string> cells;
    for (const std::string& c : split(line.substr(1), '|')) {
      const auto first = c.find_first_not_of(' ');
      if (first != std::string::npos) cells.push_back(c.substr(first, c.find_last_not_of(' ') - first + 1));
    }
    if (cells.size() < 5) continue;
    if (!models.count(cells[0])) continue;
    std::size_t n = 0;
    const auto [mean, sd] = expected_mean_sd(windows, {models.at(cells[0]), axes.at(cells[1]), cells[2]}, &n);
    EXPECT_EQ(cells[3], std::to_string(n));
    double m = 0, s = 0;
    ASSERT_EQ(std::sscanf(cells[4].c_str(), "%lf ± %lf", &m, &s), 2) << line;
    EXPECT_NEAR(m, mean, kTwoDecimals) << line;
    EXPECT_NEAR(s, sd, kTwoDecimals) << line;
    ++rows;
  }
  EXPECT_EQ(rows, 12u);
  for (const char* section : {"## Paper findings", "## By protocol factor: hinge, Eq. (3), femur flexion axis",
                              "## Kruskal–Wallis tests", "## Post hoc", "## Sensor-to-cluster alignment",
                              "## Flagged windows", "## Figures", "## Configuration of the run"})
    EXPECT_NE(md.find(section), std::string::npos) << section;
  for (const fs::path& f : files_->figures)
    EXPECT_NE(md.find("(figures/" + f.filename().string() + ")"), std::string::npos) << f;
}

TEST_F(FixtureReportTest, PaperFindingsFollowThePlantedEffects) {
  std::map<std::string, bool> reproduced;
  for (const FindingResult& f : files_->findings) reproduced[f.id] = f.reproduced;
  // The fixture follows the paper except for an excitation effect on the two-axes tibia sagittal error.
  EXPECT_TRUE(reproduced.at("eq2_worse_than_eq3"));
  EXPECT_TRUE(reproduced.at("eq3_frontal_gt_transverse"));
  EXPECT_TRUE(reproduced.at("two_axes_femur_frontal_gt_transverse"));
  EXPECT_FALSE(reproduced.at("two_axes_no_excitation_effect"));
}

TEST_P(ReportTest, EveryPaperFindingIsShownAndNeverHidden) {
  ASSERT_EQ(files_->findings.size(), 11u);
  const std::string html = slurp(dir_ / "report.html");
  const std::string md = slurp(dir_ / "summary.md");
  for (const FindingResult& f : files_->findings) {
    const std::string cell = "data-key=\"finding:" + f.id + ":reproduced\" class=\"" +
                             std::string(f.reproduced ? "yes" : "no") + "\">" + (f.reproduced ? "yes" : "no") + "<";
    EXPECT_NE(html.find(cell), std::string::npos) << f.id;
    EXPECT_NE(md.find(f.sentence.substr(0, 40)), std::string::npos) << f.id;
    if (!f.reproduced) {
      EXPECT_FALSE(f.reason.empty()) << f.id;
    }
  }
}

TEST_F(FixtureReportTest, FlaggedAndUnconvergedWindowsAreListed) {
  const std::string html = slurp(dir_ / "report.html");
  EXPECT_NE(html.find("window contains 3 invalid frames"), std::string::npos);
  EXPECT_NE(html.find("not converged (windows.csv line 8)"), std::string::npos);
}

TEST_P(ReportTest, XmllintAcceptsHtmlAndSvgWhenInstalled) {
  if (!fs::exists("/usr/bin/xmllint")) GTEST_SKIP() << "xmllint (Debian libxml2-utils) not installed";
  std::string cmd = "/usr/bin/xmllint --noout '" + (dir_ / "report.html").string() + "'";
  for (const fs::path& f : files_->figures) cmd += " '" + f.string() + "'";
  EXPECT_EQ(std::system((cmd + " 2>&1").c_str()), 0) << cmd;
}

TEST_P(ReportTest, HeadlessChromiumScreenshotIsNotBlank) {
  const fs::path chromium = "/usr/bin/chromium";
  if (!fs::exists(chromium)) GTEST_SKIP() << "chromium not installed (apt-get install chromium): render check skipped";
  auto shoot = [&](const fs::path& page, const fs::path& png) {
    const std::string cmd = chromium.string() +
                            " --headless --no-sandbox --disable-gpu --disable-background-networking "
                            "--hide-scrollbars --window-size=1200,4000 --screenshot='" +
                            png.string() + "' 'file://" + page.string() + "' > /dev/null 2>&1";
    return std::system(cmd.c_str());
  };
  const fs::path blank_html = dir_ / "blank.html";
  std::ofstream(blank_html) << "<!DOCTYPE html><html><head><title>b</title></head><body></body></html>\n";
  ASSERT_EQ(shoot(blank_html, dir_ / "blank.png"), 0);
  ASSERT_EQ(shoot(dir_ / "report.html", dir_ / "report.png"), 0);
  const auto blank = static_cast<double>(fs::file_size(dir_ / "blank.png"));
  const auto report = static_cast<double>(fs::file_size(dir_ / "report.png"));
  EXPECT_GT(report, kScreenshotContentRatio * blank) << "report " << report << " B vs blank " << blank << " B";
}

TEST(ReportInput, MissingWindowsCsvIsAnInputError) {
  const fs::path empty = fs::temp_directory_path() / ("imualign-report-empty-" + std::to_string(::getpid()));
  fs::create_directories(empty);
  ReportOptions options;
  try {
    write_report(empty, options);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("windows.csv"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(empty / "report.html"));
  fs::remove_all(empty);
}

// `imualign run` writes angles.csv on another thread; the report reads it only after wait_for_angles returns,
// and an error raised there fails the whole report with nothing written.
TEST(ReportInput, AnglesAreReadAfterWaitForAngles) {
  const fs::path dir = fs::temp_directory_path() / ("imualign-report-wait-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  for (const auto& e : fs::directory_iterator(imualign::testing::source_path("tests/report/fixtures/results")))
    fs::copy_file(e.path(), dir / e.path().filename());
  ReportOptions options;
  int waits = 0;
  options.wait_for_angles = [&] {
    ++waits;
    EXPECT_FALSE(fs::exists(dir / "figures")) << "nothing is written before the angles are in";
    std::ofstream(dir / "angles.csv") << "trial,time_s,flexion_deg,optical_flexion_deg\nT01,0,1,2\nT01,0.01,3,4\n";
  };
  const ReportFiles files = write_report(dir, options);
  EXPECT_EQ(waits, 1);
  EXPECT_TRUE(fs::is_regular_file(dir / "figures" / "knee_angles.svg"));
  EXPECT_EQ(std::count(files.figures.begin(), files.figures.end(), dir / "figures" / "knee_angles.svg"), 1);

  fs::remove_all(dir / "figures");
  fs::remove(dir / "report.html");
  fs::remove(dir / "summary.md");
  options.wait_for_angles = [] { throw RuntimeFailure("angles.csv: disk full"); };
  try {
    write_report(dir, options);
    ADD_FAILURE() << "expected the writer's error";
  } catch (const RuntimeFailure& e) {
    EXPECT_NE(std::string(e.what()).find("disk full"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir / "report.html"));
  EXPECT_FALSE(fs::exists(dir / "figures"));
  fs::remove_all(dir);
}

TEST(ReportInput, CliOnFolderWithoutWindowsCsvExitsWithCode2) {
  const char* binary = std::getenv("IMUALIGN_BINARY");
  if (!binary || !fs::exists(binary)) GTEST_SKIP() << "IMUALIGN_BINARY not built";
  const fs::path empty = fs::temp_directory_path() / ("imualign-report-cli-" + std::to_string(::getpid()));
  fs::create_directories(empty);
  const std::string err = (empty / "stderr.txt").string();
  const int status = std::system((std::string(binary) + " report '" + empty.string() + "' 2> '" + err + "'").c_str());
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 2);
  const std::string message = slurp(err);
  EXPECT_NE(message.find("imualign: error:"), std::string::npos) << message;
  EXPECT_NE(message.find("windows.csv"), std::string::npos) << message;
  fs::remove_all(empty);
}

TEST(ReportInput, BrokenRowNamesFileAndLine) {
  const fs::path dir = fs::temp_directory_path() / ("imualign-report-broken-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "windows.csv") << "trial,plane,excitation,rom_deg,window,start,model,axis,err_deg,"
                                        "err_transverse_deg,err_frontal_deg,err_sagittal_deg,converged\n"
                                        "T1,vertical,slow,60,1,0,hinge_norm,femur_flexion,abc,1,2,,1\n";
  try {
    read_results_folder(dir);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), 2);
    EXPECT_NE(e.message().find("err_deg"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace imualign::report
