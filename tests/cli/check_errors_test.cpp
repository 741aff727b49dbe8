// `imualign check` as a user runs it: the real binary (IMUALIGN_BINARY, set by CTest) on broken study folders.
// Exit codes: 0 valid, 1 usage error, 2 invalid input; an error is one stderr line
// `imualign: error: <file>:<line>: <what>`, and nothing is written.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>

#include "io/study_fixture.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;
using testing::line_containing;
using testing::replace_in_file;
using testing::replace_line;
using testing::TempDir;

struct Outcome {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

class CheckCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* binary = std::getenv("IMUALIGN_BINARY");
    if (binary == nullptr) GTEST_SKIP() << "IMUALIGN_BINARY not set (run through ctest)";
    binary_ = binary;
    work_ = scratch_.path() / "work";
    fs::create_directories(work_);
    study_ = testing::write_fixture_study(dir_.path());
  }

  /// Runs the binary with `args` (already quoted) in the scratch dir, capturing stdout and stderr.
  Outcome run(const std::string& args) {
    const fs::path out = scratch_.path() / "stdout.txt";
    const fs::path err = scratch_.path() / "stderr.txt";
    const std::string command =
        fmt::format("cd {} && {} {} > {} 2> {}", shell_quote(work_.string()), shell_quote(binary_), args, shell_quote(out.string()),
                    shell_quote(err.string()));
    const int status = std::system(command.c_str());
    Outcome o;
    o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    o.out = testing::read_text(out);
    o.err = testing::read_text(err);
    return o;
  }

  /// Runs `check` on the (broken) fixture; expects exit 2, one error line, nothing written anywhere.
  void expect_invalid(const std::string& file_line, const std::string& what) {
    const auto before = testing::snapshot(dir_.path());
    const Outcome o = run("check " + shell_quote(study_.string()));
    EXPECT_EQ(o.exit_code, 2) << o.err;
    EXPECT_EQ(o.err, "imualign: error: " + file_line + ": " + what + "\n");
    EXPECT_EQ(o.out, "");
    EXPECT_EQ(testing::snapshot(dir_.path()), before);
    EXPECT_TRUE(fs::is_empty(work_));
  }

  std::string at(const std::string& relative) const { return (dir_.path() / relative).lexically_normal().string(); }
  std::string study_at(long line) const { return fmt::format("{}:{}", study_.string(), line); }

  std::string binary_;
  TempDir dir_;
  TempDir scratch_;
  fs::path work_;
  fs::path study_;
};

TEST_F(CheckCliTest, ValidStudyPrintsTheInventory) {
  const auto before = testing::snapshot(dir_.path());
  const Outcome o = run("check " + shell_quote(study_.string()));
  EXPECT_EQ(o.exit_code, 0) << o.err;
  EXPECT_EQ(o.err, "");
  EXPECT_THAT(o.out, StartsWith("study fixture (" + study_.string() + "): valid, format imualign-study/1\n"));
  EXPECT_THAT(o.out, HasSubstr("3 trials, 1800 samples, 18.00 s in total"));
  EXPECT_THAT(o.out, HasSubstr("T02        horizontal fast           110      600       6.00"));
  EXPECT_THAT(o.out, HasSubstr("F2 6/2/5"));
  EXPECT_THAT(o.out, HasSubstr("plane       vertical (1), horizontal (1), mixed (1)"));
  EXPECT_THAT(o.out, HasSubstr("rom_deg     60 (2), 110 (1)"));
  EXPECT_EQ(testing::snapshot(dir_.path()), before);
  EXPECT_FALSE(fs::exists(dir_.path() / "results"));
}

TEST_F(CheckCliTest, QuietPrintsNothingOnSuccess) {
  const Outcome o = run("--quiet check " + shell_quote(study_.string()));
  EXPECT_EQ(o.exit_code, 0) << o.err;
  EXPECT_EQ(o.out + o.err, "");
}

TEST_F(CheckCliTest, UsageErrorsExitWithOne) {
  Outcome o = run("check");
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_THAT(o.err, HasSubstr("study"));
  o = run("check --no-such-flag " + shell_quote(study_.string()));
  EXPECT_EQ(o.exit_code, 1);
}

TEST_F(CheckCliTest, MissingStudyFile) {
  fs::remove(study_);
  const Outcome o = run("check " + shell_quote(study_.string()));
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_EQ(o.err, "imualign: error: " + study_.string() + ": file not found\n");
}

TEST_F(CheckCliTest, MissingCsvFile) {
  fs::remove(dir_.path() / "trials/T03/markers.csv");
  expect_invalid(study_at(line_containing(study_, "trials/T03/markers.csv")),
                 "trial T03: markers file not found: " + at("trials/T03/markers.csv"));
}

