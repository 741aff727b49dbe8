// simulate -> check -> run through the real binary: the format round trip and the run outputs.
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

#include "imualign/io/study/study_reader.h"
#include "imualign/pipeline/pipeline.h"
#include "imualign/simulation/phantom.h"
#include "support/command.h"
#include "support/matchers.h"

namespace imualign {
namespace {

using testing::run_imualign;
using testing::TempDir;

// The study files carry 7 significant digits; errors computed from them differ from the in-memory study's by
// about 1e-7 relative in the signals, a few 1e-4 deg in the axes at most.
constexpr double kFileRoundTripTolDeg = 2e-3;
// windows.csv carries 10 significant digits: an error below 90 deg is exact to 1e-8 deg.
constexpr double kCsvDigitsTolDeg = 1e-8;
// The phantom's plausibility figures: marker and CT noise of ~0.3 mm give cluster fits of ~0.3-0.4 mm (1 mm
// bound); the bone accelerations keep the median |acc| within ~1 m/s^2 of g (sample study 9.7-10.8); the IMUs turn
// with their clusters to ~1 % (sample study 0.993-1.005; 3 % bound).
constexpr double kPhantomClusterFitMaxMm = 1.0;
constexpr double kPhantomAccMedianTol_m_s2 = 1.5;
// The two IMUs' mean specific forces in the lab (both gravity): within 0.22 deg on the sample study; 1 deg is far
// beyond the phantom's noise and alignment error.
constexpr double kPhantomGravityAngleMaxDeg = 1.0;
constexpr double kPhantomTurnRatioTol = 0.03;

std::vector<std::vector<std::string>> read_csv_rows(const std::filesystem::path& path) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    rows.push_back(cells);
  }
  return rows;
}

TEST(RunRoundTrip, SimulateCheckRunWritesTablesMatchingTheInMemoryPipeline) {
  TempDir dir("roundtrip");
  const auto study_dir = dir.path() / "study";
  auto r = run_imualign(fmt::format("simulate '{}' --preset offset --seed 4", study_dir.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;

  r = run_imualign(fmt::format("check '{}'", (study_dir / "study.yaml").string()));
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, ::testing::HasSubstr("T18"));
  // The plausibility figures beside their limits (a simulated study in the right units: well inside them).
  EXPECT_THAT(r.out, ::testing::HasSubstr("plausibility per trial, femur / tibia (limits: cluster fit <= 5 mm; "
                                          "median |acc| 3.27 to 29.4 m/s^2; gyroscope turn / accelerometer tilt "
                                          ">= 0.333; gravity turned by the gyroscope misses by <= 2 x the tilt, and by "
                                          "less than 1.5 x the miss with the gyroscope's sign reversed; - = not "
                                          "judged)"));

  r = run_imualign(fmt::format("--quiet run '{}' --no-report", (study_dir / "study.yaml").string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty()) << "--quiet prints nothing on success: " << r.out;
  const auto results = study_dir / "results";
  for (const char* f : {"windows.csv", "alignment.csv", "run.json"})
    EXPECT_TRUE(std::filesystem::exists(results / f)) << f;
  const auto run_json = nlohmann::json::parse(testing::read_text(results / "run.json"));
  for (const auto& trial : run_json["configuration"]["trials"]) {
    const auto& p = trial["plausibility"];
    for (int b = 0; b < 2; ++b) {
      EXPECT_LT(p["cluster_fit_mm"][b].get<double>(), kPhantomClusterFitMaxMm) << trial["id"];
      EXPECT_NEAR(p["acc_median_m_s2"][b].get<double>(), 9.81, kPhantomAccMedianTol_m_s2) << trial["id"];
      // Judged where the trial has 10 quasi-static lags with tilt, and then within the limit.
      if (!p["gyro_gravity_misfit"][b].is_null()) {
        EXPECT_LE(p["gyro_gravity_misfit"][b].get<double>(), kMaxGyroGravityMisfit) << trial["id"];
        // Where gravity tilts too little to tell the sign, reversing may fit a little better (up to 1.19 times
        // over 432 phantom recordings), never by the sign check's margin.
        EXPECT_LE(p["gyro_gravity_misfit"][b].get<double>(),
                  kMinReversedSignGain * p["gyro_gravity_misfit_reversed"][b].get<double>())
            << trial["id"];
      }
    }
  }
  for (const auto& t : run_json["tracking"]) {
    EXPECT_NEAR(t["imu_to_cluster_turn_ratio_femur"].get<double>(), 1.0, kPhantomTurnRatioTol) << t["trial"];
    EXPECT_NEAR(t["imu_to_cluster_turn_ratio_tibia"].get<double>(), 1.0, kPhantomTurnRatioTol) << t["trial"];
    EXPECT_LT(t["gravity_angle_femur_to_tibia_deg"].get<double>(), kPhantomGravityAngleMaxDeg) << t["trial"];
  }

  // The table read back equals what the pipeline computes on the study read from the same files.
  const LoadedStudy loaded = read_study(study_dir / "study.yaml");
  const PipelineResult expected = run_pipeline(loaded.study, loaded.pipeline);
  const auto rows = read_csv_rows(results / "windows.csv");
  ASSERT_EQ(rows.size(), expected.windows.size() + 1);
  EXPECT_EQ(rows[0][0], "trial");
  EXPECT_EQ(rows[0][11], "err_deg");
  for (std::size_t i = 0; i < expected.windows.size(); ++i) {
    EXPECT_EQ(rows[i + 1][0], expected.windows[i].trial.id);
    EXPECT_NEAR(std::stod(rows[i + 1][11]), expected.windows[i].error.err_deg, kCsvDigitsTolDeg);
  }

  // ... and the in-memory phantom (before writing with 7 digits) gives the same errors.
  const PhantomStudy phantom = simulate_phantom(phantom_preset("offset"), 4);
  const PipelineResult in_memory = run_pipeline(phantom.study, PipelineOptions{});
  ASSERT_EQ(in_memory.windows.size(), expected.windows.size());
  for (std::size_t i = 0; i < in_memory.windows.size(); ++i)
    EXPECT_NEAR(in_memory.windows[i].error.err_deg, expected.windows[i].error.err_deg, kFileRoundTripTolDeg);
}

TEST(RunRoundTrip, InvalidStudyWritesNothing) {
  TempDir dir("invalid");
  const auto study_dir = dir.path() / "study";
  ASSERT_EQ(run_imualign(fmt::format("simulate '{}' --preset hinge --seed 2", study_dir.string())).exit_code, 0);
  std::filesystem::remove(study_dir / "trials" / "T05" / "markers.csv");
  const auto r = run_imualign(fmt::format("run '{}'", (study_dir / "study.yaml").string()));
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, ::testing::StartsWith("imualign: error: "));
  EXPECT_THAT(r.err, ::testing::HasSubstr("markers.csv"));
  EXPECT_FALSE(std::filesystem::exists(study_dir / "results"));
}

}  // namespace
}  // namespace imualign
