// The sweep report on a tiny sweep with one parameter known to matter and one known to matter little: the effects
// table ranks them in that order with p-values beyond stated bounds; every number of sweep-effects.csv and every
// per-level cell of the HTML equals the value recomputed here from sweep.csv by an independent reader; the
// figures and the HTML are well-formed XML; a malformed sweep.csv or sweep.json is an InputError naming file and
// line and leaves the previous report untouched.
#include "imualign/report/sweep_report.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "imualign/core/error.h"
#include "imualign/report/sweep_figures.h"
#include "imualign/stats/kruskal_wallis.h"
#include "imualign/stats/p_adjust.h"
#include "imualign/stats/spearman.h"
#include "report/sweep_fixture.h"
#include "report/xml_lite.h"
#include "support/matchers.h"

namespace imualign::report {
namespace {
namespace fs = std::filesystem;
using imualign::testing::parse_xml;
using imualign::testing::XmlElement;

// Perfect separation of 20 units at offset 0 from 20 at offset 8 gives H = 29.3 (p = 6e-8); Holm multiplies by at
// most 3 parameters. 1e-4 leaves a margin of three orders of magnitude for a less than perfect separation.
constexpr double kKnownEffectMaxPAdjusted = 1e-4;
// Windows of 450 and 500 samples of a noise-free hinge give errors that differ by thousandths of a degree, far
// below the differences between specimens: the conventional alpha, 0.05, is the bound a reader would use.
constexpr double kSmallEffectMinP = 0.05;
// The femur error against the anatomical axis moves by the offset (8°) for a near-perfect estimator; 0.05° is
// far above the noise-free hinge's estimation error (about 0.001° here) and far below any other effect.
constexpr double kOffsetShiftDeg = 8.0;
constexpr double kOffsetShiftTolDeg = 0.05;
// The report and this test compute the same statistics from the same doubles, in another order of summation.
constexpr double kRelTol = 1e-9;

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// An independent CSV reader: split on commas, with double-quoted fields ("" for a quote).
std::vector<std::string> split_csv_line(const std::string& line) {
  std::vector<std::string> out{""};
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        out.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        out.back() += c;
      }
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      out.emplace_back();
    } else {
      out.back() += c;
    }
  }
  return out;
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
};

Csv read_csv_plain(const fs::path& p) {
  Csv csv;
  std::istringstream in(slurp(p));
  std::string line;
  std::getline(in, line);
  csv.header = split_csv_line(line);
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const auto f = split_csv_line(line);
    std::map<std::string, std::string> row;
    for (std::size_t i = 0; i < csv.header.size() && i < f.size(); ++i) row[csv.header[i]] = f[i];
    csv.rows.push_back(std::move(row));
  }
  return csv;
}

double quantile7(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double h = (static_cast<double>(v.size()) - 1) * q;
  const auto lo = static_cast<std::size_t>(std::floor(h));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (h - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

// Unit medians recomputed from sweep.csv: (model, axis, component) -> unit "cell/replicate" -> median |error|.
struct Recomputed {
  std::map<std::string, std::map<std::string, double>> medians;
  std::map<std::string, std::map<std::string, std::string>> unit_values;  // unit -> parameter column -> text
};

Recomputed recompute(const Csv& sweep, const std::vector<std::string>& parameters) {
  std::map<std::string, std::map<std::string, std::vector<double>>> errors;
  Recomputed r;
  for (const auto& row : sweep.rows) {
    const std::string unit = row.at("cell") + "/" + row.at("replicate");
    for (const std::string& p : parameters) r.unit_values[unit][p] = row.at(p);
    for (const char* c : {"total", "transverse", "frontal", "sagittal"}) {
      const std::string column = std::string(c) == "total" ? "err_deg" : fmt::format("err_{}_deg", c);
      const std::string& text = row.at(column);
      if (text.empty()) continue;
      errors[row.at("model") + ":" + row.at("axis") + ":" + c][unit].push_back(std::abs(std::stod(text)));
    }
  }
  for (auto& [series, units] : errors)
    for (auto& [unit, v] : units) r.medians[series][unit] = quantile7(v, 0.5);
  return r;
}

::testing::AssertionResult near_rel(double actual, double expected) {
  if (std::isnan(actual) && std::isnan(expected)) return ::testing::AssertionSuccess();
  if (std::abs(actual - expected) <= kRelTol * std::max(1e-300, std::abs(expected)) || actual == expected)
    return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << actual << " vs recomputed " << expected;
}

class SweepReportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = new fs::path(fs::temp_directory_path() / ("imualign-sweep-report-" + std::to_string(::getpid())));
    fs::remove_all(*root_);
    const std::string err = imualign::testing::run_tiny_sweep(*root_);
    if (!err.empty()) {
      setup_error_ = new std::string(err);
      return;
    }
    files_ = new SweepReportFiles(write_sweep_report(*root_ / "out"));
  }
  static void TearDownTestSuite() {
    if (root_) fs::remove_all(*root_);
    delete root_;
    delete files_;
    delete setup_error_;
    root_ = nullptr;
    files_ = nullptr;
    setup_error_ = nullptr;
  }
  void SetUp() override {
    ASSERT_EQ(setup_error_, nullptr) << *setup_error_;
    ASSERT_NE(files_, nullptr);
  }
  static fs::path out() { return *root_ / "out"; }

  static fs::path* root_;
  static SweepReportFiles* files_;
  static std::string* setup_error_;
};
fs::path* SweepReportTest::root_ = nullptr;
SweepReportFiles* SweepReportTest::files_ = nullptr;
std::string* SweepReportTest::setup_error_ = nullptr;

