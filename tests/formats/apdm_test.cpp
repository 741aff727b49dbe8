#include "imualign/formats/apdm.h"

#include "imualign/formats/registry.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "input_error_matchers.h"
#include "support/real_data.h"

namespace imualign {
namespace {

/// Synthetic values are short decimals; only binary rounding and unit factors separate them.
constexpr double kExact = 1e-12;
/// The APDM sample is not a rest trial (the feet accelerate), so |acc| is only checked to be gravity-dominated.
constexpr double kMinGravityDominated_m_s2 = 5.0;
constexpr double kMaxGravityDominated_m_s2 = 15.0;
/// The right ankle and right foot are nearly still in the sample (|acc| within 0.2 of g): R(q) acc is gravity to
/// within accelerometer bias plus ~1 deg of orientation error.
constexpr double kStillGravityTolerance_m_s2 = 0.35;

/// Two sensors, Format=7 layout as in the real export (device at the block start, label three columns later).
std::string format7(const std::string& rows) {
  return "Format=7,5718,,,Lumbar,,,,,,,,,,,5778,,,Right Ankle,,,,,,,,,,\n"
         "Time,Accelerometer,,,Gyroscope,,,Magnetometer,,,Barometer,Orientation,,,,Accelerometer,,,Gyroscope,,,"
         "Magnetometer,,,Barometer,Orientation,,,\n"
         ",X,Y,Z,X,Y,Z,X,Y,Z,,S,X,Y,Z,X,Y,Z,X,Y,Z,X,Y,Z,,S,X,Y,Z\n" +
         rows;
}
const std::string kRow1 =
    "1000000,1,2,3,0.1,0.2,0.3,10,20,30,4636858284341460992.000000,1,0,0,0,"
    "4,5,6,0.4,0.5,0.6,40,50,60,4636858284341460992.000000,0,0,0,1.01\n";
const std::string kRow2 =
    "1010000,1,2,3,0.1,0.2,0.3,10,20,30,4636858284341460992.000000,1,0,0,0,"
    "4,5,6,0.4,0.5,0.6,40,50,60,4636858284341460992.000000,0,0,0,1.01\n";

// Four numbers whose norm is not 1 are not an orientation (another column, a corrupted file): an error at the line,
// where normalising would have made (0, 0, 0, 2) a rotation. All zeros stays a gap (a writer's placeholder).
TEST(Apdm, AnOrientationThatIsNotAUnitQuaternionIsAnError) {
  const std::string head = "Time,A/Orientation/S,A/Orientation/X,A/Orientation/Y,A/Orientation/Z\n0,1,0,0,0\n";
  for (const char* row : {"10000,0,0,0,2\n", "10000,1e300,0,0,0\n", "10000,0.5,0,0,0\n"}) {
    try {
      (void)parse_apdm(head + row, "o.csv");
      ADD_FAILURE() << "accepted " << row;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("o.csv:3: A/Orientation"));
      EXPECT_THAT(e.what(), ::testing::HasSubstr("expected a unit quaternion"));
    }
  }
  const ImuTable t = parse_apdm(head + "10000,0,0,0,0\n20000,0.7071068,0,0,0.7071068\n", "o.csv");
  ASSERT_EQ(t.global_from_sensor.size(), 3u);
  EXPECT_TRUE(std::isnan(t.global_from_sensor[1].w()));
  EXPECT_NEAR(t.global_from_sensor[2].norm(), 1.0, kExact);
}

TEST(Apdm, Format7PicksSensorByLabelOrDevice) {
  ApdmOptions by_label;
  by_label.sensor = "Right Ankle";
  const ImuTable a = parse_apdm(format7(kRow1 + kRow2), "a.csv", by_label);
  EXPECT_EQ(a.format, "apdm");
  EXPECT_EQ(a.sensor, "Right Ankle");
  ASSERT_EQ(a.samples(), 2);
  EXPECT_DOUBLE_EQ(a.acc_m_s2(0, 0), 4.0);
  EXPECT_DOUBLE_EQ(a.gyr_rad_s(1, 2), 0.6);
  EXPECT_DOUBLE_EQ(a.mag(0, 1), 50.0);
  EXPECT_DOUBLE_EQ(a.global_from_sensor[0].z(), 1.0);  // normalised (printed 1.01)
  EXPECT_NEAR(a.time_s[1], 0.01, kExact);              // microseconds -> seconds from the first sample
  EXPECT_NEAR(a.rate_hz, 100.0, 1e-9);
  EXPECT_EQ(a.rate_source, "time column");
  ApdmOptions by_device;
  by_device.sensor = "5718";
  const ImuTable b = parse_apdm(format7(kRow1), "a.csv", by_device);
  EXPECT_EQ(b.sensor, "Lumbar");
  EXPECT_DOUBLE_EQ(b.acc_m_s2(0, 2), 3.0);
  by_label.sensor = "right ankle";  // case-insensitive when nothing matches exactly
  EXPECT_EQ(parse_apdm(format7(kRow1), "a.csv", by_label).sensor, "Right Ankle");
}

TEST(Apdm, SingleRowHeaderWithUnits) {
  const std::string text =
      "Time (s),Shank/Accelerometer/X (g),Shank/Accelerometer/Y (g),Shank/Accelerometer/Z (g),"
      "Shank/Gyroscope/X (deg/s),Shank/Gyroscope/Y (deg/s),Shank/Gyroscope/Z (deg/s),Shank/Barometer/P\n"
      "10.0,0,0,1,180,0,-90,12345678901234567890\n"
      "10.5,,0,1,0,0,0,1\n";
  const ImuTable t = parse_apdm(text, "s.csv");
  EXPECT_EQ(t.sensor, "Shank");
  EXPECT_NEAR(t.acc_m_s2(0, 2), 9.80665, kExact);
  EXPECT_NEAR(t.gyr_rad_s(0, 0), M_PI, kExact);
  EXPECT_NEAR(t.gyr_rad_s(0, 2), -M_PI / 2, kExact);
  EXPECT_TRUE(std::isnan(t.acc_m_s2(1, 1)));
  EXPECT_NEAR(t.time_s[1], 0.5, kExact);
  EXPECT_EQ(t.mag.rows(), 0);
  EXPECT_TRUE(t.global_from_sensor.empty());
}

TEST(Apdm, SingleRowDefaultsToMicroseconds) {
  const ImuTable t =
      parse_apdm("Time,A/Accelerometer/X,A/Accelerometer/Y,A/Accelerometer/Z\r\n0,1,2,3\r\n7812,1,2,3\r\n", "s.csv");
  EXPECT_NEAR(t.time_s[1], 0.007812, kExact);
}

TEST(Apdm, TimeWithoutUnitButFractionsIsSeconds) {
  const ImuTable t = parse_apdm(
      "Time,A/Accelerometer/X,A/Accelerometer/Y,A/Accelerometer/Z\n12.5,1,2,3\n12.51,1,2,3\n12.52,1,2,3\n", "s.csv");
  EXPECT_NEAR(t.time_s[2], 0.02, 1e-9);
  EXPECT_NEAR(t.rate_hz, 100.0, 1e-6);
}

TEST(Apdm, Format7LabelBeforeDeviceNumber) {
  const ImuTable t = parse_apdm("Format=7,Shank,,1234\nTime,Accelerometer,,\n,X,Y,Z\n0,1,2,3\n", "s.csv", {"1234"});
  EXPECT_EQ(t.sensor, "Shank");
}

TEST(Apdm, SemicolonDelimiter) {
  const ImuTable t = parse_apdm("Time;A/Gyroscope/X;A/Gyroscope/Y;A/Gyroscope/Z\n0;1;2;3\n", "s.csv");
  EXPECT_DOUBLE_EQ(t.gyr_rad_s(0, 1), 2.0);
}

TEST(Apdm, SemicolonExportWithDecimalCommas) {
  // redteam-imu: threw "expected a number, found '0,5'" before.
  const ImuTable t = parse_apdm("Time (s);A/Gyroscope/X;A/Gyroscope/Y;A/Gyroscope/Z\n0,00;0,5;-1,25;3\n0,01;1;2;3\n",
                                "s.csv");
  EXPECT_DOUBLE_EQ(t.gyr_rad_s(0, 0), 0.5);
  EXPECT_DOUBLE_EQ(t.gyr_rad_s(0, 1), -1.25);
  EXPECT_NEAR(t.rate_hz, 100.0, 1e-9);
  const ImuTable tab = parse_apdm("Time\tA/Gyroscope/X\tA/Gyroscope/Y\tA/Gyroscope/Z\n0\t0,5\t1\t2\n", "s.csv");
  EXPECT_DOUBLE_EQ(tab.gyr_rad_s(0, 0), 0.5);
}

TEST(Apdm, ADelimiterAtTheEndOfEveryLineIsNoExtraColumn) {
  // Spreadsheet tools end every line with a delimiter: the three header rows then end in an empty column, which is
  // no channel (it was read as an Orientation axis named '' and refused).
  const auto with_trailing_comma = [](const std::string& text) {
    std::string out;
    for (const char c : text) out += c == '\n' ? std::string(",\n") : std::string(1, c);
    return out;
  };
  const ImuTable t = parse_apdm(with_trailing_comma(format7(kRow1 + kRow2)), "a.csv", {"Right Ankle"});
  ASSERT_EQ(t.samples(), 2);
  EXPECT_DOUBLE_EQ(t.acc_m_s2(0, 0), 4.0);
  EXPECT_DOUBLE_EQ(t.global_from_sensor[1].z(), 1.0);
  const ImuTable single = parse_apdm("Time,A/Gyroscope/X,A/Gyroscope/Y,A/Gyroscope/Z,\n0,1,2,3\n", "s.csv");
  EXPECT_DOUBLE_EQ(single.gyr_rad_s(0, 2), 3.0);
}

// ---- found by adversarial review (redteam-imu): each failed before its fix ------------------------------------

TEST(Apdm, ATimeStepOfSeveralPeriodsIsDroppedSamplesNotAShift) {
  // 128 Hz Opal steps of 7812/7813 us; the sample at 23437 us is missing.
  const ImuTable t = parse_apdm(
      "Time,A/Accelerometer/X,A/Accelerometer/Y,A/Accelerometer/Z,A/Orientation/S,A/Orientation/X,A/Orientation/Y,"
      "A/Orientation/Z\n"
      "0,1,1,1,1,0,0,0\n7812,2,2,2,1,0,0,0\n15625,3,3,3,1,0,0,0\n31250,4,4,4,1,0,0,0\n39062,5,5,5,1,0,0,0\n",
      "s.csv");
  ASSERT_EQ(t.samples(), 6);
  EXPECT_EQ(t.dropped_samples, 1);
  EXPECT_TRUE(std::isnan(t.acc_m_s2(3, 0)));
  EXPECT_TRUE(std::isnan(t.global_from_sensor[3].w()));
  EXPECT_DOUBLE_EQ(t.acc_m_s2(4, 0), 4.0);
  EXPECT_NEAR(t.time_s[4], 0.03125, kExact);
  EXPECT_NEAR(t.time_s[3], 0.0234375, kExact);  // the gap halfway between its neighbours
  // 5 periods over 39,062 us: the rate is that of the samples, not of the rows read.
  EXPECT_NEAR(t.rate_hz, 5.0 / 0.039062, 1e-9);
}

TEST(Apdm, ThreeRowsWithOneTimeJump) {
  // Of the steps 7812 and 15625 us the period is the shorter: the upper median took 15625 and found no gap.
  const ImuTable t =
      parse_apdm("Time,A/Accelerometer/X,A/Accelerometer/Y,A/Accelerometer/Z\n0,1,1,1\n7812,2,2,2\n23437,3,3,3\n", "s.csv");
  EXPECT_EQ(t.samples(), 4);
  EXPECT_EQ(t.dropped_samples, 1);
}

TEST(ApdmBad, TimeGoingBackOrRepeatedIsRefused) {
  const std::string head = "Time,A/Accelerometer/X,A/Accelerometer/Y,A/Accelerometer/Z\n";
  EXPECT_INPUT_ERROR(parse_apdm(head + "0,1,2,3\n10000,1,2,3\n5000,1,2,3\n", "b.csv"), "b.csv", 4,
                     "Time does not increase: 5000 follows 10000 on line 3");
  EXPECT_INPUT_ERROR(parse_apdm(head + "0,1,2,3\n0,1,2,3\n", "b.csv"), "b.csv", 3, "Time does not increase");
}

TEST(Apdm, SingleRowHeaderWithoutSlashesQuantityAxisAndUnit) {
  const ImuTable a = parse_apdm(
      "Time (s),Accelerometer X (m/s^2),Accelerometer Y (m/s^2),Accelerometer Z (m/s^2),Gyroscope X (deg/s),"
      "Gyroscope Y (deg/s),Gyroscope Z (deg/s),Barometer (kPa)\n"
      "0.00,0,0,9.8,180,0,-90,4636858284341460992.000000\n0.01,0,0,9.8,0,0,0,4636858284341460992.000000\n",
      "s.csv");
  ASSERT_EQ(a.acc_m_s2.rows(), 2);
  ASSERT_EQ(a.gyr_rad_s.rows(), 2);
  EXPECT_NEAR(a.acc_m_s2(0, 2), 9.8, kExact);
  EXPECT_NEAR(a.gyr_rad_s(0, 0), M_PI, kExact);
  EXPECT_NEAR(a.gyr_rad_s(0, 2), -M_PI / 2, kExact);
  EXPECT_NEAR(a.rate_hz, 100.0, 1e-9);
  ApdmOptions o;
  o.sensor = "Right Ankle";
  const ImuTable b = parse_apdm(
      "Time,Lumbar Gyroscope X,Lumbar Gyroscope Y,Lumbar Gyroscope Z,Right Ankle Gyroscope_X,Right Ankle Gyroscope_Y,"
      "Right Ankle Gyroscope_Z\n0,1,2,3,4,5,6\n",
      "s.csv", o);
  EXPECT_EQ(b.sensor, "Right Ankle");
  ASSERT_EQ(b.gyr_rad_s.rows(), 1);
  EXPECT_DOUBLE_EQ(b.gyr_rad_s(0, 0), 4.0);
}

TEST(Apdm, ASingleRowHeaderWithoutSlashesIsDetectedAsApdm) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "imualign-apdm-detect";
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "opal.csv";
  {
    std::ofstream out(file);
    out << "Time (s),Accelerometer X (m/s^2),Accelerometer Y (m/s^2),Accelerometer Z (m/s^2)\n0,0,0,9.8\n";
  }
  EXPECT_EQ(detect_format(file, "opal.csv"), "apdm");
  std::filesystem::remove_all(dir);
}

