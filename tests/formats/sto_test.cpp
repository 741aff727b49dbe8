#include "imualign/formats/sto.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>

#include "imualign/formats/registry.h"
#include "imualign/formats/text_lines.h"
#include "input_error_matchers.h"
#include "support/real_data.h"

namespace imualign {
namespace {

/// Synthetic values are short decimals read back exactly up to binary rounding.
constexpr double kExact = 1e-12;
/// The real quaternions are printed with 16 digits; their norms are 1 to ~1e-9 (OpenSim's own output).
constexpr double kUnitNorm = 1e-6;

TEST(Sto, Version1WithDegrees) {
  const StoTable t = parse_sto(
      "Results\nversion=1\nnRows=2\nnColumns=3\ninDegrees=yes\nendheader\n"
      "time\tknee_angle_r\thip_flexion_r\n"
      "      0.1\t  -12.5\t  3\n"
      "      0.2\t  -13.0\t  NaN\n",
      "a.mot");
  EXPECT_EQ(t.name, "Results");
  EXPECT_EQ(t.header_form, "version 1");
  EXPECT_TRUE(t.in_degrees);
  EXPECT_EQ(t.columns, (std::vector<std::string>{"knee_angle_r", "hip_flexion_r"}));
  ASSERT_EQ(t.rows(), 2);
  EXPECT_DOUBLE_EQ(t.values(1, 0), -13.0);
  EXPECT_TRUE(std::isnan(t.values(1, 1)));
  EXPECT_NEAR(t.rate_hz, 10.0, 1e-9);
  EXPECT_EQ(t.rate_source, "time column");
  EXPECT_TRUE(t.warnings.empty());
}

TEST(Sto, SimmHeaderWithTrailingTabsAndPaddedLabels) {
  const StoTable t = parse_sto(
      "name grf.mot\t\t\ndatacolumns 3\t\t\ndatarows 2\t\t\nrange 0.75 0.76\t\t\nendheader\t\t\n"
      "     time\t   fx\t    fy\t\n"
      "0.75\t1\t2\n0.76\t3\t4\n",
      "a.mot");
  EXPECT_EQ(t.header_form, "SIMM");
  EXPECT_EQ(t.name, "grf.mot");
  EXPECT_EQ(t.columns, (std::vector<std::string>{"fx", "fy"}));
  EXPECT_TRUE(t.warnings.empty());
}

TEST(Sto, Version3QuaternionAndVec3Cells) {
  const std::string text =
      "DataRate=100.000000\nDataType=Quaternion\nversion=3\nOpenSimVersion=4.2\nendheader\n"
      "time\tpelvis_imu\ttibia_r_imu\n"
      "0\t2,0,0,0\t0.5,0.5,0.5,-0.5\n"
      "0.01\t,\t\t\n";
  // the second row is bad: ',' is not four numbers
  EXPECT_THROW(parse_sto(text, "a.sto"), InputError);
  const StoTable t = parse_sto(
      "DataRate=100.000000\nDataType=Quaternion\nversion=3\nendheader\n"
      "time\tpelvis_imu\ttibia_r_imu\n"
      "0\t-0.999,0,0,0\t0.5,0.5,0.5,-0.5\n"
      "0.01\tNaN\t0.5,0.5,0.5,-0.5\n",
      "a.sto");
  EXPECT_EQ(t.components, 4);
  EXPECT_EQ(t.values.cols(), 8);
  EXPECT_EQ(t.rate_source, "header");
  const ImuTable imu = sto_orientation(t, "pelvis_imu");
  EXPECT_EQ(imu.sensor, "pelvis_imu");
  EXPECT_DOUBLE_EQ(imu.global_from_sensor[0].w(), -1.0);  // normalised, sign kept
  EXPECT_TRUE(std::isnan(imu.global_from_sensor[1].w()));
  EXPECT_EQ(imu.acc_m_s2.rows(), 0);
  EXPECT_DOUBLE_EQ(imu.rate_hz, 100.0);

  const StoTable v = parse_sto("DataType=Vec3\nversion=3\nendheader\ntime\tmarker\n0\t1,2,3\n1\t4,5,6\n", "v.sto");
  EXPECT_EQ(v.components, 3);
  EXPECT_DOUBLE_EQ(v.values(1, 2), 6.0);
  EXPECT_INPUT_ERROR(sto_orientation(v, "marker"), "v.sto", 4, "not Quaternion");
}

TEST(Sto, QuaternionCellsWithoutDataTypeAreInferred) {
  const StoTable t = parse_sto("version=3\nendheader\ntime\tq\n0\t1,0,0,0\n", "a.sto");
  EXPECT_EQ(t.components, 4);
  EXPECT_EQ(t.data_type, "Quaternion");
  EXPECT_EQ(t.warnings.size(), 1u);
}

TEST(Sto, CountMismatchesDataWinWithWarnings) {
  const StoTable t = parse_sto(
      "x\nversion=1\nnRows=5\nnColumns=9\nDataRate=50\nendheader\ntime\ta\n0\t1\n0.01\t2\n0.02\t3\n", "a.sto");
  EXPECT_EQ(t.rows(), 3);
  EXPECT_NEAR(t.rate_hz, 100.0, 1e-9);
  EXPECT_EQ(t.warnings.size(), 3u);
}

TEST(Sto, CrLfAndBom) {
  const StoTable t = parse_sto("\xEF\xBB\xBFn\r\nendheader\r\ntime a b\r\n0 1 2\r\n", "a.sto");
  EXPECT_EQ(t.columns.size(), 2u);
  EXPECT_DOUBLE_EQ(t.values(0, 1), 2.0);
}

// ---- found by adversarial review (redteam-imu): each failed before its fix ------------------------------------

TEST(Sto, TabSeparatedLabelsOverBlankSeparatedRows) {
  const StoTable t = parse_sto("Results\nversion=1\nnRows=2\nnColumns=3\ninDegrees=no\nendheader\n"
                               "time\tknee_angle_r\thip_flexion_r\n"
                               "   0.100    -12.5      3.0\n"
                               "   0.200    -13.0      NaN   \n",
                               "a.mot");
  ASSERT_EQ(t.rows(), 2);
  EXPECT_DOUBLE_EQ(t.values(0, 0), -12.5);
  EXPECT_DOUBLE_EQ(t.values(0, 1), 3.0);
  EXPECT_TRUE(std::isnan(t.values(1, 1)));
  EXPECT_TRUE(t.warnings.empty());
}

TEST(Sto, OpenSimIkHeaderWithItsExplanatoryTextLines) {
  // OpenSim's IK writes two prose lines into the header, one of them mentioning inDegrees and '(yes)'.
  const StoTable t = parse_sto(
      "Coordinates\nversion=1\nnRows=1\nnColumns=2\ninDegrees=yes\n\n"
      "Units are S.I. units (second, meters, Newtons, ...)\n"
      "If the header above contains a line with 'inDegrees', this indicates whether rotational values are in degrees "
      "(yes) or radians (no).\n\nendheader\ntime\tknee_angle_r\n\t0.00000000\t     -5.00000000\n",
      "ik.mot");
  EXPECT_EQ(t.name, "Coordinates");
  EXPECT_TRUE(t.in_degrees);
  ASSERT_EQ(t.rows(), 1);
  EXPECT_DOUBLE_EQ(t.values(0, 0), -5.0);
  EXPECT_TRUE(t.warnings.empty());
  const StoTable u = parse_sto("endheader\n\ttime\ta\tb\n\t0\t1\t\n", "u.sto");  // leading tabs; a trailing gap
  EXPECT_EQ(u.columns, (std::vector<std::string>{"a", "b"}));
  ASSERT_EQ(u.rows(), 1);
  EXPECT_DOUBLE_EQ(u.values(0, 0), 1.0);
  EXPECT_TRUE(std::isnan(u.values(0, 1)));
}

TEST(Sto, QuaternionInferredPastAGapInTheFirstCell) {
  const StoTable t = parse_sto("version=3\nendheader\ntime\ta\tb\n0\tNaN\t1,0,0,0\n0.01\t0,1,0,0\t1,0,0,0\n", "a.sto");
  EXPECT_EQ(t.components, 4);
  ASSERT_EQ(t.values.cols(), 8);
  EXPECT_TRUE(std::isnan(t.values(0, 0)));
  EXPECT_DOUBLE_EQ(t.values(1, 1), 1.0);
}

// ---- broken inputs -------------------------------------------------------------------------------------------

TEST(StoBad, NoEndheader) {
  EXPECT_INPUT_ERROR(parse_sto("name x\nversion=1\n", "b.sto"), "b.sto", 3, "endheader");
  EXPECT_INPUT_ERROR(parse_sto("", "b.sto"), "b.sto", 1, "endheader");
}
TEST(StoBad, NoLabels) {
  EXPECT_INPUT_ERROR(parse_sto("x\nendheader\n\n", "b.sto"), "b.sto", 4, "column labels");
}
TEST(StoBad, FirstColumnNotTime) {
  EXPECT_INPUT_ERROR(parse_sto("x\nendheader\nframe\ta\n", "b.sto"), "b.sto", 3, "'time'");
}
TEST(StoBad, DuplicatedColumn) {
  EXPECT_INPUT_ERROR(parse_sto("x\nendheader\ntime\ta\tb\ta\n", "b.sto"), "b.sto", 3, "duplicated column label 'a'");
}
TEST(StoBad, RowFieldCount) {
  EXPECT_INPUT_ERROR(parse_sto("x\nendheader\ntime\ta\tb\n0\t1\t2\n1\t2\n", "b.sto"), "b.sto", 5, "expected 3 fields");
  EXPECT_INPUT_ERROR(parse_sto("x\nendheader\ntime\ta\n0\t1\t2\n", "b.sto"), "b.sto", 4, "found 3");
}
TEST(StoBad, TimeNaNOrInfiniteValue) {
  EXPECT_INPUT_ERROR(parse_sto("x\nendheader\ntime\ta\nNaN\t1\n", "b.sto"), "b.sto", 4, "column 'time'");
  EXPECT_INPUT_ERROR(parse_sto("x\nendheader\ntime\ta\n0\tinf\n", "b.sto"), "b.sto", 4,
                     "column 'a': expected a finite");
  EXPECT_INPUT_ERROR(parse_sto("x\nendheader\ntime\ta\n0\t1e500\n", "b.sto"), "b.sto", 4, "out of range");
}
TEST(StoBad, BadHeaderValues) {
  EXPECT_INPUT_ERROR(parse_sto("x\nnRows=many\nendheader\n", "b.sto"), "b.sto", 2, "nRows");
  EXPECT_INPUT_ERROR(parse_sto("x\ninDegrees=maybe\nendheader\n", "b.sto"), "b.sto", 2, "inDegrees");
  EXPECT_INPUT_ERROR(parse_sto("DataRate=-1\nendheader\n", "b.sto"), "b.sto", 1, "DataRate");
  EXPECT_INPUT_ERROR(parse_sto("DataType=Vec6\nendheader\n", "b.sto"), "b.sto", 1, "DataType 'Vec6'");
  EXPECT_INPUT_ERROR(parse_sto("name x\nrange 0 a\nendheader\n", "b.sto"), "b.sto", 2, "range");
}
TEST(StoBad, QuaternionCellWrongCount) {
  EXPECT_INPUT_ERROR(parse_sto("DataType=Quaternion\nendheader\ntime\tq\n0\t1,0,0\n", "b.sto"), "b.sto", 4,
                     "expected 4 comma-separated numbers");
}
TEST(StoBad, MissingOrientationColumnListsThePresentOnes) {
  const StoTable t =
      parse_sto("DataType=Quaternion\nendheader\ntime\tpelvis_imu\tfemur_r_imu\n0\t1,0,0,0\t1,0,0,0\n", "b.sto");
  EXPECT_INPUT_ERROR(sto_orientation(t, "tibia_r_imu"), "b.sto", 3, "columns: pelvis_imu, femur_r_imu");
}
TEST(Sto, LabelsThatAreNotUtf8AreReadAsLatin1WithAWarning) {
  // "\xE2\x82" is a cut UTF-8 sequence: the file is not UTF-8, so its bytes are Latin-1 (a-circumflex, U+0082).
  const StoTable t = parse_sto("x\nendheader\ntime\tcol\xE2\x82\n0\t1\n", "b.sto");
  ASSERT_EQ(t.columns.size(), 1u);
  EXPECT_EQ(t.columns[0], "col\xC3\xA2\xC2\x82");
  EXPECT_NE(std::find(t.warnings.begin(), t.warnings.end(), std::string(text::kNotUtf8Warning)), t.warnings.end());
}

// ---- found by the STO/IS2B review (sto-is2b-review): each failed before its fix ----------------------------------

/// A quaternion table of three IMU rows at 100 Hz, for the orientation tests below.
std::string quaternion_table(const std::string& rows) {
  return "DataRate=100.000000\nDataType=Quaternion\nversion=3\nOpenSimVersion=4.2\nendheader\ntime\tq\n" + rows;
}

TEST(StoBad, TimeThatRepeatsOrDecreasesIsAnError) {
  // OpenSim's TimeSeriesTable refuses a time column that does not strictly increase; the reader warned and went on.
  EXPECT_INPUT_ERROR(parse_sto("x\nendheader\ntime\ta\n0\t1\n0.01\t2\n0.01\t3\n", "b.sto"), "b.sto", 6,
                     "time does not increase: 0.01 follows 0.01 on line 5");
  EXPECT_INPUT_ERROR(parse_sto("x\nendheader\ntime\ta\n0.02\t1\n\n0.01\t2\n", "b.sto"), "b.sto", 6,
                     "time does not increase: 0.01 follows 0.02 on line 4");
}

TEST(StoBad, VectorCellWithSomeComponentsMissingIsAnError) {
  // "1,,0,0" and a row cut after a comma ("0.5,0.5,0.5,") were read with a NaN component: an uncounted gap.
  EXPECT_INPUT_ERROR(parse_sto(quaternion_table("0\t1,,0,0\n"), "b.sto"), "b.sto", 7, "1 of its 4 Quaternion");
  EXPECT_INPUT_ERROR(parse_sto(quaternion_table("0\t1,0,0,0\n0.01\t0.5,0.5,0.5,"), "b.sto"), "b.sto", 8,
                     "column 'q': '0.5,0.5,0.5,' has 1 of its 4");
  EXPECT_INPUT_ERROR(parse_sto(quaternion_table("0\tnan,0,0,1\n"), "b.sto"), "b.sto", 7, "empty or NaN");
  EXPECT_INPUT_ERROR(parse_sto("DataType=Vec3\nendheader\ntime\tm\n0\t1,2,NaN\n", "v.sto"), "v.sto", 4,
                     "1 of its 3 Vec3");
  // A whole-cell gap stays a gap, also the last cell of a row that only a tab ends ("0.01\t": before, the row was
  // split at blanks, as one field, and refused).
  const StoTable t = parse_sto(quaternion_table("0\tnan,nan,nan,nan\n0.01\t\n0.02\t1,0,0,0\n"), "a.sto");
  ASSERT_EQ(t.rows(), 3);
  EXPECT_TRUE(t.values.row(0).hasNaN());
  EXPECT_TRUE(t.values.row(1).hasNaN());
  EXPECT_DOUBLE_EQ(t.values(2, 0), 1.0);
}

TEST(StoBad, QuaternionThatIsNotUnitIsAnErrorNotARotation) {
  // Normalising made (2, 0, 0, 0) and (1e300, 0, 0, 0) the identity; (1e300, 1e300, 1e300, 1e300) overflowed the
  // norm to inf and became an uncounted gap.
  for (const char* cell : {"2,0,0,0", "1e300,0,0,0", "1e300,1e300,1e300,1e300", "0.5,0.5,0,0"}) {
    const StoTable t = parse_sto(quaternion_table(std::string("0\t1,0,0,0\n0.01\t") + cell + "\n"), "b.sto");
    EXPECT_INPUT_ERROR(sto_orientation(t, "q"), "b.sto", 8, "expected a unit quaternion");
  }
  // Printed with few digits, a unit quaternion is still one: 0.71^2 * 2 = 1.0082.
  const ImuTable imu = sto_orientation(parse_sto(quaternion_table("0\t0.71,0.71,0,0\n"), "a.sto"), "q");
  EXPECT_NEAR(imu.global_from_sensor[0].norm(), 1.0, kExact);
}

TEST(Sto, OrientationGapsAreCountedAndMissingTimesInserted) {
  // Before: NaN cells were uncounted gaps, and a time step of two periods was read as one (every later sample one
  // period early, the rate (rows - 1) / span 25 % low).
  const StoTable t = parse_sto(quaternion_table("0\t1,0,0,0\n0.01\tNaN\n0.02\t0,0,0,0\n0.04\t0,1,0,0\n0.05\t"
                                                "0,0,1,0\n"),
                               "a.sto");
  const ImuTable imu = sto_orientation(t, "q");
  ASSERT_EQ(imu.samples(), 6);
  EXPECT_EQ(imu.dropped_samples, 1);
  EXPECT_DOUBLE_EQ(imu.rate_hz, 100.0);
  EXPECT_EQ(imu.rate_source, "header");
  EXPECT_TRUE(std::isnan(imu.global_from_sensor[1].w()));  // the NaN cell
  EXPECT_TRUE(std::isnan(imu.global_from_sensor[2].w()));  // the all-zero placeholder
  EXPECT_TRUE(std::isnan(imu.global_from_sensor[3].w()));  // the missing 0.03 s
  EXPECT_TRUE(std::isnan(imu.time_s[3]));
  EXPECT_DOUBLE_EQ(imu.global_from_sensor[4].x(), 1.0);
  EXPECT_NEAR(imu.time_s[4], 0.04, kExact);
  const auto has = [&](const std::string& w) {
    return std::find(imu.warnings.begin(), imu.warnings.end(), w) != imu.warnings.end();
  };
  EXPECT_TRUE(has("1 empty or NaN quaternion cells read as gaps"));
  EXPECT_TRUE(has("1 all-zero quaternions read as gaps"));
  EXPECT_TRUE(has("1 samples missing from the time column inserted as gaps"));
  EXPECT_EQ(imu.warnings.size(), 3u);  // parse_sto's "DataRate disagrees" came from the span without the gap
  // Without DataRate the period is the median step, the rate the span's with the missing sample counted.
  const ImuTable u = sto_orientation(
      parse_sto("DataType=Quaternion\nendheader\ntime\tq\n0\t1,0,0,0\n0.02\t1,0,0,0\n0.06\t1,0,0,0\n0.08\t1,0,0,0\n",
                "u.sto"),
      "q");
  EXPECT_EQ(u.samples(), 5);
  EXPECT_EQ(u.dropped_samples, 1);
  EXPECT_NEAR(u.rate_hz, 50.0, 1e-9);
  EXPECT_EQ(u.rate_source, "time column");
}

TEST(StoBad, OrientationTimeOffTheSampleGridIsAnError) {
  // A step of 1.5 periods is neither one sample nor a dropped one: the time base is not uniform.
  const StoTable t =
      parse_sto(quaternion_table("0\t1,0,0,0\n0.01\t1,0,0,0\n0.025\t1,0,0,0\n0.035\t1,0,0,0\n"), "b.sto");
  EXPECT_INPUT_ERROR(sto_orientation(t, "q"), "b.sto", 9, "expected a whole number of periods");
  // A jump of 1e6 periods is not a gap of a sampled recording (it would insert a million NaN rows).
  const StoTable u = parse_sto(quaternion_table("0\t1,0,0,0\n0.01\t1,0,0,0\n10000\t1,0,0,0\n"), "b.sto");
  EXPECT_INPUT_ERROR(sto_orientation(u, "q"), "b.sto", 9, "expected a whole number of periods");
}

TEST(StoBad, OrientationOfATableWithoutRowsIsAnError) {
  // Before: an ImuTable of 0 samples, with only a table warning.
  EXPECT_INPUT_ERROR(sto_orientation(parse_sto(quaternion_table(""), "b.sto"), "q"), "b.sto", 6, "no data rows");
}

TEST(Sto, EndsWithoutNewlineWithCrLfTrailingTabsAndABom) {
  // Not a defect (this passed before): the review's cases of line ends, padding and `Time` together in one file.
  const StoTable t = parse_sto(
      "\xEF\xBB\xBF"
      "Results\r\nversion=1\r\nnRows=2\r\nnColumns=3\r\ninDegrees=no\t\r\nendheader\t\r\n"
      "Time\ta\tb\t\r\n0\t1\t2\t\r\n0.5\t3\t4",
      "a.sto");
  EXPECT_EQ(t.columns, (std::vector<std::string>{"a", "b"}));
  ASSERT_EQ(t.rows(), 2);
  EXPECT_DOUBLE_EQ(t.values(1, 1), 4.0);
  EXPECT_TRUE(t.warnings.empty());
}

TEST(StoReal, AnIkMotPassedAsImuDataIsRefusedAsNotQuaternions) {
  IMUALIGN_REAL_DATA_OR_SKIP(path, "sto/opensim/leg69_IK_swing.mot");
  // Before: "the table has 32 columns; name one as the sensor", and naming one gave the DataType error.
  for (const std::string sensor : {"", "knee_angle_r"})
    EXPECT_INPUT_ERROR(read_imu_recording(RecordingRequest{path, "leg69.mot", "", sensor, 0.0}), "leg69.mot", 7,
                       "DataType is double, not Quaternion: no orientation columns, so not IMU data");
}

// ---- real files ----------------------------------------------------------------------------------------------

TEST(StoReal, Subject01WalkGrfSimmHeader) {
  IMUALIGN_REAL_DATA_OR_SKIP(path, "sto/opensim/subject01_walk1_grf.mot");
  EXPECT_EQ(std::filesystem::file_size(path), 68066u);  // the README's size: the expected file
  const StoTable t = read_sto(path);
  EXPECT_EQ(t.header_form, "SIMM");
  EXPECT_EQ(t.rows(), 451);
  EXPECT_EQ(t.columns.size(), 18u);  // datacolumns 19 counts time
  EXPECT_DOUBLE_EQ(t.time_s[0], 0.75);
  EXPECT_DOUBLE_EQ(t.time_s[450], 1.5);
  EXPECT_NEAR(t.rate_hz, 600.0, 1.0);
  EXPECT_EQ(t.columns[0], "ground_force_vx");
  EXPECT_GE(t.column("ground_force_pz"), 0);
  EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
}

TEST(StoReal, Leg69IkVersion1) {
  IMUALIGN_REAL_DATA_OR_SKIP(path, "sto/opensim/leg69_IK_swing.mot");
  EXPECT_EQ(std::filesystem::file_size(path), 18049u);  // the README's size: the expected file
  const StoTable t = read_sto(path);
  EXPECT_EQ(t.header_form, "version 1");
  EXPECT_EQ(t.name, "Results");
  EXPECT_TRUE(t.in_degrees);
  EXPECT_EQ(t.rows(), 31);
  EXPECT_EQ(t.columns.size(), 32u);  // nColumns=33 counts time
  EXPECT_NEAR(t.time_s[0], 0.117, 1e-3);
  EXPECT_NEAR(t.time_s[30], 0.617, 1e-3);
  EXPECT_NEAR(t.rate_hz, 60.0, 0.1);
  for (const char* c : {"pelvis_tilt", "pelvis_tx", "pelvis_ty", "hip_flexion_r", "knee_angle_r", "ankle_angle_r"})
    EXPECT_GE(t.column(c), 0) << c;
  EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
}

TEST(StoReal, OrientationQuatsVersion3) {
  IMUALIGN_REAL_DATA_OR_SKIP(path, "sto/opensim/orientation_quats.sto");
  EXPECT_EQ(std::filesystem::file_size(path), 3463u);  // the README's size: the expected file
  const StoTable t = read_sto(path);
  EXPECT_EQ(t.header_form, "version 3");
  EXPECT_EQ(t.data_type, "Quaternion");
  EXPECT_DOUBLE_EQ(t.rate_hz, 100.0);
  EXPECT_EQ(t.rows(), 6);
  EXPECT_EQ(t.columns, (std::vector<std::string>{"pelvis_imu", "tibia_r_imu", "femur_r_imu", "tibia_l_imu",
                                                 "femur_l_imu", "calcn_l_imu", "calcn_r_imu"}));
  for (long r = 0; r < t.rows(); ++r)
    for (int c = 0; c < 7; ++c) EXPECT_NEAR(t.values.row(r).segment<4>(4 * c).norm(), 1.0, kUnitNorm);
  const ImuTable femur = read_sto_orientation(path, "femur_r_imu");
  EXPECT_EQ(femur.samples(), 6);
  EXPECT_NEAR(femur.time_s[5], 0.05, kExact);
  EXPECT_NEAR(femur.global_from_sensor[0].w(), t.values(0, 8), kUnitNorm);
  EXPECT_EQ(femur.dropped_samples, 0);
  EXPECT_EQ(femur.rate_source, "header");
  EXPECT_TRUE(femur.warnings.empty()) << femur.warnings.front();
  EXPECT_THROW(read_sto_orientation(path, "femur_imu"), InputError);
}

}  // namespace
}  // namespace imualign
