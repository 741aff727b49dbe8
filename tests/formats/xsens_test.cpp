#include "imualign/formats/xsens.h"

#include "imualign/formats/registry.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>

#include "imualign/formats/text_lines.h"
#include "input_error_matchers.h"
#include "support/real_data.h"
#include "support/utf16.h"

namespace imualign {
namespace {

/// Values in the synthetic files are written exactly; only binary rounding separates them from the expectation.
constexpr double kExact = 1e-12;
/// Real rest recordings: accelerometer noise (~0.05 m/s^2) plus orientation-filter error (~1 deg -> 0.17 m/s^2).
constexpr double kRestGravityTolerance_m_s2 = 0.35;
/// |acc| at rest against standard gravity: sensor bias and calibration (~1 %).
constexpr double kRestNormTolerance_m_s2 = 0.2;
/// Mat entries printed with 6 decimals: a quaternion built from them matches to ~1e-6.
constexpr double kPrintedRounding = 1e-5;

std::string old_header(const char* rate = "100.0Hz") {
  return std::string("// Start Time: Unknown\n// Update Rate: ") + rate +
         "\n// Filter Profile: human (46.1)\n// Option Flags: AHS Disabled ICC Disabled \n// Firmware Version: 4.0.2\n";
}

TEST(Xsens, OldHeaderTabQuaternionFile) {
  const std::string text =
      old_header() +
      "PacketCounter\tSampleTimeFine\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\tQuat_q0\tQuat_q1\tQuat_q2\tQuat_q3\n"
      "00010\t\t1\t2\t3\t0.1\t0.2\t0.3\t-1.02\t0\t0\t0\n"
      "00011\t\t4\t5\t6\t0.4\t0.5\t0.6\t0\t0\t0\t1\n";
  const ImuTable t = parse_xsens(text, "dir/trial-000_00B4227C.txt");
  EXPECT_EQ(t.format, "xsens");
  EXPECT_EQ(t.sensor, "00B4227C");
  EXPECT_EQ(t.rate_source, "header");
  EXPECT_DOUBLE_EQ(t.rate_hz, 100.0);
  ASSERT_EQ(t.samples(), 2);
  EXPECT_NEAR(t.time_s[1], 0.01, kExact);
  EXPECT_DOUBLE_EQ(t.acc_m_s2(1, 2), 6.0);
  EXPECT_DOUBLE_EQ(t.gyr_rad_s(0, 1), 0.2);
  EXPECT_EQ(t.mag.rows(), 0);
  ASSERT_EQ(t.global_from_sensor.size(), 2u);
  EXPECT_DOUBLE_EQ(t.global_from_sensor[0].w(), -1.0);  // normalised (printed -1.02), sign kept
  EXPECT_DOUBLE_EQ(t.global_from_sensor[1].z(), 1.0);
  EXPECT_EQ(t.dropped_samples, 0);
}

// Quat_q0..q3 whose norm is not 1 are not an orientation: an error at the line, where normalising would have made
// (2, 0, 0, 0) the identity. All zeros stays a gap, counted.
TEST(Xsens, AQuaternionThatIsNotUnitIsAnError) {
  const std::string head = old_header() + "PacketCounter\tQuat_q0\tQuat_q1\tQuat_q2\tQuat_q3\n00010\t1\t0\t0\t0\n";
  for (const char* row : {"00011\t2\t0\t0\t0\n", "00011\t0\t1e300\t1e300\t0\n", "00011\t0.9\t0\t0\t0\n"}) {
    try {
      (void)parse_xsens(head + row, "dir/trial-000_00B4227C.txt");
      ADD_FAILURE() << "accepted " << row;
    } catch (const InputError& e) {
      EXPECT_THAT(e.what(), ::testing::HasSubstr("00B4227C.txt:8: Quat_q0..q3"));
      EXPECT_THAT(e.what(), ::testing::HasSubstr("expected a unit quaternion"));
    }
  }
  const ImuTable t = parse_xsens(head + "00011\t0\t0\t0\t0\n", "dir/trial-000_00B4227C.txt");
  ASSERT_EQ(t.global_from_sensor.size(), 2u);
  EXPECT_TRUE(std::isnan(t.global_from_sensor[1].w()));
}

TEST(Xsens, NewHeaderCommaNoRateUsesSampleTimeFineAcrossTheWrap) {
  const std::string text =
      "\xEF\xBB\xBF// General information: \r\n//  MT Manager version: 2022.2.0 \r\n// Device information: \r\n"
      "//  DeviceId: 00B42D4B\r\n// Device settings: \r\n// Coordinate system: ENU\r\n"
      "PacketCounter,SampleTimeFine,Acc_X,Acc_Y,Acc_Z\r\n"
      "1,4294967096,0,0,9.8\r\n"  // 2^32 - 200 ticks
      "2,4294967196,0,0,9.8\r\n"
      "3,4,0,0,9.8\r\n"  // wrapped: +104 ticks
      "4,104,0,0,9.8\r\n";
  const ImuTable t = parse_xsens(text, "x.txt");
  EXPECT_EQ(t.sensor, "00B42D4B");
  EXPECT_EQ(t.rate_source, "SampleTimeFine");
  EXPECT_NEAR(t.rate_hz, 100.0, kExact);  // median step of 100, 104, 100 ticks
  EXPECT_EQ(t.samples(), 4);
  EXPECT_NEAR(t.time_s[3], 0.03, kExact);
  bool block = false;
  for (const auto& [k, v] : t.info) block |= k == "header" && v == "MT Manager 2019+";
  EXPECT_TRUE(block);
}

TEST(Xsens, FallbackRateAndNoRate) {
  const std::string text = "PacketCounter;Acc_X;Acc_Y;Acc_Z\n1;0;0;1\n2;0;0;1\n";
  XsensOptions options;
  options.fallback_rate_hz = 60.0;
  const ImuTable a = parse_xsens(text, "x.txt", options);
  EXPECT_EQ(a.rate_source, "option");
  EXPECT_DOUBLE_EQ(a.rate_hz, 60.0);
  EXPECT_FALSE(a.warnings.empty());
  const ImuTable b = parse_xsens(text, "x.txt");
  EXPECT_EQ(b.rate_hz, 0.0);
  EXPECT_EQ(b.rate_source, "");
  EXPECT_TRUE(std::isnan(b.time_s[1]));
  options.fallback_rate_hz = -1;
  EXPECT_THROW(parse_xsens(text, "x.txt", options), InputError);
}

TEST(Xsens, SemicolonExportWithDecimalCommas) {
  const ImuTable t = parse_xsens(old_header() + "PacketCounter;Acc_X;Acc_Y;Acc_Z\n1;9,81;-0,5;0.25\n", "x.txt");
  EXPECT_DOUBLE_EQ(t.acc_m_s2(0, 0), 9.81);
  EXPECT_DOUBLE_EQ(t.acc_m_s2(0, 1), -0.5);
  EXPECT_DOUBLE_EQ(t.acc_m_s2(0, 2), 0.25);
}

TEST(Xsens, UpdateRateDisagreeingWithSampleTimeFineWarnsAndTheDataWin) {
  // redteam-imu: the header used to be kept, so every time stamp was off by 100/60 with only a warning.
  const ImuTable t = parse_xsens(old_header("60Hz") + "PacketCounter\tSampleTimeFine\n1\t0\n2\t100\n3\t200\n", "x.txt");
  EXPECT_DOUBLE_EQ(t.rate_hz, 100.0);
  EXPECT_EQ(t.rate_source, "SampleTimeFine");
  EXPECT_NEAR(t.time_s[2], 0.02, kExact);
  bool warned = false;
  for (const auto& w : t.warnings) warned |= w.find("SampleTimeFine steps give 100 Hz; using 100 Hz") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(Xsens, SpaceDelimitedWithEmptyFieldsAndDecimalCommaRate) {
  const ImuTable t = parse_xsens(
      "// Update Rate: 60,0Hz\nPacketCounter SampleTimeFine Year Acc_X Acc_Y Acc_Z\n00001   1 2 3\n00002   4 5 6\n",
      "x.txt");
  EXPECT_DOUBLE_EQ(t.rate_hz, 60.0);
  ASSERT_EQ(t.samples(), 2);
  EXPECT_DOUBLE_EQ(t.acc_m_s2(1, 2), 6.0);
}

TEST(Xsens, SpaceDelimited) {
  const ImuTable t = parse_xsens(old_header() + "PacketCounter  Acc_X Acc_Y Acc_Z\n  7  1 2 3\n 8 4 5 6  \n", "x.txt");
  ASSERT_EQ(t.samples(), 2);
  EXPECT_DOUBLE_EQ(t.acc_m_s2(1, 0), 4.0);
}

TEST(Xsens, DroppedPacketsBecomeNaNRowsAcrossThe16BitWrap) {
  const std::string text = old_header() +
                           "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\n"
                           "65533\t1\t1\t1\n"
                           "65535\t2\t2\t2\n"  // 65534 dropped
                           "00001\t3\t3\t3\n"  // 0 dropped
                           "00002\t4\t4\t4\n";
  const ImuTable t = parse_xsens(text, "x.txt");
  ASSERT_EQ(t.samples(), 6);
  EXPECT_EQ(t.dropped_samples, 2);
  EXPECT_TRUE(std::isnan(t.acc_m_s2(1, 0)));
  EXPECT_DOUBLE_EQ(t.acc_m_s2(2, 0), 2.0);
  EXPECT_TRUE(std::isnan(t.acc_m_s2(3, 2)));
  EXPECT_DOUBLE_EQ(t.acc_m_s2(4, 0), 3.0);
  EXPECT_NEAR(t.time_s[5], 0.05, kExact);  // a gap, not a shift
  EXPECT_FALSE(t.warnings.empty());
}

TEST(Xsens, EmptyAndNaNFieldsAreGaps) {
  const std::string text = old_header() +
                           "PacketCounter,Acc_X,Acc_Y,Acc_Z,Quat_q0,Quat_q1,Quat_q2,Quat_q3\n"
                           "1,NaN,2,3,1,0,0,0\n"
                           "2,1,2,3,,,,\n";
  const ImuTable t = parse_xsens(text, "x.txt");
  EXPECT_TRUE(std::isnan(t.acc_m_s2(0, 1)));  // a NaN component makes the whole sample a gap
  EXPECT_DOUBLE_EQ(t.acc_m_s2(1, 1), 2.0);
  EXPECT_TRUE(std::isnan(t.global_from_sensor[1].w()));
}

TEST(Xsens, MatIsBuiltByIndexNotByColumnPositionAndAgreesWithQuat) {
  const Eigen::Quaterniond q = Eigen::Quaterniond(0.3, -0.5, 0.7, 0.4).normalized();
  const Eigen::Matrix3d r = q.toRotationMatrix();
  // Columns deliberately in a scrambled order.
  const int order[9][2] = {{3, 3}, {1, 2}, {2, 1}, {1, 1}, {3, 1}, {2, 3}, {2, 2}, {1, 3}, {3, 2}};
  std::string head = "PacketCounter", row = "5";
  for (const auto& ij : order) {
    head += "\tMat[" + std::to_string(ij[0]) + "][" + std::to_string(ij[1]) + "]";
    row += "\t" + std::to_string(r(ij[0] - 1, ij[1] - 1));
  }
  const ImuTable t = parse_xsens(old_header() + head + "\n" + row + "\n", "x.txt");
  ASSERT_EQ(t.global_from_sensor.size(), 1u);
  EXPECT_LT(t.global_from_sensor[0].angularDistance(q), kPrintedRounding);
  // Both Quat and Mat present: Quat is used and agreement is checked.
  std::string both_head = head + "\tQuat_q0\tQuat_q1\tQuat_q2\tQuat_q3";
  std::string both_row = row + "\t" + std::to_string(q.w()) + "\t" + std::to_string(q.x()) + "\t" +
                         std::to_string(q.y()) + "\t" + std::to_string(q.z());
  const ImuTable b = parse_xsens(old_header() + both_head + "\n" + both_row + "\n", "x.txt");
  EXPECT_LT(b.global_from_sensor[0].angularDistance(t.global_from_sensor[0]), kPrintedRounding);
  const auto disagree = [](const ImuTable& x) {
    for (const auto& w : x.warnings)
      if (w.find("disagree") != std::string::npos) return true;
    return false;
  };
  EXPECT_FALSE(disagree(b));
  std::string bad_row = row + "\t1\t0\t0\t0";
  const ImuTable c = parse_xsens(old_header() + both_head + "\n" + bad_row + "\n", "x.txt");
  EXPECT_TRUE(disagree(c));
}

TEST(Xsens, RollPitchYawDegrees) {
  const ImuTable t = parse_xsens(old_header() + "PacketCounter\tRoll\tPitch\tYaw\n1\t10\t-20\t30\n", "x.txt");
  const double d = M_PI / 180.0;
  const Eigen::Quaterniond expected = Eigen::AngleAxisd(30 * d, Eigen::Vector3d::UnitZ()) *
                                      Eigen::AngleAxisd(-20 * d, Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(10 * d, Eigen::Vector3d::UnitX());
  EXPECT_LT(t.global_from_sensor[0].angularDistance(expected), kExact);
}

TEST(Xsens, FileWithoutAccOrGyrIsReadWithEmptyChannels) {
  const ImuTable t = parse_xsens(old_header() + "PacketCounter\tMag_X\tMag_Y\tMag_Z\n1\t1\t0\t0\n", "x.txt");
  EXPECT_EQ(t.acc_m_s2.rows(), 0);
  EXPECT_EQ(t.gyr_rad_s.rows(), 0);
  EXPECT_EQ(t.mag.rows(), 1);
}

TEST(Xsens, DeviceIdHeaderWinsOverFileNameWithWarning) {
  const ImuTable t =
      parse_xsens("//  DeviceId: 00B42D4B\nPacketCounter\tAcc_X\tAcc_Y\tAcc_Z\n1\t0\t0\t1\n", "a_00B4227C.txt");
  EXPECT_EQ(t.sensor, "00B42D4B");
  EXPECT_FALSE(t.warnings.empty());
}

// ---- found by adversarial review (redteam-imu): each failed before its fix ------------------------------------

/// The preamble an Xsens DOT app export writes before its column header (layout of real DOT exports).
std::string dot_preamble(bool with_rate) {
  return std::string("sep=,\nDeviceTag:,bei,,,,\nFirmwareVersion:,1.6.0,,,,\nAppVersion:,2021.0,,,,\n") +
         (with_rate ? "OutputRate:,60Hz,,,,\n" : "") +
         "StartTime: ,2021-08-30_17:05:05_000 GMT+8\n\xC2\xA9 Xsens Technologies B. V. 2005-2021\n\n";
}

TEST(XsensDot, PreambleEulerAndGyroscopeInDegreesPerSecond) {
  const std::string text = dot_preamble(true) +
                           "PacketCounter,SampleTimeFine,Euler_X,Euler_Y,Euler_Z,Acc_X,Acc_Y,Acc_Z,Gyr_X,Gyr_Y,Gyr_Z\n"
                           "0,2974023062,0,0,0,0,0,0,0,0,0\n"  // the DOT placeholder row
                           "1,2974039729,10,-20,30,0.1,0.2,-9.8,90,-180,45\n"
                           "2,2974056396,10,-20,30,0.1,0.2,-9.8,0.5,0,0\n";
  const ImuTable t = parse_xsens(text, "bei_D4CA6EF17860_20210830_170505.csv");
  bool dot = false;
  for (const auto& [k, v] : t.info) dot |= k == "header" && v == "Xsens DOT";
  EXPECT_TRUE(dot);
  EXPECT_EQ(t.sensor, "bei");
  EXPECT_EQ(t.rate_source, "header");
  EXPECT_DOUBLE_EQ(t.rate_hz, 60.0);
  ASSERT_EQ(t.samples(), 3);
  EXPECT_TRUE(std::isnan(t.acc_m_s2(0, 0)));  // (0, 0, 0) is a placeholder, not a measurement
  EXPECT_TRUE(std::isnan(t.gyr_rad_s(0, 0)));
  EXPECT_NEAR(t.gyr_rad_s(1, 0), M_PI / 2, kExact);  // 90 deg/s
  EXPECT_NEAR(t.gyr_rad_s(1, 1), -M_PI, kExact);
  EXPECT_NEAR(t.acc_m_s2(1, 2), -9.8, kExact);
  const double d = M_PI / 180.0;
  const Eigen::Quaterniond expected = Eigen::AngleAxisd(30 * d, Eigen::Vector3d::UnitZ()) *
                                      Eigen::AngleAxisd(-20 * d, Eigen::Vector3d::UnitY()) *
                                      Eigen::AngleAxisd(10 * d, Eigen::Vector3d::UnitX());
  ASSERT_EQ(t.global_from_sensor.size(), 3u);
  EXPECT_LT(t.global_from_sensor[1].angularDistance(expected), kExact);
}

TEST(XsensDot, QuaternionExportRateFromMicrosecondSampleTimeFine) {
  const std::string text = dot_preamble(false) +
                           "PacketCounter,SampleTimeFine,Quat_W,Quat_X,Quat_Y,Quat_Z,FreeAcc_X,FreeAcc_Y,FreeAcc_Z\n"
                           "65535,1000,0,0,0,1,0,0,0\n"
                           "0,17667,0.5,0.5,0.5,0.5,0,0,0\n"
                           "1,34333,1,0,0,0,0,0,0\n"
                           "2,51000,1,0,0,0,0,0,0\n";
  const ImuTable t = parse_xsens(text, "x.csv");
  EXPECT_EQ(t.rate_source, "SampleTimeFine");
  // 16,666.67 us median step of a 60 Hz DOT; 1/3 us rounding of the printed microseconds.
  constexpr double kMicrosecondRounding_Hz = 1e-3;
  EXPECT_NEAR(t.rate_hz, 60.0, kMicrosecondRounding_Hz);
  EXPECT_EQ(t.dropped_samples, 0);  // 65535 -> 0 is the counter's wrap
  ASSERT_EQ(t.global_from_sensor.size(), 4u);
  EXPECT_DOUBLE_EQ(t.global_from_sensor[0].z(), 1.0);
  EXPECT_DOUBLE_EQ(t.global_from_sensor[1].w(), 0.5);
  EXPECT_DOUBLE_EQ(t.global_from_sensor[1].x(), 0.5);
}

TEST(Xsens, UnitsInColumnNamesAndInAUnitRowAreConverted) {
  const ImuTable a = parse_xsens(old_header() +
                                     "PacketCounter\tAcc_X (g)\tAcc_Y (g)\tAcc_Z (g)\tGyr_X [deg/s]\tGyr_Y [deg/s]\t"
                                     "Gyr_Z [deg/s]\n1\t0\t0\t1\t180\t0\t-90\n",
                                 "x.txt");
  ASSERT_EQ(a.samples(), 1);
  ASSERT_EQ(a.acc_m_s2.rows(), 1);  // "Acc_X (g)" is Acc_X
  ASSERT_EQ(a.gyr_rad_s.rows(), 1);
  EXPECT_NEAR(a.acc_m_s2(0, 2), 9.80665, kExact);
  EXPECT_NEAR(a.gyr_rad_s(0, 0), M_PI, kExact);
  EXPECT_NEAR(a.gyr_rad_s(0, 2), -M_PI / 2, kExact);
  const ImuTable b = parse_xsens(old_header() +
                                     "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\tRoll\tPitch\tYaw\n"
                                     "\tm/s2\tm/s2\tm/s2\tdeg/s\tdeg/s\tdeg/s\tdeg\tdeg\tdeg\n"
                                     "1\t0\t0\t9.8\t57.29577951308232\t0\t0\t0\t0\t90\n",
                                 "x.txt");
  ASSERT_EQ(b.samples(), 1);
  ASSERT_EQ(b.global_from_sensor.size(), 1u);
  EXPECT_NEAR(b.acc_m_s2(0, 2), 9.8, kExact);
  EXPECT_NEAR(b.gyr_rad_s(0, 0), 1.0, kExact);
  EXPECT_NEAR(b.global_from_sensor[0].angularDistance(
                  Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()))),
              0.0, kExact);
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\n\tm/s2\tm/s2\tfurlong\n1\t0\t0\t1\n",
                                 "b.txt"),
                     "b.txt", 7, "column 'Acc_Z': unknown unit 'furlong'");
}