TEST_F(SweepReportTest, RanksTheKnownEffectFirstWithPBeyondTheBounds) {
  const Csv effects = read_csv_plain(out() / "sweep-effects.csv");
  EXPECT_EQ(slurp(out() / "sweep-effects.csv").substr(0, slurp(out() / "sweep-effects.csv").find('\n')),
            "parameter,kind,model,axis,component,levels,n_units,statistic,p,p_adjusted,effect,effect_measure,"
            "median_low,median_high");
  // 3 parameters x (hinge_norm femur: 3 components + two_axes femur and tibia: 6) series.
  ASSERT_EQ(effects.rows.size(), 27u);
  for (const char* model : {"hinge_norm", "two_axes"}) {
    SCOPED_TRACE(model);
    std::ptrdiff_t offset_rank = -1, length_rank = -1;
    for (std::size_t i = 0; i < effects.rows.size(); ++i) {
      const auto& row = effects.rows[i];
      if (row.at("model") != model || row.at("axis") != "femur_flexion" || row.at("component") != "total") continue;
      if (row.at("parameter") == "knee.femur_frontal_offset_deg") {
        offset_rank = static_cast<std::ptrdiff_t>(i);
        EXPECT_LT(std::stod(row.at("p_adjusted")), kKnownEffectMaxPAdjusted);
        EXPECT_EQ(row.at("kind"), "grid");
        EXPECT_EQ(row.at("effect_measure"), "epsilon_squared");
        EXPECT_NEAR(std::stod(row.at("median_high")) - std::stod(row.at("median_low")), kOffsetShiftDeg,
                    kOffsetShiftTolDeg);
        std::printf("[ measured ] %s femur total: offset p = %s, p_adjusted = %s, epsilon^2 = %s\n", model,
                    row.at("p").c_str(), row.at("p_adjusted").c_str(), row.at("effect").c_str());
      }
      if (row.at("parameter") == "windows.length") {
        length_rank = static_cast<std::ptrdiff_t>(i);
        EXPECT_GT(std::stod(row.at("p")), kSmallEffectMinP);
        std::printf("[ measured ] %s femur total: windows.length p = %s, epsilon^2 = %s\n", model, row.at("p").c_str(),
                    row.at("effect").c_str());
      }
    }
    ASSERT_GE(offset_rank, 0);
    ASSERT_GE(length_rank, 0);
    EXPECT_LT(offset_rank, length_rank);
  }
  // The report opens with the ranked table, whose first row is the femur offset.
  const std::string html = slurp(out() / "sweep-report.html");
  const std::size_t table = html.find("id=\"largest-effects\"");
  ASSERT_NE(table, std::string::npos);
  EXPECT_LT(table, html.find("id=\"plan\""));
  EXPECT_NE(html.find("data-key=\"rank:1\">knee.femur_frontal_offset_deg<"), std::string::npos);
  EXPECT_EQ(files_->effects.front().key, "knee.femur_frontal_offset_deg");
}

