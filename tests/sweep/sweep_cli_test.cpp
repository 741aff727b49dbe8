// `imualign sweep` and `imualign merge` end to end on the real binary (env IMUALIGN_BINARY): the table is identical
// row for row whatever --jobs is, shards merged equal a single run, a run killed with SIGKILL (or stopped with
// SIGINT) resumes to the same table, and merge refuses missing or overlapping shards.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "imualign/io/tables/csv.h"

namespace imualign {
namespace {
namespace fs = std::filesystem;

// Small on purpose (the whole file runs in well under a minute on 2 cores): 4 cells x 3 replicates of one
// 5-second trial each (the 9-trial design minus the planes and excitations not swept), two windows of 150
// samples after the rest and ramp at the start of the trial.
const char* const kSweep = R"(format: imualign-sweep/1
preset: paper
seed: 11
replicates: 3
grid:
  trial_duration_s: 5
  windows.offset: 150
  windows.length: 150
  windows.count: 2
  plane: vertical
  excitation: slow
  rom_deg: [60, 110]
  noise.marker_noise_m: [0.0002, 0.0006]
)";
constexpr std::size_t kUnits = 12;

std::string binary() {
  const char* b = std::getenv("IMUALIGN_BINARY");
  return b ? b : "";
}

std::string slurp(const fs::path& p) {
  return read_text_file(p, p.string());
}

std::size_t journal_units(const fs::path& folder) {
  std::ifstream in(folder / "sweep.journal");
  std::string line;
  std::size_t n = 0;
  while (std::getline(in, line))
    if (line.rfind("unit ", 0) == 0) ++n;
  return n;
}

struct Child {
  pid_t pid = -1;
  fs::path err;
};

Child spawn(const std::vector<std::string>& args, const fs::path& err) {
  Child c;
  c.err = err;
  c.pid = ::fork();
  if (c.pid == 0) {
    const int fd = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(fd, STDERR_FILENO);
    const int null = ::open("/dev/null", O_WRONLY);
    ::dup2(null, STDOUT_FILENO);
    std::vector<char*> argv;
    std::string exe = binary();
    argv.push_back(exe.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  return c;
}

int wait_exit(const Child& c) {
  int status = 0;
  ::waitpid(c.pid, &status, 0);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return WEXITSTATUS(status);
}

class SweepCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    if (binary().empty()) GTEST_SKIP() << "IMUALIGN_BINARY not set (run through ctest)";
    root_ = fs::temp_directory_path() / ("imualign-sweep-cli-" + std::to_string(::getpid()) + "-" +
                                         ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
    sweep_ = root_ / "sweep.yaml";
    std::ofstream(sweep_) << kSweep;
  }
  void TearDown() override {
    if (!root_.empty()) fs::remove_all(root_);
  }

  // Runs the binary to completion; returns the exit code, stderr in err_.
  int run(std::vector<std::string> args) {
    const Child c = spawn(args, root_ / "stderr.txt");
    const int code = wait_exit(c);
    err_ = slurp(root_ / "stderr.txt");
    return code;
  }

  int sweep(const fs::path& out, std::vector<std::string> extra) {
    std::vector<std::string> args{"sweep", sweep_.string(), "--out", out.string()};
    args.insert(args.end(), extra.begin(), extra.end());
    return run(args);
  }

  // The reference: one uninterrupted single-threaded run.
  const std::string& reference() {
    if (reference_.empty()) {
      EXPECT_EQ(sweep(root_ / "reference", {"--jobs", "1"}), 0) << err_;
      reference_ = slurp(root_ / "reference" / "sweep.csv");
    }
    return reference_;
  }

  fs::path root_;
  fs::path sweep_;
  std::string err_;
  std::string reference_;
};

TEST_F(SweepCliTest, JobsDoNotChangeTheTable) {
  const std::string& one = reference();
  ASSERT_EQ(sweep(root_ / "two", {"--jobs", "2"}), 0) << err_;
  EXPECT_EQ(slurp(root_ / "two" / "sweep.csv"), one);
  // One row per unit x trial x window x model x axis: 1 trial x 2 windows x (hinge_norm, hinge_rotation: 1 axis;
  // two_axes: 2 axes) = 8 rows per unit.
  std::size_t lines = 0;
  for (char c : one) lines += c == '\n';
  EXPECT_EQ(lines, 1 + kUnits * 8);
  EXPECT_EQ(
      one.rfind("trial_duration_s,windows.offset,windows.length,windows.count,noise.marker_noise_m,cell,replicate,seed,"
                "trial,",
                0),
      0u);
  EXPECT_NE(slurp(root_ / "two" / "sweep.json").find("\"status\": \"complete\""), std::string::npos);
}

TEST_F(SweepCliTest, ShardsMergedEqualASingleRun) {
  const std::string& single = reference();
  ASSERT_EQ(sweep(root_ / "s1", {"--shard", "1/3", "--jobs", "2"}), 0) << err_;
  ASSERT_EQ(sweep(root_ / "s2", {"--shard", "2/3", "--jobs", "1"}), 0) << err_;
  ASSERT_EQ(sweep(root_ / "s3", {"--shard", "3/3", "--jobs", "2"}), 0) << err_;
  const fs::path merged = root_ / "merged.csv";
  ASSERT_EQ(run({"merge", merged.string(), (root_ / "s2" / "sweep.csv").string(), (root_ / "s1" / "sweep.csv").string(),
                 (root_ / "s3" / "sweep.csv").string()}),
            0)
      << err_;
  EXPECT_EQ(slurp(merged), single);

  // A missing shard and a shard given twice are refused, naming the units and the files; nothing is written.
  const fs::path refused = root_ / "refused.csv";
  EXPECT_EQ(
      run({"merge", refused.string(), (root_ / "s1" / "sweep.csv").string(), (root_ / "s3" / "sweep.csv").string()}),
      2);
  EXPECT_NE(err_.find("imualign: error: merge: 4 of 12 units are missing: 1, 4, 7, 10 (in shard 2/3"),
            std::string::npos)
      << err_;
  EXPECT_EQ(
      run({"merge", refused.string(), (root_ / "s1" / "sweep.csv").string(), (root_ / "s2" / "sweep.csv").string(),
           (root_ / "s3" / "sweep.csv").string(), (root_ / "reference" / "sweep.csv").string()}),
      2);
  EXPECT_NE(err_.find("overlap: both hold units 0, 3, 6, 9"), std::string::npos) << err_;
  EXPECT_FALSE(fs::exists(refused));
}

TEST_F(SweepCliTest, ResumeAfterSigkillGivesTheUninterruptedTable) {
  const std::string& uninterrupted = reference();
  const fs::path out = root_ / "killed";
  const Child c = spawn({"sweep", sweep_.string(), "--out", out.string(), "--jobs", "2"}, root_ / "killed.txt");
  // Kill as soon as the first unit is in the table, so the run dies mid-way (possibly mid-write).
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (journal_units(out) < 1 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_EQ(::kill(c.pid, SIGKILL), 0);
  EXPECT_EQ(wait_exit(c), 128 + SIGKILL);
  const std::size_t done = journal_units(out);
  ASSERT_GE(done, 1u);
  ASSERT_LT(done, kUnits) << "the run finished before it was killed: nothing was tested";
  // What a kill during a write leaves: a partial row without its journal line, and a torn journal line.
  std::ofstream(out / "sweep.csv", std::ios::app) << "5,150,150,2,0.0002,0,1,";
  std::ofstream(out / "sweep.journal", std::ios::app) << "unit 9";

  // Without --resume the folder is refused rather than overwritten.
  EXPECT_EQ(sweep(out, {}), 2);
  EXPECT_NE(err_.find("--resume"), std::string::npos) << err_;

  ASSERT_EQ(sweep(out, {"--resume", "--jobs", "2", "-v"}), 0) << err_;
  EXPECT_NE(err_.find("resuming"), std::string::npos) << err_;
  EXPECT_EQ(slurp(out / "sweep.csv"), uninterrupted);
}

TEST_F(SweepCliTest, SigintLeavesWholeUnitsAndExitsNonZero) {
  const std::string& uninterrupted = reference();
  const fs::path out = root_ / "interrupted";
  const Child c = spawn({"sweep", sweep_.string(), "--out", out.string(), "--jobs", "1"}, root_ / "int.txt");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (journal_units(out) < 1 && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  ASSERT_EQ(::kill(c.pid, SIGINT), 0);
  const int code = wait_exit(c);
  const std::string message = slurp(root_ / "int.txt");
  const std::size_t done = journal_units(out);
  if (done < kUnits) {
    EXPECT_EQ(code, 130) << message;
    EXPECT_NE(message.find("interrupted"), std::string::npos) << message;
    EXPECT_NE(slurp(out / "sweep.json").find("\"status\": \"partial\""), std::string::npos);
  }
  // The partial table is exactly a prefix of whole units of the full one.
  const std::string partial = slurp(out / "sweep.csv");
  EXPECT_EQ(uninterrupted.compare(0, partial.size(), partial), 0);
  EXPECT_EQ(partial.back(), '\n');
  ASSERT_EQ(sweep(out, {"--resume"}), 0) << err_;
  EXPECT_EQ(slurp(out / "sweep.csv"), uninterrupted);
}

TEST_F(SweepCliTest, InvalidSweepFileIsExitTwoWithFileAndLine) {
  std::ofstream(sweep_) << "format: imualign-sweep/1\ngrid:\n  noise.marker_mm: [0.1]\n";
  EXPECT_EQ(sweep(root_ / "bad", {}), 2);
  EXPECT_NE(err_.find("imualign: error: " + sweep_.string() + ":3: grid: unknown sweep parameter 'noise.marker_mm'"),
            std::string::npos)
      << err_;
  EXPECT_FALSE(fs::exists(root_ / "bad"));
}

}  // namespace
}  // namespace imualign