TEST(Xsens, WithoutPacketCounterASampleTimeFineJumpIsAGapNotAShift) {
  const std::string text = old_header() +
                           "SampleTimeFine\tAcc_X\tAcc_Y\tAcc_Z\n"
                           "4294967196\t1\t1\t1\n"
                           "0\t2\t2\t2\n"  // wrapped: +100 ticks
                           "200\t3\t3\t3\n"  // +200: one sample missing
                           "300\t4\t4\t4\n";
  const ImuTable t = parse_xsens(text, "x.txt");
  ASSERT_EQ(t.samples(), 5);
  EXPECT_EQ(t.dropped_samples, 1);
  EXPECT_TRUE(std::isnan(t.acc_m_s2(2, 0)));
  EXPECT_DOUBLE_EQ(t.acc_m_s2(3, 0), 3.0);
  EXPECT_NEAR(t.time_s[4], 0.04, kExact);
}

TEST(XsensDot, DeltaQuantitiesStandInForMissingGyrAndAcc) {
  // DOT's default mode exports dq/dv, not Gyr/Acc: omega = 2 log(dq) * rate, acc = dv * rate.
  const double half = 0.005;  // 0.01 rad about z in one 100 Hz period: 1 rad/s
  const std::string c = std::to_string(std::cos(half)), sn = std::to_string(std::sin(half));
  const std::string text = dot_preamble(false) +
                           "PacketCounter,SampleTimeFine,dq_W,dq_X,dq_Y,dq_Z,dv[1],dv[2],dv[3],Status\n"
                           "0,0,1,0,0,0,0,0,0,0\n"
                           "1,10000," + c + ",0,0," + sn + ",0,0,0.098,0\n"
                           "2,20000,-" + c + ",0,0,-" + sn + ",0.001,0,0.098,0\n";
  XsensOptions o;
  const ImuTable t = parse_xsens(text, "x.csv", o);
  EXPECT_NEAR(t.rate_hz, 100.0, kExact);  // 10,000 us steps
  ASSERT_EQ(t.gyr_rad_s.rows(), 3);
  ASSERT_EQ(t.acc_m_s2.rows(), 3);
  /// cos and sin printed by std::to_string with 6 decimals: 1e-6 / 0.005 relative on the rate.
  constexpr double kSixDecimals_rad_s = 1e-3;
  EXPECT_NEAR(t.gyr_rad_s(0, 2), 0.0, kExact);
  EXPECT_NEAR(t.gyr_rad_s(1, 2), 1.0, kSixDecimals_rad_s);
  EXPECT_NEAR(t.gyr_rad_s(2, 2), 1.0, kSixDecimals_rad_s);  // -dq is the same increment
  EXPECT_TRUE(std::isnan(t.acc_m_s2(0, 2)));                // dv of exactly 0: a placeholder
  EXPECT_NEAR(t.acc_m_s2(1, 2), 9.8, kExact * 100);
  EXPECT_NEAR(t.acc_m_s2(2, 0), 0.1, kExact * 100);
}

