// The committed sample_trials/ is exactly what `imualign simulate sample_trials --preset paper --seed 1` writes.
#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <set>

#include "support/command.h"
#include "support/matchers.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using testing::read_text;
using testing::run_imualign;
using testing::TempDir;

// Files of a study folder, relative paths, without results/ (written by `run`, not by `simulate`).
std::set<std::string> study_files(const fs::path& root) {
  std::set<std::string> files;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    const fs::path relative = fs::relative(it->path(), root);
    if (*relative.begin() == "results") {
      if (it->is_directory()) it.disable_recursion_pending();
      continue;
    }
    if (it->is_regular_file()) files.insert(relative.generic_string());
  }
  return files;
}

TEST(SampleTrials, RegeneratedStudyIsByteIdenticalToTheCommittedOne) {
  const fs::path committed = testing::source_path("sample_trials");
  ASSERT_TRUE(fs::exists(committed / "study.yaml")) << committed;
  TempDir dir("sample_trials");
  const fs::path regenerated = dir.path() / "sample_trials";
  const auto r = run_imualign(fmt::format("simulate '{}' --preset paper --seed 1", regenerated.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;

  const std::set<std::string> expected = study_files(committed);
  const std::set<std::string> actual = study_files(regenerated);
  EXPECT_EQ(actual, expected);
  EXPECT_EQ(expected.size(), 3u + 3u * 18u);  // study.yaml, specimen.yaml, truth.yaml, 3 CSV files per trial
  for (const std::string& f : expected) {
    if (!actual.count(f)) continue;
    const std::string a = read_text(committed / f), b = read_text(regenerated / f);
    if (a == b) continue;
    const auto diff = std::mismatch(a.begin(), a.end(), b.begin(), b.end());
    const long line = 1 + std::count(a.begin(), diff.first, '\n');
    ADD_FAILURE() << f << " differs from the committed file at line " << line;
  }
}

TEST(SampleTrials, SimulateRefusesToOverwriteAndReplacesWithForce) {
  TempDir dir("simulate_force");
  const fs::path out = dir.path() / "study";
  ASSERT_EQ(run_imualign(fmt::format("--quiet simulate '{}' --preset hinge --seed 3", out.string())).exit_code, 0);
  const std::string first = read_text(out / "study.yaml");
  EXPECT_THAT(first, ::testing::HasSubstr("preset hinge, seed 3"));

  // An existing study is an invalid output (exit 2) without --force, and is left as it was.
  auto r = run_imualign(fmt::format("simulate '{}' --preset hinge --seed 4", out.string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("imualign: error: "));
  EXPECT_EQ(read_text(out / "study.yaml"), first);

  r = run_imualign(fmt::format("--quiet simulate '{}' --preset hinge --seed 4 --force", out.string()));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(read_text(out / "study.yaml"), ::testing::HasSubstr("preset hinge, seed 4"));
  // Nothing half-written or set aside is left next to the study.
  for (const auto& entry : fs::directory_iterator(dir.path())) EXPECT_EQ(entry.path().filename(), "study");

  // A folder that is not a study is never replaced.
  const fs::path other = dir.path() / "other";
  fs::create_directories(other);
  { std::ofstream(other / "notes.txt") << "keep me"; }
  EXPECT_EQ(run_imualign(fmt::format("simulate '{}' --force", other.string())).exit_code, 2);
  EXPECT_EQ(read_text(other / "notes.txt"), "keep me");

  EXPECT_EQ(run_imualign(fmt::format("simulate '{}' --preset nope", (dir.path() / "x").string())).exit_code, 1);
  EXPECT_FALSE(fs::exists(dir.path() / "x"));
}

}  // namespace
}  // namespace imualign