TEST_F(SweepReportTest, EveryEffectEqualsTheValueRecomputedFromSweepCsv) {
  const Csv sweep = read_csv_plain(out() / "sweep.csv");
  const std::vector<std::string> parameters{"knee.femur_frontal_offset_deg", "windows.length",
                                            "knee.tibia_frontal_offset_deg"};
  const Recomputed rc = recompute(sweep, parameters);
  const Csv effects = read_csv_plain(out() / "sweep-effects.csv");
  std::size_t checked = 0;
  for (const auto& [series, units] : rc.medians) {
    SCOPED_TRACE(series);
    ASSERT_EQ(units.size(), imualign::testing::kTinySweepUnits);
    std::vector<double> p_values;
    std::map<std::string, std::map<std::string, double>> expected;  // parameter -> field -> value
    for (const std::string& param : parameters) {
      std::map<std::string, std::vector<double>> by_level;
      std::vector<double> x, y;
      for (const auto& [unit, median] : units) {
        const std::string& v = rc.unit_values.at(unit).at(param);
        by_level[v].push_back(median);
        x.push_back(std::stod(v));
        y.push_back(median);
      }
      auto& e = expected[param];
      if (param == "knee.tibia_frontal_offset_deg") {  // random numeric: Spearman, halves of the draws
        const stats::SpearmanResult s = stats::spearman(x, y);
        e["statistic"] = s.rho;
        e["p"] = s.p_value;
        e["effect"] = std::abs(s.rho);
        std::vector<std::size_t> order(x.size());
        for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
        std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return x[a] < x[b]; });
        std::vector<double> low, high;
        for (std::size_t k = 0; k < order.size(); ++k) (k < order.size() / 2 ? low : high).push_back(y[order[k]]);
        e["median_low"] = std::min(quantile7(low, 0.5), quantile7(high, 0.5));
        e["median_high"] = std::max(quantile7(low, 0.5), quantile7(high, 0.5));
      } else {
        std::vector<std::vector<double>> groups;
        double lo = INFINITY, hi = -INFINITY;
        for (const auto& [level, v] : by_level) {
          groups.push_back(v);
          lo = std::min(lo, quantile7(v, 0.5));
          hi = std::max(hi, quantile7(v, 0.5));
        }
        const stats::KruskalWallisResult kw = stats::kruskal_wallis(groups);
        e["statistic"] = kw.h;
        e["p"] = kw.p_value;
        e["effect"] = kw.h / (static_cast<double>(units.size()) - 1);
        e["median_low"] = lo;
        e["median_high"] = hi;
        e["levels"] = static_cast<double>(by_level.size());
      }
      p_values.push_back(e["p"]);
    }
    const std::vector<double> holm = stats::p_adjust(p_values, stats::PAdjust::holm);
    for (std::size_t i = 0; i < parameters.size(); ++i) expected[parameters[i]]["p_adjusted"] = holm[i];

    const auto parts = [&] {
      std::vector<std::string> out;
      std::stringstream ss(series);
      std::string part;
      while (std::getline(ss, part, ':')) out.push_back(part);
      return out;
    }();
    for (const auto& row : effects.rows) {
      if (row.at("model") != parts[0] || row.at("axis") != parts[1] || row.at("component") != parts[2]) continue;
      const auto& e = expected.at(row.at("parameter"));
      SCOPED_TRACE(row.at("parameter"));
      EXPECT_EQ(std::stoul(row.at("n_units")), units.size());
      for (const char* field : {"statistic", "p", "p_adjusted", "effect", "median_low", "median_high"})
        EXPECT_TRUE(near_rel(std::stod(row.at(field)), e.at(field))) << field;
      if (e.count("levels")) {
        EXPECT_EQ(std::stod(row.at("levels")), e.at("levels"));
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, effects.rows.size());
}