TEST(XsensDot, PacketCounterPast65535IsNotAnError) {
  const ImuTable t = parse_xsens(dot_preamble(true) + "PacketCounter,SampleTimeFine,Quat_W,Quat_X,Quat_Y,Quat_Z\n"
                                                      "65535,0,1,0,0,0\n65536,16667,1,0,0,0\n65538,50000,1,0,0,0\n",
                                 "x.csv");
  ASSERT_EQ(t.samples(), 4);
  EXPECT_EQ(t.dropped_samples, 1);
  EXPECT_TRUE(std::isnan(t.global_from_sensor[2].w()));
}

TEST(Xsens, UnitInParenthesesRightAfterTheName) {
  const ImuTable t = parse_xsens(old_header() + "PacketCounter\tAcc_X(g)\tAcc_Y(g)\tAcc_Z(g)\n1\t0\t0\t1\n", "x.txt");
  ASSERT_EQ(t.acc_m_s2.rows(), 1);
  EXPECT_NEAR(t.acc_m_s2(0, 2), 9.80665, kExact);
}

TEST(XsensDot, APreambleLineOfOnlyDelimitersIsBlank) {
  // A spreadsheet saves the blank line before the column header as ",,,,".
  std::string text = dot_preamble(true);
  text.replace(text.rfind("\n\n"), 2, "\n,,,,,,,,,,\n");
  const ImuTable t = parse_xsens(text + "PacketCounter,SampleTimeFine,Acc_X,Acc_Y,Acc_Z\n1,0,0,0,9.8\n", "x.csv");
  ASSERT_EQ(t.acc_m_s2.rows(), 1);
  EXPECT_DOUBLE_EQ(t.acc_m_s2(0, 2), 9.8);
}

