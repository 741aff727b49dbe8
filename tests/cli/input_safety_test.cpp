// The binary on inputs that are not plain study files: devices, FIFOs, directories, invalid UTF-8, control bytes,
// and trial ids that need CSV quoting. Every refusal is exit 2 with one stderr line and nothing written.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>

#include <cstdlib>

#include "io/study_fixture.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::line_containing;
using testing::replace_in_file;
using ::testing::StartsWith;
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

// A FIFO read by mistake would block forever: every run is bounded (exit 124 from timeout(1) fails the test).
constexpr int kTimeoutSeconds = 60;

class InputSafetyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* binary = std::getenv("IMUALIGN_BINARY");
    if (binary == nullptr) GTEST_SKIP() << "IMUALIGN_BINARY not set (run through ctest)";
    binary_ = binary;
    work_ = scratch_.path() / "work";
    fs::create_directories(work_);
    study_ = testing::write_fixture_study(dir_.path());
  }

  Outcome run(const std::string& args) {
    const fs::path out = scratch_.path() / "stdout.txt";
    const fs::path err = scratch_.path() / "stderr.txt";
    const std::string command =
        fmt::format("cd {} && timeout {} {} {} > {} 2> {} < /dev/null", shell_quote(work_.string()), kTimeoutSeconds,
                    shell_quote(binary_), args, shell_quote(out.string()), shell_quote(err.string()));
    const int status = std::system(command.c_str());
    Outcome o;
    o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    o.out = testing::read_text(out);
    o.err = testing::read_text(err);
    return o;
  }

  /// `run STUDY` refused with exactly `error` on stderr, nothing on stdout, nothing written.
  void expect_refused(const std::string& study, const std::string& error) {
    const auto before = testing::snapshot(dir_.path());
    const Outcome o = run("run " + shell_quote(study));
    EXPECT_EQ(o.exit_code, 2) << o.err;
    EXPECT_EQ(o.err, "imualign: error: " + error + "\n");
    EXPECT_EQ(o.out, "");
    EXPECT_EQ(testing::snapshot(dir_.path()), before);
    EXPECT_TRUE(fs::is_empty(work_));
  }

  std::string binary_;
  TempDir dir_;
  TempDir scratch_;
  fs::path work_;
  fs::path study_;
};

TEST_F(InputSafetyTest, DeviceAsStudyIsNotRead) {
  expect_refused("/dev/zero", "/dev/zero: is not a regular file (a character device)");
}

TEST_F(InputSafetyTest, FifoAsStudyDoesNotBlock) {
  const fs::path fifo = dir_.path() / "fifo.yaml";
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  expect_refused(fifo.string(), fifo.string() + ": is not a regular file (a FIFO)");
}

TEST_F(InputSafetyTest, DirectoryAsStudy) {
  fs::create_directory(dir_.path() / "folder.yaml");
  expect_refused((dir_.path() / "folder.yaml").string(),
                 (dir_.path() / "folder.yaml").string() + ": is a directory, expected a file");
}

TEST_F(InputSafetyTest, DirectoryAsTrialCsv) {
  const fs::path csv = dir_.path() / "trials/T02/imu_femur.csv";
  fs::remove(csv);
  fs::create_directory(csv);
  expect_refused(study_.string(), csv.lexically_normal().string() + ": is a directory, expected a file");
}

TEST_F(InputSafetyTest, FifoAsTrialCsvDoesNotBlock) {
  const fs::path csv = dir_.path() / "trials/T01/markers.csv";
  fs::remove(csv);
  ASSERT_EQ(::mkfifo(csv.c_str(), 0600), 0);
  expect_refused(study_.string(), csv.lexically_normal().string() + ": is not a regular file (a FIFO)");
}

// Used to pass `check`, run the whole pipeline, then die on writing run.json with an empty results/.
TEST_F(InputSafetyTest, InvalidUtf8TrialIdIsRejectedAtRead) {
  const long line = line_containing(study_, "id: T02");
  replace_in_file(study_, "id: T02",
                  "id: T\xFF"
                  "2");
  for (const char* command : {"check ", "run "}) {
    const Outcome o = run(command + shell_quote(study_.string()));
    EXPECT_EQ(o.exit_code, 2) << command << o.err;
    EXPECT_THAT(o.err,
                StartsWith(fmt::format("imualign: error: {}:{}: invalid UTF-8 byte 0xFF", study_.string(), line)));
    EXPECT_EQ(o.err.find('\xFF'), std::string::npos) << "raw byte echoed";
    EXPECT_EQ(std::count(o.err.begin(), o.err.end(), '\n'), 1);
  }
  EXPECT_FALSE(fs::exists(dir_.path() / "results"));
}

TEST_F(InputSafetyTest, ControlBytesOfInputsAreEscapedInErrors) {
  const fs::path csv = dir_.path() / "trials/T01/imu_femur.csv";
  replace_in_file(csv, "time_s,gyr_x", "\x1B[2J\x07time_s,gyr_x");
  const Outcome o = run("check " + shell_quote(study_.string()));
  EXPECT_EQ(o.exit_code, 2) << o.err;
  EXPECT_THAT(o.err, HasSubstr("\\x1B[2J\\x07time_s"));
  for (char c : o.err.substr(0, o.err.size() - 1))
    EXPECT_FALSE(static_cast<unsigned char>(c) < 0x20 || c == 0x7F) << "control byte " << int(c) << " in " << o.err;
  EXPECT_EQ(o.err.back(), '\n');
}

// Used to write a windows.csv that imualign's own readers rejected (`26 fields, the header has 25`).
TEST_F(InputSafetyTest, TrialIdsWithCommasAndQuotesRunThroughStatsAndReport) {
  replace_in_file(study_, "id: T01", "id: 'knee, \"left\"'");
  replace_in_file(study_, "id: T02", "id: 'a,b,c'");
  Outcome o = run("--quiet run " + shell_quote(study_.string()));
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const fs::path results = dir_.path() / "results";
  EXPECT_THAT(testing::read_text(results / "windows.csv"), HasSubstr("\n\"knee, \"\"left\"\"\",vertical,"));
  o = run("--quiet stats " + shell_quote((results / "windows.csv").string()) + " --out " +
          shell_quote((scratch_.path() / "stats").string()));
  EXPECT_EQ(o.exit_code, 0) << o.err;
  o = run("--quiet report " + shell_quote(results.string()));
  EXPECT_EQ(o.exit_code, 0) << o.err;
}

}  // namespace
}  // namespace imualign