TEST(Apdm, SensorLabelMatchesAcrossSpacesUnderscoresAndCase) {
  for (const char* name : {"right  ankle", " Right Ankle ", "RIGHT_ANKLE"}) {
    ApdmOptions o;
    o.sensor = name;
    EXPECT_EQ(parse_apdm(format7(kRow1), "a.csv", o).sensor, "Right Ankle") << name;
  }
}

TEST(Apdm, DeviceIdMatchesInMotionStudioSpelling) {
  for (const char* name : {"SI-005718", "si_5718", "SI 005718", "005718", "SI5718"}) {
    ApdmOptions o;
    o.sensor = name;
    EXPECT_EQ(parse_apdm(format7(kRow1), "a.csv", o).sensor, "Lumbar") << name;
  }
  // Not a device number: no match by this rule, and the error lists the sensors present.
  for (const std::string name : {"SI-", "SX-005718", "5718a", "57"}) {
    ApdmOptions o;
    o.sensor = name;
    EXPECT_INPUT_ERROR(parse_apdm(format7(kRow1), "a.csv", o), "a.csv", 1,
                       "sensor '" + name + "' not in the file (sensors: Lumbar (5718), Right Ankle (5778))");
  }
}

TEST(ApdmBad, BadNumberNamesTheAxisLetter) {
  std::string row = kRow1;
  row.replace(row.find("0.5"), 3, "oops");
  ApdmOptions o;
  o.sensor = "Right Ankle";
  EXPECT_INPUT_ERROR(parse_apdm(format7(row), "b.csv", o), "b.csv", 4, "column 'Right Ankle/Gyroscope/Y'");
}