TEST(Xsens, RowsWithoutTheTrailingEmptyUnreadColumns) {
  const ImuTable t = parse_xsens(old_header() + "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\tUTC_Year\tUTC_Valid\n"
                                                "1\t0\t0\t9.8\n2\t0\t0\t9.7\t\t\n",
                                 "x.txt");
  ASSERT_EQ(t.samples(), 2);
  EXPECT_DOUBLE_EQ(t.acc_m_s2(0, 2), 9.8);
  EXPECT_DOUBLE_EQ(t.acc_m_s2(1, 2), 9.7);
  EXPECT_EQ(t.warnings.size(), 1u);  // says so
  // A row that lacks a column the reader reads is still truncated.
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\tUTC_Year\n1\t0\t0\n", "b.txt"),
                     "b.txt", 7, "expected 5 tab-separated fields");
}

TEST(Xsens, AwindaManualNamesCounterOriIncVelInc) {
  // The MTw Awinda manual lists the export columns as Counter, OriInc_w..z and VelInc_X..Z.
  const double half = 0.005;  // 0.01 rad about x in one 100 Hz period: 1 rad/s
  const ImuTable t = parse_xsens(old_header() + "Counter\tOriInc_w\tOriInc_x\tOriInc_y\tOriInc_z\tVelInc_X\tVelInc_Y\t"
                                                "VelInc_Z\n65535\t" + std::to_string(std::cos(half)) + "\t" +
                                     std::to_string(std::sin(half)) + "\t0\t0\t0\t0\t0.0981\n1\t1\t0\t0\t0\t0\t0\t0.0981\n",
                                 "x.txt");
  ASSERT_EQ(t.samples(), 3);  // 65535, (0 dropped), 1
  EXPECT_EQ(t.dropped_samples, 1);
  ASSERT_EQ(t.gyr_rad_s.rows(), 3);
  /// cos and sin printed with 6 decimals: 1e-6 / 0.005 relative on the rate.
  constexpr double kSixDecimals_rad_s = 1e-3;
  EXPECT_NEAR(t.gyr_rad_s(0, 0), 1.0, kSixDecimals_rad_s);
  EXPECT_NEAR(t.acc_m_s2(2, 2), 9.81, 1e-9);
}

