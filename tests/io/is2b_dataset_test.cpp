// The IS2B dataset layer on the phantom: the reference kinematics written by write_is2b_phantom are the Grood &
// Suntay angles of the noise-free anatomical frames, and the import's comparison recovers them.
#include "imualign/io/study/is2b_dataset.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "imualign/core/error.h"
#include "support/command.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using testing::TempDir;

// Preset "hinge": no CT landmark or marker noise, so imualign's angles from the tracked clusters equal the truth up to
// rounding in the rigid registration (the .mat route keeps doubles exactly).
constexpr double kNoiseFreeTolDeg = 1e-6;
// Preset "offset": mild marker noise and CT landmark noise (docs/phantom.md) move the anatomical frames by a few
// tenths of a degree; the measured RMS was 0.14-0.17 deg on seed 4. A sign or axis error would give degrees to tens
// of degrees.
constexpr double kMildNoiseRmsTolDeg = 0.5;

std::vector<Is2bKinematicsComparison> comparison_of(const std::string& preset, std::uint64_t seed, Study* study_out) {
  TempDir dir("is2b_dataset");
  const PhantomStudy phantom = simulate_phantom(phantom_preset(preset), seed);
  write_is2b_phantom(phantom, dir.path() / "ds", MatVersion::mat5, false);
  const Is2bDataset d = read_is2b_dataset(dir.path() / "ds");
  Is2bImportOptions options;
  options.side = phantom.study.specimen.side;
  const Study study = study_from_is2b(d, options);
  if (study_out) *study_out = study;
  return compare_reference_kinematics(d, study);
}

TEST(Is2bDataset, ReferenceKinematicsAreTheNoiseFreeGroodSuntayAngles) {
  Study study;
  const auto c = comparison_of("hinge", 3, &study);
  ASSERT_EQ(c.size(), 18u);
  for (const Is2bKinematicsComparison& t : c) {
    SCOPED_TRACE(t.trial);
    EXPECT_EQ(t.compared, t.samples);
    EXPECT_LT(t.flexion.max_abs_deg, kNoiseFreeTolDeg);
    EXPECT_LT(t.rotation.max_abs_deg, kNoiseFreeTolDeg);
    EXPECT_LT(t.abduction.max_abs_deg, kNoiseFreeTolDeg);
  }
  EXPECT_EQ(study.trials.front().info.id, "V_30_s_60");
  EXPECT_EQ(study.specimen.femur.cluster.front().name, "F1");
  EXPECT_EQ(study.specimen.tibia.cluster.back().name, "T3");
}

TEST(Is2bDataset, WithNoiseTheDifferenceIsSmallAndUnbiasedInSign) {
  for (const Is2bKinematicsComparison& t : comparison_of("offset", 4, nullptr)) {
    SCOPED_TRACE(t.trial);
    EXPECT_LT(t.flexion.rms_deg, kMildNoiseRmsTolDeg);
    EXPECT_LT(t.rotation.rms_deg, kMildNoiseRmsTolDeg);
    EXPECT_LT(t.abduction.rms_deg, kMildNoiseRmsTolDeg);
  }
}

TEST(Is2bDataset, ReferenceKinematicsCsvHasTheDocumentedHeader) {
  Is2bTrial t;
  t.samples = 2;
  t.sample_rate_hz = 100.0;
  t.kin.flexion_deg = Eigen::Vector2d(1.5, std::numeric_limits<double>::quiet_NaN());
  t.kin.rotation_deg = Eigen::Vector2d(-2.0, 0.25);
  t.kin.abduction_deg = Eigen::Vector2d(0.0, 1.0 / 3.0);
  EXPECT_EQ(reference_kinematics_csv_text(t),
            "time_s,flexion_deg,rotation_deg,abduction_deg\n0,1.5,-2,0\n0.01,,0.25,0.3333333\n");
}

TEST(Is2bDataset, MissingLandmarkAndDuplicateFilesAreRefused) {
  TempDir dir("is2b_dataset_bad");
  write_is2b_phantom(simulate_phantom(phantom_preset("hinge"), 1), dir.path() / "ds", MatVersion::mat5, false);
  fs::create_directories(dir.path() / "ds" / "sub");
  fs::copy_file(dir.path() / "ds" / "align.mat", dir.path() / "ds" / "sub" / "align.mat");
  EXPECT_THAT([&] { (void)read_is2b_dataset(dir.path() / "ds"); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("a second align.mat")));
  fs::remove(dir.path() / "ds" / "sub" / "align.mat");
  Is2bCt ct = read_is2b_ct(dir.path() / "ds" / "ct.mat");
  std::erase_if(ct.tibia.landmarks, [](const NamedPoint& p) { return p.name == "TAC"; });
  write_is2b_ct(dir.path() / "ds" / "ct.mat", ct, MatVersion::mat5);
  EXPECT_THAT([&] { (void)read_is2b_dataset(dir.path() / "ds"); },
              ::testing::ThrowsMessage<InputError>(::testing::HasSubstr("ct.mat: CT.tibia.a.TAC: missing landmark")));
}

}  // namespace
}  // namespace imualign