TEST_F(SweepReportTest, PerLevelCellsOfTheHtmlEqualTheRecomputedUnitMedians) {
  const Csv sweep = read_csv_plain(out() / "sweep.csv");
  const std::vector<std::string> grid{"knee.femur_frontal_offset_deg", "windows.length"};
  const Recomputed rc = recompute(sweep, grid);
  const auto root = parse_xml(slurp(out() / "sweep-report.html"));
  std::vector<const XmlElement*> all;
  root->collect(all);
  std::map<std::string, std::string> cells;
  for (const XmlElement* e : all)
    if (const std::string* key = e->attribute("data-key")) cells[*key] = e->text;
  std::size_t checked = 0;
  for (const auto& [series, units] : rc.medians)
    for (const std::string& param : grid) {
      std::map<std::string, std::vector<double>> by_level;
      for (const auto& [unit, median] : units) by_level[rc.unit_values.at(unit).at(param)].push_back(median);
      for (const auto& [level, v] : by_level) {
        const std::string base = fmt::format("level:{}:{}:{}", param, series, level);
        SCOPED_TRACE(base);
        ASSERT_TRUE(cells.count(base + ":median_iqr"));
        double mean = 0, ss = 0;
        for (double x : v) mean += x / static_cast<double>(v.size());
        for (double x : v) ss += (x - mean) * (x - mean);
        EXPECT_EQ(cells.at(base + ":n"), std::to_string(v.size()));
        EXPECT_EQ(cells.at(base + ":median_iqr"),
                  fmt::format("{:.2f} [{:.2f}, {:.2f}]", quantile7(v, 0.5), quantile7(v, 0.25), quantile7(v, 0.75)));
        EXPECT_EQ(cells.at(base + ":mean_sd"),
                  fmt::format("{:.2f} ± {:.2f}", mean, std::sqrt(ss / (static_cast<double>(v.size()) - 1))));
        ++checked;
      }
    }
  EXPECT_EQ(checked, 9u * 2 * 2);  // 9 series x 2 grid parameters x 2 levels
  EXPECT_EQ(cells.at("plan:units"), std::to_string(imualign::testing::kTinySweepUnits));
  EXPECT_EQ(cells.at("plan:rows"), std::to_string(sweep.rows.size()));
}

TEST_F(SweepReportTest, FiguresAndHtmlAreWellFormedXmlAndSelfContained) {
  // Per parameter x model x axis (3 x 3) and one heat map per model x axis for the one pair of grid parameters.
  ASSERT_EQ(files_->figures.size(), 9u + 3u);
  for (const fs::path& f : files_->figures) {
    std::unique_ptr<XmlElement> svg;
    ASSERT_NO_THROW(svg = parse_xml(slurp(f))) << f;
    EXPECT_EQ(svg->name, "svg") << f;
    EXPECT_GE(testing::count_elements(*svg, "text"), 8u) << f << ": title, axis and tick labels are text";
  }
  EXPECT_TRUE(fs::is_regular_file(out() / "figures" /
                                  "sweep_level_knee-femur_frontal_offset_deg_hinge_norm_femur_flexion.svg"));
  EXPECT_TRUE(fs::is_regular_file(out() / "figures" /
                                  "sweep_scatter_knee-tibia_frontal_offset_deg_two_axes_tibia_rotation.svg"));
  EXPECT_TRUE(fs::is_regular_file(
      out() / "figures" / "sweep_heat_knee-femur_frontal_offset_deg_windows-length_two_axes_femur_flexion.svg"));
  const auto heat = parse_xml(slurp(
      out() / "figures" / "sweep_heat_knee-femur_frontal_offset_deg_windows-length_hinge_norm_femur_flexion.svg"));
  EXPECT_NE(heat->text.find("°"), std::string::npos) << "cell values are printed";

  std::unique_ptr<XmlElement> root;
  ASSERT_NO_THROW(root = parse_xml(slurp(out() / "sweep-report.html")));
  const testing::HtmlFacts html = testing::html_facts(*root);
  const std::set<std::string>& ids = html.ids;
  EXPECT_TRUE(html.duplicate_ids.empty()) << "duplicate id " << html.duplicate_ids.front();
  EXPECT_EQ(html.scripts, 0u);
  EXPECT_EQ(html.svgs, files_->figures.size());
  EXPECT_EQ(html.external, 0u);
  for (const char* id : {"largest-effects", "plan", "levels-knee-femur_frontal_offset_deg", "levels-windows-length",
                         "levels-knee-tibia_frontal_offset_deg", "tests", "cells", "figures", "interactions", "claims"})
    EXPECT_TRUE(ids.count(id)) << "missing section " << id;
  const std::string text = root->text;
  EXPECT_NE(text.find("Unit of observation: one phantom study"), std::string::npos);
  EXPECT_NE(text.find("plan"), std::string::npos);
  const std::string md = slurp(out() / "sweep-summary.md");
  for (const char* heading : {"## Largest effects", "## The sweep", "## Tests per parameter", "## Cells",
                              "## Interactions", "## What the statistics claim"})
    EXPECT_NE(md.find(heading), std::string::npos) << heading;
  EXPECT_TRUE(is_sweep_table(out() / "sweep.csv"));
  EXPECT_FALSE(is_sweep_table(out() / "sweep-effects.csv"));
  EXPECT_TRUE(is_sweep_folder(out()));
}

// A screenshot with content compresses far worse than a blank page of the same size; 5x is a wide margin, as in
// report_test (measured here: see the [ measured ] line).
constexpr double kScreenshotContentRatio = 5.0;