TEST(Xsens, TabExportWithDecimalCommas) {
  // A comma cannot separate fields in a tab-separated export: "9,81" is 9.81 (threw "expected a number" before).
  const ImuTable t = parse_xsens(old_header() + "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\n1\t0,5\t-0,25\t9,81\n", "x.txt");
  EXPECT_DOUBLE_EQ(t.acc_m_s2(0, 0), 0.5);
  EXPECT_DOUBLE_EQ(t.acc_m_s2(0, 1), -0.25);
  EXPECT_DOUBLE_EQ(t.acc_m_s2(0, 2), 9.81);
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\n1\t0,5,1\t0\t1\n", "b.txt"),
                     "b.txt", 7, "column 'Acc_X': expected a number");
}

TEST(XsensDot, ADotCsvIsDetectedAsXsens) {
  // redteam-imu: a .csv was the study format unless APDM, so a DOT file needed `format: xsens`.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "imualign-dot-detect";
  std::filesystem::create_directories(dir);
  for (const std::string& first : {std::string("sep=,"), std::string("PacketCounter,SampleTimeFine,Quat_W")}) {
    const std::filesystem::path file = dir / "dot.csv";
    std::ofstream(file) << first << "\n";
    EXPECT_EQ(detect_format(file, "dot.csv"), "xsens") << first;
  }
  std::ofstream(dir / "study.csv") << "time_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
  EXPECT_EQ(detect_format(dir / "study.csv", "study.csv"), "csv");
  std::filesystem::remove_all(dir);
}

TEST(Xsens, AUtf16ExportIsReadAsItsUtf8Text) {
  // Re-saved as "Unicode text" on Windows: refused before with "no column header line", its bytes read as Latin-1.
  const std::string utf8 = old_header() + "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\r\n7\t0.5\t-0.25\t9.81\r\n";
  const ImuTable t = parse_xsens(testing::to_utf16(utf8), "x.txt");
  ASSERT_EQ(t.samples(), 1);
  EXPECT_DOUBLE_EQ(t.acc_m_s2(0, 2), 9.81);
  EXPECT_EQ(t.first_sample_counter, 7);
  EXPECT_DOUBLE_EQ(t.rate_hz, 100.0);
  EXPECT_TRUE(t.warnings.empty());
}