// ---- broken inputs -------------------------------------------------------------------------------------------

TEST(ApdmBad, SensorMissingListsThePresentOnes) {
  ApdmOptions o;
  o.sensor = "Left Ankle";
  EXPECT_INPUT_ERROR(parse_apdm(format7(kRow1), "b.csv", o), "b.csv", 1,
                     "sensor 'Left Ankle' not in the file (sensors: Lumbar (5718), Right Ankle (5778))");
}
TEST(ApdmBad, SensorNotChosenAmongSeveral) {
  EXPECT_INPUT_ERROR(parse_apdm(format7(kRow1), "b.csv"), "b.csv", 1, "2 sensors in the file");
}
TEST(ApdmBad, SensorAmbiguous) {
  std::string text = format7(kRow1);
  text.replace(text.find("Right Ankle"), 11, "Lumbar");
  ApdmOptions o;
  o.sensor = "Lumbar";
  EXPECT_INPUT_ERROR(parse_apdm(text, "b.csv", o), "b.csv", 1, "is ambiguous");
}
TEST(ApdmBad, UnknownUnit) {
  EXPECT_INPUT_ERROR(parse_apdm("Time,A/Accelerometer/X (ft/s^2),A/Accelerometer/Y,A/Accelerometer/Z\n", "b.csv"),
                     "b.csv", 1, "unknown unit 'ft/s^2'");
  EXPECT_INPUT_ERROR(parse_apdm("Time (h),A/Accelerometer/X,A/Accelerometer/Y,A/Accelerometer/Z\n", "b.csv"), "b.csv",
                     1, "unknown unit 'h'");
}
TEST(ApdmBad, IncompleteAxes) {
  EXPECT_INPUT_ERROR(parse_apdm("Time,A/Accelerometer/X,A/Accelerometer/Y\n0,1,2\n", "b.csv"), "b.csv", 1,
                     "Accelerometer has 2 of 3 axes");
}
TEST(ApdmBad, UnknownAxisAndDuplicates) {
  EXPECT_INPUT_ERROR(parse_apdm("Time,A/Accelerometer/Q\n", "b.csv"), "b.csv", 1, "unknown axis 'Q'");
  EXPECT_INPUT_ERROR(parse_apdm("Time,A/Gyroscope/X,A/Gyroscope/X\n", "b.csv"), "b.csv", 1, "duplicated column name");
}
TEST(ApdmBad, NoTimeColumn) {
  EXPECT_INPUT_ERROR(parse_apdm("A/Accelerometer/X,A/Accelerometer/Y,A/Accelerometer/Z\n", "b.csv"), "b.csv", 1,
                     "no Time column");
}
TEST(ApdmBad, TruncatedHeaderAndRows) {
  EXPECT_INPUT_ERROR(parse_apdm("Format=7,1,,,A\nTime,Accelerometer,,\n", "b.csv"), "b.csv", 3, "axis row");
  EXPECT_INPUT_ERROR(parse_apdm(format7(kRow1 + "1020000,1,2"), "b.csv", {"Lumbar"}), "b.csv", 5, "expected 29 fields");
  EXPECT_INPUT_ERROR(parse_apdm(format7(""), "b.csv", {"Lumbar"}), "b.csv", 4, "no data rows");
  EXPECT_INPUT_ERROR(parse_apdm("", "b.csv"), "b.csv", 1, "empty file");
}
TEST(ApdmBad, BadNumbers) {
  const std::string head = "Time,A/Accelerometer/X,A/Accelerometer/Y,A/Accelerometer/Z\n";
  EXPECT_INPUT_ERROR(parse_apdm(head + "0,1,2,inf\n", "b.csv"), "b.csv", 2, "expected a finite number");
  EXPECT_INPUT_ERROR(parse_apdm(head + "NaN,1,2,3\n", "b.csv"), "b.csv", 2, "column 'Time'");
  EXPECT_INPUT_ERROR(parse_apdm(head + "0,1,x2,3\n", "b.csv"), "b.csv", 2, "expected a number, found 'x2'");
}
TEST(ApdmBad, NoSensorColumns) {
  EXPECT_INPUT_ERROR(parse_apdm("Time,Foo\n", "b.csv"), "b.csv", 1, "no sensor columns");
}

