// `imualign convert` and `imualign check FILE` on the real recordings of ../shared/real-data (skipped when absent).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "support/command.h"
#include "support/study_copy.h"
#include "support/real_data.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

/// Eb015pi (int16 x 0.0833 mm) and Eb015pr (float) hold one trial; the readers agree to 1e-4 mm, and the CSV's
/// 10 significant digits add at most 5e-7 mm to it.
constexpr double kIntVsFloatMm = 2e-4;


TEST(Convert, C3dIntegerAndFloatStorageGiveTheSameCsv) {
  IMUALIGN_REAL_DATA_OR_SKIP(pi, "c3d/c3d.org-sample01/Eb015pi.c3d");
  IMUALIGN_REAL_DATA_OR_SKIP(pr, "c3d/c3d.org-sample01/Eb015pr.c3d");
  testing::TempDir dir("convert-c3d");
  for (const auto& [in, out] : {std::pair{pi, "pi.csv"}, std::pair{pr, "pr.csv"}}) {
    const auto r = testing::run_imualign("-q convert '" + in.string() + "' '" + (dir.path() / out).string() + "'");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  const auto a = testing::split_csv_rows(testing::read_text(dir.path() / "pi.csv"));
  const auto b = testing::split_csv_rows(testing::read_text(dir.path() / "pr.csv"));
  ASSERT_EQ(a.size(), 451u) << "header + 450 frames";
  ASSERT_EQ(a[0].size(), 1u + 3 * 26) << "time + 26 markers";
  EXPECT_EQ(a[0], b[0]);
  EXPECT_EQ(a[0][1], "RFT1_x");
  long gaps = 0;
  double largest = 0.0;
  for (std::size_t r = 1; r < a.size(); ++r)
    for (std::size_t c = 1; c < a[r].size(); ++c) {
      ASSERT_EQ(a[r][c].empty(), b[r][c].empty()) << "gaps differ at row " << r;
      if (a[r][c].empty()) ++gaps;
      else largest = std::max(largest, std::abs(std::stod(a[r][c]) - std::stod(b[r][c])));
    }
  EXPECT_GT(gaps, 0) << "about 1.9 % of the samples are invalid: empty fields, never zeros";
  EXPECT_LT(largest, kIntVsFloatMm);
}

TEST(Convert, MarkerLabelsWithACommaOrAQuoteAreQuotedInTheCsvHeader) {
  testing::TempDir dir("convert-labels");
  const fs::path trc = dir.path() / "labels.trc";
  std::ofstream(trc) << "PathFileType\t4\t(X/Y/Z)\tlabels.trc\n"
                        "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\t"
                        "OrigNumFrames\n100\t100\t2\t2\tmm\t100\t1\t2\n"
                        "Frame#\tTime\tR,KNE\t\t\tsay \"hi\"\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
                        "1\t0\t1\t2\t3\t4\t5\t6\n2\t0.01\t1\t2\t3\t4\t5\t6\n";
  const fs::path out = dir.path() / "labels.csv";
  const auto r = testing::run_imualign("-q convert '" + trc.string() + "' '" + out.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string csv = testing::read_text(out);
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "time_s,\"R,KNE_x\",\"R,KNE_y\",\"R,KNE_z\",\"say \"\"hi\"\"_x\",\"say \"\"hi\"\"_y\","
            "\"say \"\"hi\"\"_z\"");
  EXPECT_THAT(csv, HasSubstr("\n0,1,2,3,4,5,6\n"));
}

TEST(Convert, XsensWithAndWithoutGyroscope) {
  IMUALIGN_REAL_DATA_OR_SKIP(walk, "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C3C.txt");
  IMUALIGN_REAL_DATA_OR_SKIP(no_gyro, "xsens/opensim-opensense-walk/MT_012005D6_009-001_00B4227C.txt");
  testing::TempDir dir("convert-xsens");
  auto r = testing::run_imualign("-q convert '" + walk.string() + "' '" + (dir.path() / "thigh.csv").string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto rows = testing::split_csv_rows(testing::read_text(dir.path() / "thigh.csv"));
  ASSERT_EQ(rows.size(), 2504u) << "header + 2503 samples";
  EXPECT_EQ(rows[0], (std::vector<std::string>{"time_s", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z"}));
  EXPECT_EQ(rows[101][0], "1") << "100 Hz: sample 100 at 1 s";

  const fs::path out = dir.path() / "shank.csv";
  r = testing::run_imualign("-q convert '" + no_gyro.string() + "' '" + out.string() + "'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("00B4227C.txt: the file has no gyroscope channels"));
  EXPECT_FALSE(fs::exists(out)) << "nothing written on error";
  r = testing::run_imualign("-q convert '" + no_gyro.string() + "' '" + out.string() + "' --allow-missing");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(testing::read_text(out), HasSubstr("\n0,,,,"));
}

TEST(CheckFile, InventoryOfOneRecording) {
  IMUALIGN_REAL_DATA_OR_SKIP(dec, "c3d/c3d.org-sample03/gait-raw.c3d");
  auto r = testing::run_imualign("check '" + dec.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("c3d markers"));
  EXPECT_THAT(r.out, HasSubstr("DEC"));
  EXPECT_THAT(r.out, HasSubstr("frames                 142"));
  IMUALIGN_REAL_DATA_OR_SKIP(apdm, "apdm/opensim-tests/apdm_format7.csv");
  // Six sensors: the inventory of each, as a study would read it.
  r = testing::run_imualign("check '" + apdm.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("apdm export with 6 sensors"));
  for (const char* sensor : {"Lumbar", "Right Ankle", "Left Ankle", "Left Foot", "Chest", "Right Foot"})
    EXPECT_THAT(r.out, HasSubstr(std::string("apdm IMU sensor ") + sensor + "\n"));
  r = testing::run_imualign("check '" + apdm.string() + "' --sensor 'Right Ankle'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("apdm IMU sensor Right Ankle"));
  EXPECT_THAT(r.out, ::testing::Not(HasSubstr("sensor Lumbar\n")));
  r = testing::run_imualign("check '" + apdm.string() + "' --sensor 'Knee'");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, HasSubstr("Right Ankle (5778)"));
  // An STO/MOT table: its header, rows, rate and columns, and whether a study can read its columns as IMUs.
  IMUALIGN_REAL_DATA_OR_SKIP(quats, "sto/opensim/orientation_quats.sto");
  r = testing::run_imualign("check '" + quats.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("sto table (version 3 header)"));
  EXPECT_THAT(r.out, HasSubstr("rows                   6 "));
  EXPECT_THAT(r.out, HasSubstr("7 columns (orientations"));
  EXPECT_THAT(r.out, HasSubstr("    femur_r_imu\n"));
  IMUALIGN_REAL_DATA_OR_SKIP(ik, "sto/opensim/leg69_IK_swing.mot");
  r = testing::run_imualign("check '" + ik.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.out, HasSubstr("angles in degrees"));
  EXPECT_THAT(r.out, HasSubstr("32 columns (not IMU orientations"));
  EXPECT_THAT(r.out, HasSubstr("    knee_angle_r\n"));
}

}  // namespace
}  // namespace imualign