TEST(Xsens, AnMtManagerExportSavedAsCsvOrInUtf16IsDetected) {
  // A .csv starting with the MT Manager "//" header was taken for the study CSV; a UTF-16 one for the study CSV too.
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "imualign-mt-detect";
  std::filesystem::create_directories(dir);
  const std::filesystem::path file = dir / "mt.csv";
  std::ofstream(file, std::ios::binary) << "// General information:\n//  MT Manager version: 2022.2.0\n";
  EXPECT_EQ(detect_format(file, "mt.csv"), "xsens");
  std::ofstream(file, std::ios::binary) << testing::to_utf16("PacketCounter,SampleTimeFine,Acc_X\r\n1,2,3\r\n");
  EXPECT_EQ(detect_format(file, "mt.csv"), "xsens");
  std::ofstream(file, std::ios::binary) << testing::to_utf16("Format=7,5718,,,Lumbar\r\nTime,Accelerometer\r\n");
  EXPECT_EQ(detect_format(file, "mt.csv"), "apdm");
  std::filesystem::remove_all(dir);
}

TEST(Xsens, PacketCounterNaNFromTheFirstRowIsAnAbsentColumn) {
  // MT Manager 2019+ writes NaN for outputs the device did not send (threw "expected a number, found NaN" before).
  const std::string head = "PacketCounter,SampleTimeFine,Acc_X,Acc_Y,Acc_Z\n";
  const ImuTable t =
      parse_xsens(old_header() + head + "NaN,0,0,0,9.8\nNaN,100,0,0,9.8\nNaN,200,0,0,9.8\nNaN,400,0,0,9.8\n", "x.txt");
  ASSERT_EQ(t.samples(), 5);  // the SampleTimeFine step of 200 ticks is a gap
  EXPECT_EQ(t.dropped_samples, 1);
  EXPECT_TRUE(std::isnan(t.acc_m_s2(3, 2)));
  EXPECT_DOUBLE_EQ(t.acc_m_s2(4, 2), 9.8);
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + head + "NaN,0,0,0,9.8\n17,100,0,0,9.8\n", "b.txt"), "b.txt", 8,
                     "column 'PacketCounter': '17' where the first data row (line 7) had none");
}

TEST(Xsens, ThreeRowsWithOneSampleTimeFineJump) {
  // Of the steps 100 and 200 the period is the shorter: the upper median took 200, no gap and 50 Hz.
  const ImuTable t = parse_xsens(old_header() + "SampleTimeFine,Acc_X,Acc_Y,Acc_Z\n0,0,0,9.8\n100,0,0,9.8\n300,0,0,9.8\n",
                                 "x.txt");
  EXPECT_EQ(t.samples(), 4);
  EXPECT_EQ(t.dropped_samples, 1);
  EXPECT_DOUBLE_EQ(t.rate_hz, 100.0);
}

TEST(Xsens, SampleTimeFineOfNoImuRateNeverOverridesTheHeader) {
  // DOT data converted to the MT layout keep DOT's microsecond SampleTimeFine (16667 per 60 Hz sample): read as
  // 10 kHz ticks that is 0.6 Hz, no IMU rate, so Update Rate stays.
  const ImuTable t = parse_xsens(old_header() + "PacketCounter\tSampleTimeFine\tAcc_X\tAcc_Y\tAcc_Z\n"
                                                "1\t3343444552\t0\t0\t1\n2\t3343461219\t0\t0\t1\n3\t3343477886\t0\t0\t1\n",
                                 "x.txt");
  EXPECT_DOUBLE_EQ(t.rate_hz, 100.0);
  EXPECT_EQ(t.rate_source, "header");
  bool warned = false;
  for (const auto& w : t.warnings) warned |= w.find("header kept") != std::string::npos;
  EXPECT_TRUE(warned);
}

TEST(XsensBad, PreambleWithoutColumnHeader) {
  std::string text;
  for (int i = 0; i < 60; ++i) text += "note: nothing here\n";
  EXPECT_INPUT_ERROR(parse_xsens(text, "b.csv"), "b.csv", 51, "no column header line");
  EXPECT_INPUT_ERROR(parse_xsens(dot_preamble(true), "b.csv"), "b.csv", 8, "no column header line");
}

// ---- broken inputs: each names the file and the line ----------------------------------------------------------

constexpr const char* kHead = "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\n";  // line 6 after old_header()

