// simulate --layout is2b -> import is2b -> run through the real binary gives the windows.csv of the CSV route
// (simulate -> run) for the same preset and seed; import writes nothing on error and refuses a non-empty OUT.
#include <fmt/format.h>

#include <fstream>
#include <sstream>

#include "support/command.h"
#include "support/matchers.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using testing::read_text;
using testing::run_imualign;
using testing::TempDir;

std::vector<std::string> lines_of(const fs::path& path) {
  std::vector<std::string> lines;
  std::ifstream in(path);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::string first_cell(const std::string& line) {
  return line.substr(0, line.find(','));
}

TEST(Is2bRoundTrip, ImportedPhantomRunsToTheSameWindowsAsTheCsvRoute) {
  TempDir dir("is2b_roundtrip");
  const fs::path csv = dir.path() / "csv", mat = dir.path() / "is2b", imported = dir.path() / "imported";
  ASSERT_EQ(run_imualign(fmt::format("-q simulate '{}' --preset offset --seed 4", csv.string())).exit_code, 0);
  auto r = run_imualign(fmt::format("-q simulate '{}' --preset offset --seed 4 --layout is2b", mat.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(mat / "ct.mat"));
  EXPECT_TRUE(fs::exists(mat / "align.mat"));
  EXPECT_TRUE(fs::exists(mat / "V_30_s_110.mat"));
  r = run_imualign(fmt::format("import is2b '{}' '{}'", mat.string(), imported.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::exists(imported / "import-report.md"));
  EXPECT_TRUE(fs::exists(imported / "trials" / "V_30_s_110" / "reference_kinematics.csv"));
  // The .mat route stores the phantom's doubles exactly and the importer writes them with the same 7-digit writer,
  // so the study files are byte-identical to the CSV route's (trial folders named differently).
  EXPECT_EQ(read_text(imported / "specimen.yaml"), read_text(csv / "specimen.yaml"));
  for (const char* f : {"imu_femur.csv", "imu_tibia.csv", "markers.csv"})
    EXPECT_EQ(read_text(imported / "trials" / "M_30_m_110" / f), read_text(csv / "trials" / "T18" / f)) << f;

  for (const fs::path& study : {csv, imported}) {
    r = run_imualign(fmt::format("-q run '{}' --no-report", (study / "study.yaml").string()));
    ASSERT_EQ(r.exit_code, 0) << study << ": " << r.err;
  }
  // Exactly the same windows.csv, except the trial column: T01..T18 there, the IS2B trial names here, in the same
  // (design) order.
  const auto a = lines_of(csv / "results" / "windows.csv");
  const auto b = lines_of(imported / "results" / "windows.csv");
  ASSERT_EQ(a.size(), b.size());
  ASSERT_GT(a.size(), 1u);
  EXPECT_EQ(a[0], b[0]);
  const std::vector<std::string> stems{"V_30_s_60", "V_30_s_110", "V_30_f_60", "V_30_f_110", "V_30_m_60", "V_30_m_110",
                                       "H_30_s_60", "H_30_s_110", "H_30_f_60", "H_30_f_110", "H_30_m_60", "H_30_m_110",
                                       "M_30_s_60", "M_30_s_110", "M_30_f_60", "M_30_f_110", "M_30_m_60", "M_30_m_110"};
  for (std::size_t i = 1; i < a.size(); ++i) {
    const std::string id = first_cell(a[i]);
    const std::size_t index = static_cast<std::size_t>(std::stoi(id.substr(1))) - 1;
    ASSERT_LT(index, stems.size());
    EXPECT_EQ(first_cell(b[i]), stems[index]);
    EXPECT_EQ(a[i].substr(id.size()), b[i].substr(stems[index].size())) << "row " << i;
  }
}

TEST(Is2bRoundTrip, ImportRefusesNonEmptyOutAndWritesNothingOnError) {
  TempDir dir("is2b_errors");
  const fs::path mat = dir.path() / "is2b", out = dir.path() / "out";
  ASSERT_EQ(run_imualign(fmt::format("-q simulate '{}' --preset hinge --seed 2 --layout is2b", mat.string())).exit_code,
            0);
  fs::create_directories(out);
  { std::ofstream(out / "keep.txt") << "mine"; }
  auto r = run_imualign(fmt::format("import is2b '{}' '{}'", mat.string(), out.string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("exists and is not empty"));
  EXPECT_EQ(read_text(out / "keep.txt"), "mine");

  const fs::path out2 = dir.path() / "out2";
  // Windows longer than the 30 s trials: the staged study is read back as `run` would and refused.
  r = run_imualign(fmt::format("import is2b '{}' '{}' --window-length 1000", mat.string(), out2.string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("the imported study would not validate (study.yaml:"));
  EXPECT_THAT(r.err, ::testing::HasSubstr("3000 samples, but windows need"));
  EXPECT_FALSE(fs::exists(out2));

  fs::remove(mat / "ct.mat");
  r = run_imualign(fmt::format("import is2b '{}' '{}'", mat.string(), out2.string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, ::testing::StartsWith("imualign: error: "));
  EXPECT_THAT(r.err, ::testing::HasSubstr("no ct.mat"));
  EXPECT_FALSE(fs::exists(out2));
  for (const auto& e : fs::directory_iterator(dir.path()))
    EXPECT_EQ(e.path().filename().string().find(".out2"), std::string::npos) << "staging left behind: " << e.path();

  { std::ofstream(mat / "notes.mat") << "x"; }
  r = run_imualign(fmt::format("import is2b '{}' '{}'", mat.string(), out2.string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("notes.mat: not an IS2B trial name"));
  EXPECT_FALSE(fs::exists(out2));
}

}  // namespace
}  // namespace imualign