// ---- real file -----------------------------------------------------------------------------------------------

TEST(ApdmReal, Format7SixOpals) {
  IMUALIGN_REAL_DATA_OR_SKIP(path, "apdm/opensim-tests/apdm_format7.csv");
  EXPECT_EQ(std::filesystem::file_size(path), 3555u);  // the README's size: the expected file
  ApdmOptions o;
  o.sensor = "Right Ankle";
  const ImuTable t = read_apdm(path, o);
  EXPECT_EQ(t.samples(), 3);
  EXPECT_NEAR(t.rate_hz, 128.0, 0.5);  // 7.8 ms steps
  EXPECT_NEAR(t.acc_m_s2(0, 0), -9.900204, kExact);
  EXPECT_NEAR(t.gyr_rad_s(0, 0), -0.324717, kExact);
  EXPECT_NEAR(t.mag(0, 0), -55.311745, kExact);
  EXPECT_NEAR(t.global_from_sensor[0].w(), -0.034044, 1e-4);  // printed with 6 decimals, then normalised
  for (const char* name : {"Lumbar", "Right Ankle", "Left Ankle", "Left Foot", "Chest", "Right Foot"}) {
    o.sensor = name;
    const ImuTable s = read_apdm(path, o);
    EXPECT_EQ(s.samples(), 3) << name;
    EXPECT_EQ(s.global_from_sensor.size(), 3u);
    for (long k = 0; k < 3; ++k) {
      EXPECT_GT(s.acc_m_s2.row(k).norm(), kMinGravityDominated_m_s2) << name;
      EXPECT_LT(s.acc_m_s2.row(k).norm(), kMaxGravityDominated_m_s2) << name;
      const Eigen::Vector3d g = s.global_from_sensor[static_cast<std::size_t>(k)] * s.acc_m_s2.row(k).transpose();
      EXPECT_GT(g.z(), kMinGravityDominated_m_s2) << name;  // the orientation maps sensor axes to a z-up frame
      if (std::string(name) == "Right Ankle" || std::string(name) == "Right Foot") {  // the two still sensors
        EXPECT_NEAR(g.x(), 0.0, kStillGravityTolerance_m_s2) << name;
        EXPECT_NEAR(g.y(), 0.0, kStillGravityTolerance_m_s2) << name;
        EXPECT_NEAR(g.z(), 9.81, kStillGravityTolerance_m_s2) << name;
      }
      EXPECT_TRUE(s.gyr_rad_s.row(k).allFinite());
    }
  }
  o.sensor = "6833";
  EXPECT_EQ(read_apdm(path, o).sensor, "Right Foot");
}

}  // namespace
}  // namespace imualign