TEST(XsensBad, DuplicatedColumn) {
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + "PacketCounter\tAcc_X\tAcc_Y\tAcc_Z\tAcc_X\n", "b.txt"), "b.txt", 6,
                     "duplicated column name 'Acc_X'");
}
TEST(XsensBad, UpdateRateNotANumber) {
  EXPECT_INPUT_ERROR(parse_xsens(old_header("fastHz") + kHead, "b.txt"), "b.txt", 2, "Update Rate");
  EXPECT_INPUT_ERROR(parse_xsens(old_header("0Hz") + kHead, "b.txt"), "b.txt", 2, "positive rate");
}
TEST(XsensBad, InfiniteAcc) {
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + kHead + "1\t0\t0\t1\n2\tinf\t0\t1\n", "b.txt"), "b.txt", 8,
                     "column 'Acc_X': expected a finite number");
}
TEST(XsensBad, OutOfRangeNumber) {
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + kHead + "1\t0\t1e999\t1\n", "b.txt"), "b.txt", 7,
                     "column 'Acc_Y': number out of range");
}
TEST(XsensBad, NotANumber) {
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + kHead + "1\t0\t0\tabc\n", "b.txt"), "b.txt", 7,
                     "column 'Acc_Z': expected a number, found 'abc'");
}
TEST(XsensBad, TruncatedLastRow) {
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + kHead + "1\t0\t0\t1\n2\t0.1", "b.txt"), "b.txt", 8,
                     "expected 4 tab-separated fields");
}
TEST(XsensBad, TooManyFields) {
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + kHead + "1\t0\t0\t1\t5\n", "b.txt"), "b.txt", 7, "expected 4 fields");
}
TEST(XsensBad, PacketCounterNotAnInteger) {
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + kHead + "1.5\t0\t0\t1\n", "b.txt"), "b.txt", 7, "PacketCounter");
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + kHead + "70000\t0\t0\t1\n", "b.txt"), "b.txt", 7, "0..65535");
  // A counter missing after rows that had one (a PacketCounter empty from the first row on is an absent column).
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + kHead + "1\t0\t0\t1\nNaN\t0\t0\t1\n", "b.txt"), "b.txt", 8,
                     "PacketCounter");
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + kHead + "1\t0\t0\t1\n\t0\t0\t1\n", "b.txt"), "b.txt", 8,
                     "empty field");
}
TEST(XsensBad, PacketCounterGoesBack) {
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + kHead + "100\t0\t0\t1\n99\t0\t0\t1\n", "b.txt"), "b.txt", 8,
                     "goes back from 100 to 99");
}
TEST(XsensBad, ImplausiblePacketJump) {
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + kHead + "1\t0\t0\t1\n30000\t0\t0\t1\n60000\t0\t0\t1\n", "b.txt"),
                     "b.txt", 9, "more packets missing");
}
TEST(XsensBad, IncompleteColumnGroup) {
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + "PacketCounter\tGyr_X\tGyr_Y\n", "b.txt"), "b.txt", 6, "Gyr_X/Y/Z");
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + "PacketCounter\tMat[1][1]\tMat[2][2]\n", "b.txt"), "b.txt", 6, "Mat");
}
TEST(XsensBad, MatNotARotation) {
  std::string head = "PacketCounter", row = "1";
  for (int j = 1; j <= 3; ++j)
    for (int i = 1; i <= 3; ++i) {
      head += "\tMat[" + std::to_string(i) + "][" + std::to_string(j) + "]";
      row += "\t2";
    }
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + head + "\n" + row + "\n", "b.txt"), "b.txt", 7, "not a rotation");
}
TEST(XsensBad, NotUtf8IsReadAsLatin1AndABadByteInANumberIsStillAnError) {
  // A Windows export in its code page: "Filter Profile: genou (46.1)" with a Latin-1 e-acute in a comment is read,
  // with a warning; the same byte where a number belongs is an error naming the line.
  const ImuTable t = parse_xsens(std::string("// Start Time: Unknown\n// Update Rate: 100.0Hz\n// Filter Profile: g\xE9nou "
                                             "(46.1)\n// Option Flags: none\n// Firmware Version: 4.0.2\n") +
                                     kHead + "1\t0\t0\t9.8\n2\t0\t0\t9.8\n",
                                 "b.txt");
  EXPECT_EQ(t.samples(), 2);
  EXPECT_NE(std::find(t.warnings.begin(), t.warnings.end(), std::string(text::kNotUtf8Warning)), t.warnings.end());
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + kHead + "1\t0\t0\t\xFF\n", "b.txt"), "b.txt", 7, "expected a number");
}
TEST(XsensBad, OnlyHeaderCommentsOrEmpty) {
  EXPECT_INPUT_ERROR(parse_xsens(old_header(), "b.txt"), "b.txt", 5, "no column header line");
  EXPECT_INPUT_ERROR(parse_xsens("", "b.txt"), "b.txt", 1, "no column header line");
}
TEST(XsensBad, DataWithoutColumnHeader) {
  EXPECT_INPUT_ERROR(parse_xsens(old_header() + "00472\t9.8\t0.1\t0.2\n", "b.txt"), "b.txt", 6, "found numbers");
}
TEST(XsensBad, SampleTimeFineNegative) {
  EXPECT_INPUT_ERROR(parse_xsens("PacketCounter\tSampleTimeFine\n1\t-5\n", "b.txt"), "b.txt", 2, "SampleTimeFine");
}
TEST(XsensBad, ControlBytesAreEscaped) {
  try {
    parse_xsens(old_header() + kHead + "1\t0\t0\t\x1b[31m\n", "b.txt");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).find('\x1b'), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("\\x1B"), std::string::npos);
  }
}
TEST(XsensBad, MissingFile) {
  EXPECT_THROW(read_xsens("/nonexistent/x_00B4227C.txt"), InputError);
}

// ---- real files (../shared/real-data/xsens), numbers from its README -----------------------------------------

std::string info(const ImuTable& t, const std::string& key) {
  for (const auto& [k, v] : t.info)
    if (k == key) return v;
  return "";
}

/// Mean over the first `n` samples of R(q) * acc: the gravity reaction in the Xsens global frame (z up).
Eigen::Vector3d mean_global_acc(const ImuTable& t, long n) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (long k = 0; k < n; ++k) sum += t.global_from_sensor[static_cast<std::size_t>(k)] * t.acc_m_s2.row(k).transpose();
  return sum / static_cast<double>(n);
}

void expect_rest(const ImuTable& t, long n) {
  const Eigen::Vector3d g = mean_global_acc(t, n);
  EXPECT_NEAR(g.x(), 0.0, kRestGravityTolerance_m_s2);
  EXPECT_NEAR(g.y(), 0.0, kRestGravityTolerance_m_s2);
  EXPECT_NEAR(g.z(), 9.81, kRestGravityTolerance_m_s2);
  for (long k = 0; k < n; ++k) EXPECT_NEAR(t.acc_m_s2.row(k).norm(), 9.81, kRestNormTolerance_m_s2 + 0.3);
}