TEST_F(CheckCliTest, UnknownKey) {
  replace_in_file(study_, "output: results", "outptu: results");
  expect_invalid(study_at(line_containing(study_, "outptu")),
                 "unknown key 'outptu'; did you mean 'output'? allowed keys: format, name, specimen, sample_rate_hz, "
                 "units, windows, models, pipeline, analysis, output, limits, sync, trials");
}

TEST_F(CheckCliTest, WrongHeader) {
  replace_in_file(dir_.path() / "trials/T01/imu_tibia.csv", "acc_z", "acc_Z");
  expect_invalid(at("trials/T01/imu_tibia.csv") + ":1",
                 "wrong IMU header: expected 'time_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z', found "
                 "'time_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_Z'");
}

TEST_F(CheckCliTest, RowCountMismatch) {
  const fs::path imu = dir_.path() / "trials/T01/imu_tibia.csv";
  std::string text = testing::read_text(imu);
  testing::write_text(imu, text + "6,0,0,0,0,0,9.8\n");  // one sample more than the other files
  expect_invalid(at("trials/T01/imu_tibia.csv") + ":602",
                 "trial T01: 601 data rows, but " + at("trials/T01/imu_femur.csv") +
                     " has 600; the IMU and marker files of a trial must have the same row count");
}

TEST_F(CheckCliTest, NonMonotonicTime) {
  replace_in_file(dir_.path() / "trials/T02/markers.csv", "\n0.5,", "\n0.48,");  // sample 50, line 52
  expect_invalid(at("trials/T02/markers.csv") + ":52", "time_s not strictly increasing: 0.48 s follows 0.49 s on line 51");
}

TEST_F(CheckCliTest, WrongUnitString) {
  replace_in_file(study_, "markers: mm}", "markers: millimetre}");
  expect_invalid(study_at(line_containing(study_, "millimetre")),
                 "units.markers: expected one of mm, m, found 'millimetre'");
}

TEST_F(CheckCliTest, FewerThanThreeClusterMarkers) {
  const fs::path specimen = dir_.path() / "specimen.yaml";
  replace_line(specimen, line_containing(specimen, "    T2:"), "");
  expect_invalid(at("specimen.yaml") + ":" + std::to_string(line_containing(specimen, "    T1:")),
                 "tibia.cluster: expected 3 or more pin markers, found 2");
}

TEST_F(CheckCliTest, CollinearClusterMarkers) {
  // F3 exactly on the line through F1 [30, 40, 150] and F2 [80, 45, 160] (mm).
  const fs::path specimen = dir_.path() / "specimen.yaml";
  replace_line(specimen, line_containing(specimen, "    F3:"), "    F3: [55, 42.5, 155]");
  const auto before = testing::snapshot(dir_.path());
  const Outcome o = run("check " + shell_quote(study_.string()));
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_THAT(o.err, StartsWith("imualign: error: " + at("specimen.yaml") + ":" +
                                std::to_string(line_containing(specimen, "    F1:")) +
                                ": femur.cluster: pin markers are collinear (spread ratio "));
  EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1);
  EXPECT_EQ(testing::snapshot(dir_.path()), before);
}

TEST_F(CheckCliTest, NanInImuData) {
  replace_line(dir_.path() / "trials/T03/imu_femur.csv", 101, "0.99,0.1,0.2,0.3,nan,0.1,9.8");
  expect_invalid(at("trials/T03/imu_femur.csv") + ":101",
                 "column 'acc_x': expected a number, found an empty field or NaN; a sample is complete or, when "
                 "dropped, empty in all six channels");
}

TEST_F(CheckCliTest, RelativeStudyPathGivesRelativeFileNames) {
  // Run from the study folder's parent with a relative path: errors name files as the user typed them.
  replace_in_file(dir_.path() / "trials/T01/imu_femur.csv", "gyr_x", "gx");
  const std::string folder = dir_.path().filename().string();
  const std::string command = fmt::format("cd {} && {} check {}/study.yaml 2>&1", shell_quote(dir_.path().parent_path().string()),
                                          shell_quote(binary_), shell_quote(folder));
  FILE* pipe = popen(command.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string output;
  char buffer[4096];
  while (std::fgets(buffer, sizeof buffer, pipe) != nullptr) output += buffer;
  const int status = pclose(pipe);
  EXPECT_EQ(WEXITSTATUS(status), 2);
  EXPECT_THAT(output, StartsWith("imualign: error: " + folder + "/trials/T01/imu_femur.csv:1: wrong IMU header"));
}

}  // namespace
}  // namespace imualign