TEST_F(SweepReportTest, HeadlessChromiumScreenshotIsNotBlank) {
  const fs::path chromium = "/usr/bin/chromium";
  if (!fs::exists(chromium)) GTEST_SKIP() << "chromium not installed (apt-get install chromium): render check skipped";
  auto shoot = [&](const fs::path& page, const fs::path& png) {
    const std::string cmd = chromium.string() +
                            " --headless --no-sandbox --disable-gpu --disable-background-networking "
                            "--hide-scrollbars --window-size=1200,4000 --screenshot='" +
                            png.string() + "' 'file://" + page.string() + "' > /dev/null 2>&1";
    return std::system(cmd.c_str());
  };
  const fs::path shots = *root_ / "shots";
  fs::create_directories(shots);
  std::ofstream(shots / "blank.html") << "<!DOCTYPE html><html><head><title>b</title></head><body></body></html>\n";
  ASSERT_EQ(shoot(shots / "blank.html", shots / "blank.png"), 0);
  ASSERT_EQ(shoot(out() / "sweep-report.html", shots / "report.png"), 0);
  const auto blank = static_cast<double>(fs::file_size(shots / "blank.png"));
  const auto report = static_cast<double>(fs::file_size(shots / "report.png"));
  std::printf("[ measured ] screenshot: blank %.0f B, sweep report %.0f B\n", blank, report);
  EXPECT_GT(report, kScreenshotContentRatio * blank);
}

class SweepReportInputTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("imualign-sweep-report-input-" + std::to_string(::getpid()) + "-" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    const std::string err = imualign::testing::run_tiny_sweep(root_);
    ASSERT_TRUE(err.empty()) << err;
    write_sweep_report(dir());
    report_before_ = slurp(dir() / "sweep-report.html");
  }
  void TearDown() override { fs::remove_all(root_); }
  fs::path dir() const { return root_ / "out"; }

  // Replaces line `line` (1-based) of a file.
  void replace_line(const fs::path& file, std::size_t line, const std::string& text) const {
    std::istringstream in(slurp(file));
    std::string out, l;
    for (std::size_t i = 1; std::getline(in, l); ++i) out += (i == line ? text : l) + "\n";
    std::ofstream(file, std::ios::binary | std::ios::trunc) << out;
  }
  void expect_input_error_and_untouched(const std::string& file, long line, const std::string& what) {
    try {
      write_sweep_report(dir());
      ADD_FAILURE() << "expected InputError";
    } catch (const InputError& e) {
      EXPECT_EQ(fs::path(e.file()).filename().string(), file) << e.what();
      EXPECT_EQ(e.line(), line) << e.what();
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
    EXPECT_EQ(slurp(dir() / "sweep-report.html"), report_before_) << "the previous report is untouched";
    for (const auto& entry : fs::recursive_directory_iterator(dir()))
      EXPECT_EQ(entry.path().filename().string().find(".partial-"), std::string::npos) << entry.path();
  }

  fs::path root_;
  std::string report_before_;
};

TEST_F(SweepReportInputTest, RowWithTooFewFieldsNamesFileAndLine) {
  replace_line(dir() / "sweep.csv", 7, "0.5,1,2");
  expect_input_error_and_untouched("sweep.csv", 7, "3 fields");
}

TEST_F(SweepReportInputTest, BadNumberNamesFileAndLine) {
  const std::string csv = slurp(dir() / "sweep.csv");
  std::istringstream in(csv);
  std::string header, row;
  std::getline(in, header);
  std::getline(in, row);
  std::getline(in, row);  // line 3
  const auto names = split_csv_line(header);
  auto fields = split_csv_line(row);
  const std::size_t err = static_cast<std::size_t>(std::find(names.begin(), names.end(), "err_deg") - names.begin());
  fields[err] = "1.2.3";
  std::string broken;
  for (std::size_t i = 0; i < fields.size(); ++i) broken += (i ? "," : "") + fields[i];
  replace_line(dir() / "sweep.csv", 3, broken);
  expect_input_error_and_untouched("sweep.csv", 3, "err_deg");
}