TEST(XsensReal, OpenSenseWalkThighAndShank) {
  IMUALIGN_REAL_DATA_OR_SKIP(thigh, "xsens/opensim-opensense-walk/MT_012005D6_009-001_00B4227C.txt");
  EXPECT_EQ(std::filesystem::file_size(thigh), 325352u);  // the README's size: the expected file
  IMUALIGN_REAL_DATA_OR_SKIP(shank, "xsens/opensim-opensense-walk/MT_012005D6_009-001_00B4227D.txt");
  EXPECT_EQ(std::filesystem::file_size(shank), 335336u);  // the README's size: the expected file
  const ImuTable a = read_xsens(thigh), b = read_xsens(shank);
  EXPECT_EQ(a.sensor, "00B4227C");
  EXPECT_EQ(b.sensor, "00B4227D");
  EXPECT_EQ(a.samples(), 2474);
  EXPECT_EQ(b.samples(), 2505);
  EXPECT_EQ(info(a, "first packet"), "472");
  EXPECT_EQ(info(a, "last packet"), "2945");
  EXPECT_EQ(info(b, "last packet"), "2976");
  EXPECT_EQ(info(a, "header"), "MT Manager (old)");
  EXPECT_EQ(info(a, "delimiter"), "tab");
  EXPECT_EQ(info(a, "orientation"), "Mat[i][j]");
  for (const ImuTable* t : {&a, &b}) {
    EXPECT_DOUBLE_EQ(t->rate_hz, 100.0);
    EXPECT_EQ(t->rate_source, "header");
    EXPECT_EQ(t->dropped_samples, 0);
    EXPECT_EQ(t->gyr_rad_s.rows(), 0);  // no gyroscope in these exports
    EXPECT_EQ(t->acc_m_s2.rows(), t->samples());
    EXPECT_EQ(t->global_from_sensor.size(), static_cast<std::size_t>(t->samples()));
    expect_rest(*t, 300);  // about 5 s standing still
  }
  EXPECT_NEAR(a.time_s[a.samples() - 1], 24.73, kExact);
}

TEST(XsensReal, Mt46FourLineHeaderQuaternions) {
  IMUALIGN_REAL_DATA_OR_SKIP(path, "xsens/opensim-tests/MT46_01-000_00B42D4D.txt");
  EXPECT_EQ(std::filesystem::file_size(path), 751u);  // the README's size: the expected file
  const ImuTable t = read_xsens(path);
  EXPECT_EQ(t.sensor, "00B42D4D");
  EXPECT_EQ(t.samples(), 5);
  EXPECT_DOUBLE_EQ(t.rate_hz, 100.0);
  EXPECT_EQ(info(t, "firmware"), "4.4.0");
  EXPECT_EQ(info(t, "orientation"), "Quat_q0..q3");
  EXPECT_EQ(t.gyr_rad_s.rows(), 5);
  expect_rest(t, 5);
}

TEST(XsensReal, Mt2022CommaMatNoUpdateRate) {
  IMUALIGN_REAL_DATA_OR_SKIP(path, "xsens/opensim-tests/MT2022_ACC_GYRO_ROT_MAT_COMMA_00B42D4B.txt");
  EXPECT_EQ(std::filesystem::file_size(path), 1498u);  // the README's size: the expected file
  const ImuTable no_rate = read_xsens(path);
  EXPECT_EQ(no_rate.rate_hz, 0.0);  // no Update Rate line and SampleTimeFine is NaN: the caller decides
  XsensOptions options;
  options.fallback_rate_hz = 100.0;
  const ImuTable t = read_xsens(path, options);
  EXPECT_EQ(t.rate_source, "option");
  EXPECT_EQ(t.sensor, "00B42D4B");
  EXPECT_EQ(t.samples(), 5);
  EXPECT_EQ(info(t, "header"), "MT Manager 2019+");
  EXPECT_EQ(info(t, "delimiter"), "comma");
  EXPECT_EQ(info(t, "coordinate system"), "ENU");
  EXPECT_EQ(info(t, "first packet"), "51400");
  EXPECT_EQ(t.gyr_rad_s.rows(), 5);
  expect_rest(t, 5);
}

TEST(XsensReal, Mt031MovingSensorWithMag) {
  IMUALIGN_REAL_DATA_OR_SKIP(path, "xsens/opensim-tests/MT_012005D6_031-000_00B421AF.txt");
  EXPECT_EQ(std::filesystem::file_size(path), 634283u);  // the README's size: the expected file
  const ImuTable t = read_xsens(path);
  EXPECT_EQ(t.samples(), 3369);
  EXPECT_EQ(info(t, "first packet"), "3583");
  EXPECT_EQ(info(t, "last packet"), "6951");
  EXPECT_EQ(t.dropped_samples, 0);
  EXPECT_EQ(t.mag.rows(), 3369);
  EXPECT_EQ(t.gyr_rad_s.rows(), 3369);
  const double max_rate = t.gyr_rad_s.rowwise().norm().maxCoeff();
  EXPECT_GT(max_rate, 1.0);
  EXPECT_LT(max_rate, 2.5);
  // Moving sensor: over the whole trial linear accelerations average out and R(q) acc -> gravity.
  const Eigen::Vector3d g = mean_global_acc(t, t.samples());
  EXPECT_NEAR(g.z(), 9.81, 2 * kRestGravityTolerance_m_s2);
}

TEST(XsensReal, GaitToolboxCommaQuaternionsNegativeQ0) {
  IMUALIGN_REAL_DATA_OR_SKIP(thigh, "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C3C.txt");
  EXPECT_EQ(std::filesystem::file_size(thigh), 326700u);  // the README's size: the expected file
  IMUALIGN_REAL_DATA_OR_SKIP(shank, "xsens/gaittoolbox-neura-sparse/S02-Trial-Walk-1-000_00B40C35.txt");
  EXPECT_EQ(std::filesystem::file_size(shank), 327620u);  // the README's size: the expected file
  const ImuTable a = read_xsens(thigh), b = read_xsens(shank);
  EXPECT_EQ(a.sensor, "00B40C3C");
  EXPECT_EQ(b.sensor, "00B40C35");
  for (const ImuTable* t : {&a, &b}) {
    EXPECT_EQ(t->samples(), 2503);
    EXPECT_EQ(info(*t, "first packet"), "27626");
    EXPECT_EQ(info(*t, "last packet"), "30128");
    EXPECT_EQ(info(*t, "delimiter"), "comma");
    EXPECT_EQ(t->mag.rows(), 2503);
    for (const auto& q : t->global_from_sensor) EXPECT_LT(q.w(), 0.0);  // the sign is kept as exported
    expect_rest(*t, 20);
  }
  // The README gives the largest single-axis rate.
  EXPECT_NEAR(a.gyr_rad_s.cwiseAbs().maxCoeff(), 5.9, 0.1);
  EXPECT_NEAR(b.gyr_rad_s.cwiseAbs().maxCoeff(), 8.4, 0.1);
}

}  // namespace
}  // namespace imualign