TEST_F(SweepReportInputTest, ParameterValueOtherThanTheCellsNamesFileAndLine) {
  const std::string csv = slurp(dir() / "sweep.csv");
  std::istringstream in(csv);
  std::string header, row;
  std::getline(in, header);
  for (int i = 0; i < 4; ++i) std::getline(in, row);  // line 5
  auto fields = split_csv_line(row);
  const auto names = split_csv_line(header);
  const std::size_t col =
      static_cast<std::size_t>(std::find(names.begin(), names.end(), "knee.femur_frontal_offset_deg") - names.begin());
  ASSERT_LT(col, names.size());
  fields[col] = fields[col] == "0" ? "8" : "0";
  std::string broken;
  for (std::size_t i = 0; i < fields.size(); ++i) broken += (i ? "," : "") + fields[i];
  replace_line(dir() / "sweep.csv", 5, broken);
  expect_input_error_and_untouched("sweep.csv", 5, "knee.femur_frontal_offset_deg");
}

TEST_F(SweepReportInputTest, FixedSettingOtherThanThePlansNamesFileAndLine) {
  replace_line(dir() / "sweep.csv", 4, [&] {
    std::istringstream in(slurp(dir() / "sweep.csv"));
    std::string l;
    for (int i = 0; i < 4; ++i) std::getline(in, l);
    return "8" + l.substr(l.find(','));  // trial_duration_s, the first column, is fixed at 7 s
  }());
  expect_input_error_and_untouched("sweep.csv", 4, "trial_duration_s");
}

TEST_F(SweepReportInputTest, TruncatedSweepJsonNamesFileAndLine) {
  const std::string json = slurp(dir() / "sweep.json");
  std::ofstream(dir() / "sweep.json", std::ios::binary | std::ios::trunc) << json.substr(0, json.size() / 2);
  const std::string kept = json.substr(0, json.size() / 2);
  const long lines = 1 + static_cast<long>(std::count(kept.begin(), kept.end(), '\n'));
  expect_input_error_and_untouched("sweep.json", lines, "not valid JSON");
}

// Found by fuzz_sweep_results: nlohmann::json throws out_of_range, not parse_error, for a number beyond double.
TEST_F(SweepReportInputTest, NumberBeyondDoubleInSweepJsonIsAnInputError) {
  std::string json = slurp(dir() / "sweep.json");
  const std::size_t at = json.find("\"seed\": ");
  ASSERT_NE(at, std::string::npos);
  json.insert(at + 8, "2.85e850, \"x\": ");
  std::ofstream(dir() / "sweep.json", std::ios::binary | std::ios::trunc) << json;
  expect_input_error_and_untouched("sweep.json", 0, "number overflow");
}

TEST_F(SweepReportInputTest, SweepJsonWithoutCellsNamesFile) {
  std::string json = slurp(dir() / "sweep.json");
  const std::size_t at = json.find("\"cell_count\"");
  ASSERT_NE(at, std::string::npos);
  json.replace(at, std::string("\"cell_count\"").size(), "\"cell_total\"");
  std::ofstream(dir() / "sweep.json", std::ios::binary | std::ios::trunc) << json;
  expect_input_error_and_untouched("sweep.json", 0, "cell_count");
}

// tests/report/fixtures/sweep: the fuzz harness's seed (fuzz_sweep_results), the tiny sweep with 2 replicates
// (written by `imualign sweep sweep.yaml --out .` in that folder); it must stay a valid sweep folder.
TEST(SweepResultsFixture, TheCommittedSweepFolderParses) {
  const SweepResults r = read_sweep_results(imualign::testing::source_path("tests/report/fixtures/sweep"));
  EXPECT_EQ(r.units.size(), 16u);
  EXPECT_EQ(r.rows, 48u);
  ASSERT_EQ(r.parameters.size(), 3u);
  EXPECT_EQ(r.parameters[2].kind, SweepParameterKind::random_numeric);
  EXPECT_EQ(r.fixed.size(), 6u);
  EXPECT_EQ(r.series.size(), 9u);
}

TEST(SweepReportHelpers, RunningMedianFollowsAStep) {
  std::vector<double> x, y;
  for (int i = 0; i < 20; ++i) {
    x.push_back(19 - i);
    y.push_back(19 - i < 10 ? 1.0 : 5.0);
  }
  const auto rm = running_median(x, y, 5);
  ASSERT_EQ(rm.size(), 20u);
  EXPECT_EQ(rm.front().first, 0.0);
  EXPECT_EQ(rm.front().second, 1.0);
  EXPECT_EQ(rm.back().second, 5.0);
  EXPECT_EQ(rm[5].second, 1.0);
  EXPECT_EQ(rm[14].second, 5.0);
  EXPECT_EQ(file_fragment("noise.marker_noise_m"), "noise-marker_noise_m");
}

}  // namespace
}  // namespace imualign::report
