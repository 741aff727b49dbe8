#include "imualign/formats/trc.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "input_error_matchers.h"
#include "support/real_data.h"

namespace imualign {
namespace {

/// Synthetic coordinates are short decimals; only the unit conversion's binary rounding separates them.
constexpr double kExact = 1e-12;

std::string header(const std::string& units = "mm", const std::string& frames = "3", const std::string& rate = "100.0",
                   const std::string& markers = "2") {
  return "PathFileType\t4\t(X/Y/Z)\tC:\\lab\\t.trc\n"
         "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n" +
         rate + "\t" + rate + "\t" + frames + "\t" + markers + "\t" + units + "\t" + rate + "\t1\t" + frames +
         "\n"
         "Frame#\tTime\tR.Knee\t\t\tL.Knee\t\t\t\n"
         "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\t\n"
         "\n";
}

TEST(Trc, ReadsMarkersInMetresWithTrailingTabs) {
  const MarkerTable t = parse_trc(header() +
                                      "1\t0.00\t1\t2\t3\t4\t5\t6\t\n"
                                      "2\t0.01\t1.5\t2\t3\t4\t5\t6\t\n"
                                      "3\t0.02\t1\t2\t3\t4\t5\t6\n",
                                  "a.trc");
  EXPECT_EQ(t.format, "trc");
  ASSERT_EQ(t.frames(), 3);
  EXPECT_EQ(t.labels, (std::vector<std::string>{"R.Knee", "L.Knee"}));
  EXPECT_EQ(t.units, "mm");
  EXPECT_DOUBLE_EQ(t.rate_hz, 100.0);
  EXPECT_NEAR(t.positions_m[0](1, 0), 1.5e-3, kExact);
  EXPECT_NEAR(t.positions_m[1](2, 2), 6e-3, kExact);
  EXPECT_NEAR(t.time_s[2], 0.02, kExact);
  EXPECT_EQ(t.first_frame, 1);
  EXPECT_TRUE(t.warnings.empty());
}

TEST(Trc, UnitsCentimetresAndMetres) {
  const std::string rows = "1\t0\t1\t2\t3\t4\t5\t6\n2\t0.01\t1\t2\t3\t4\t5\t6\n3\t0.02\t1\t2\t3\t4\t5\t6\n";
  EXPECT_NEAR(parse_trc(header("cm") + rows, "a.trc").positions_m[0](0, 2), 0.03, kExact);
  EXPECT_NEAR(parse_trc(header("m") + rows, "a.trc").positions_m[0](0, 2), 3.0, kExact);
}

TEST(Trc, GapsFromBlanksNaNAndShortRows) {
  const MarkerTable t = parse_trc(header() +
                                      "1\t0\t\t\t\t4\t5\t6\n"  // marker 1 blank
                                      "2\t0.01\t1\tNaN\t3\n"   // marker 1 NaN, marker 2 missing (short row)
                                      "3\t0.02\t1\t2\t3\t4\t5\t6\n",
                                  "a.trc");
  EXPECT_TRUE(std::isnan(t.positions_m[0](0, 0)));
  EXPECT_TRUE(std::isnan(t.positions_m[0](1, 2)));
  EXPECT_TRUE(std::isnan(t.positions_m[1](1, 0)));
  EXPECT_NEAR(t.positions_m[1](0, 0), 4e-3, kExact);
  EXPECT_EQ(t.gap_frames, (std::vector<long>{2, 1}));
}

TEST(Trc, ExactlyZeroSamplesAreGapsCountedInAWarning) {
  // Marker 1 written as 0, 0, 0 (an exporter's missing marker) in frames 1 and 3; one zero coordinate is a position.
  const MarkerTable t = parse_trc(header() +
                                      "1\t0\t0.000\t0.000\t0.000\t4\t5\t6\n"
                                      "2\t0.01\t1\t0\t3\t0\t0\t6\n"
                                      "3\t0.02\t-0\t0\t0\t4\t5\t6\n",
                                  "a.trc");
  EXPECT_TRUE(std::isnan(t.positions_m[0](0, 0)));
  EXPECT_TRUE(std::isnan(t.positions_m[0](2, 1)));
  EXPECT_NEAR(t.positions_m[0](1, 0), 1e-3, kExact);
  EXPECT_EQ(t.positions_m[0](1, 1), 0.0);
  EXPECT_NEAR(t.positions_m[1](1, 2), 6e-3, kExact);
  EXPECT_EQ(t.gap_frames, (std::vector<long>{2, 0}));
  ASSERT_EQ(t.warnings.size(), 1u);
  EXPECT_EQ(t.warnings[0], "2 samples at exactly (0, 0, 0) are read as gaps (how some exporters write a missing "
                           "marker); the first on line 7");
}

TEST(Trc, SpacesInHeaderAndPaddedValuesCrLf) {
  std::string text =
      "PathFileType  4\t(X/Y/Z) C:\\run\\x.trc\r\n"
      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\r\n"
      "  200.0\t  200.0\t      2\t     1\tmm\r\n"
      "Frame#\tTime\tA\t\t\t\r\n"
      "\t\tX1\tY1\tZ1\r\n"
      "\r\n"
      "1\t0.000\t1\t2\t3\r\n"
      "2\t0.005\t1\t2\t3\r\n";
  const MarkerTable t = parse_trc(text, "a.trc");
  EXPECT_EQ(t.frames(), 2);
  EXPECT_DOUBLE_EQ(t.rate_hz, 200.0);
}

TEST(Trc, NamesInConsecutiveColumns) {
  const MarkerTable t = parse_trc(
      "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
      "100\t100\t1\t2\tmm\nFrame#\tTime\tA\tB\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n1\t0\t1\t2\t3\t4\t5\t6\n",
      "a.trc");
  EXPECT_EQ(t.labels, (std::vector<std::string>{"A", "B"}));
  EXPECT_NEAR(t.positions_m[1](0, 0), 4e-3, kExact);
}

TEST(Trc, FirstFrameFromFrameNumberTimeFromTimeColumn) {
  const MarkerTable t = parse_trc(header("mm", "3") +
                                      "101\t0.00\t1\t2\t3\t4\t5\t6\n102\t0.01\t1\t2\t3\t4\t5\t6\n"
                                      "103\t0.02\t1\t2\t3\t4\t5\t6\n",
                                  "a.trc");
  EXPECT_EQ(t.first_frame, 101);
  EXPECT_DOUBLE_EQ(t.time_s[0], 0.0);
}

TEST(Trc, HeaderCountMismatchesDataWinWithWarnings) {
  const MarkerTable t =
      parse_trc(header("mm", "5", "50.0", "3") + "1\t0.00\t1\t2\t3\t4\t5\t6\n2\t0.01\t1\t2\t3\t4\t5\t6\n", "a.trc");
  EXPECT_EQ(t.frames(), 2);
  EXPECT_EQ(t.labels.size(), 2u);
  EXPECT_NEAR(t.rate_hz, 100.0, 1e-9);  // from the Time column
  EXPECT_EQ(t.warnings.size(), 3u);     // NumMarkers, NumFrames, DataRate
}

// ---- broken inputs -------------------------------------------------------------------------------------------

const std::string kRow = "1\t0\t1\t2\t3\t4\t5\t6\n";

TEST(TrcBad, NotATrcFile) {
  EXPECT_INPUT_ERROR(parse_trc("Frame#\tTime\n", "b.trc"), "b.trc", 1, "not a TRC file");
  EXPECT_INPUT_ERROR(parse_trc("", "b.trc"), "b.trc", 1, "file ends before the PathFileType line");
}
TEST(TrcBad, TruncatedHeader) {
  EXPECT_INPUT_ERROR(parse_trc("PathFileType\t4\t(X/Y/Z)\tx\nDataRate\tNumFrames\n", "b.trc"), "b.trc", 3,
                     "file ends before the header value line");
  const std::string h = header();
  EXPECT_INPUT_ERROR(parse_trc(h.substr(0, h.find("\t\tX1")), "b.trc"), "b.trc", 5, "X1/Y1/Z1");
}
TEST(TrcBad, FileEndsInsideARow) {
  EXPECT_INPUT_ERROR(parse_trc(header() + kRow + "2\t0.01\t1\t2", "b.trc"), "b.trc", 8, "file ends inside a data row");
  // the same short row with a line break is a row with missing trailing markers
  EXPECT_EQ(parse_trc(header() + kRow + "2\t0.01\t1\t2\n", "b.trc").frames(), 2);
}
TEST(TrcBad, NoDataRows) {
  EXPECT_INPUT_ERROR(parse_trc(header(), "b.trc"), "b.trc", 7, "no data rows");
}
TEST(TrcBad, UnknownUnit) {
  EXPECT_INPUT_ERROR(parse_trc(header("inch") + kRow, "b.trc"), "b.trc", 3, "unknown length unit 'inch'");
}
TEST(TrcBad, MissingKey) {
  EXPECT_INPUT_ERROR(parse_trc("PathFileType\t4\nDataRate\tNumFrames\tNumMarkers\n100\t1\t1\n", "b.trc"), "b.trc", 2,
                     "header key 'Units' missing");
}
TEST(TrcBad, FewerValuesThanKeys) {
  EXPECT_INPUT_ERROR(parse_trc("PathFileType\t4\nDataRate\tNumFrames\tNumMarkers\tUnits\n100\t1\t1\n", "b.trc"),
                     "b.trc", 3, "3 header values for 4 keys");
}
TEST(TrcBad, BadDataRate) {
  EXPECT_INPUT_ERROR(parse_trc(header("mm", "3", "-5") + kRow, "b.trc"), "b.trc", 3, "DataRate");
  EXPECT_INPUT_ERROR(parse_trc(header("mm", "3", "inf") + kRow, "b.trc"), "b.trc", 3, "finite");
  EXPECT_INPUT_ERROR(parse_trc(header("mm", "2.5") + kRow, "b.trc"), "b.trc", 3, "NumFrames");
}
TEST(TrcBad, DuplicatedMarker) {
  std::string h = header();
  h.replace(h.find("L.Knee"), 6, "R.Knee");
  EXPECT_INPUT_ERROR(parse_trc(h + kRow, "b.trc"), "b.trc", 4, "duplicated marker name 'R.Knee'");
}
TEST(TrcBad, NameOutOfPlace) {
  std::string h = header();
  h.replace(h.find("R.Knee\t\t\t"), 9, "R.Knee\tX\t\t");
  EXPECT_INPUT_ERROR(parse_trc(h + kRow, "b.trc"), "b.trc", 4, "every third column");
}
TEST(TrcBad, NoFrameTimeColumns) {
  std::string h = header();
  h.replace(h.find("Frame#"), 6, "Frame");
  EXPECT_INPUT_ERROR(parse_trc(h + kRow, "b.trc"), "b.trc", 4, "Frame#");
}
TEST(TrcBad, InfiniteCoordinate) {
  EXPECT_INPUT_ERROR(parse_trc(header() + kRow + "2\t0.01\t1\t2\t3\t4\t-inf\t6\n", "b.trc"), "b.trc", 8,
                     "column 'L.Knee': expected a finite number");
}
TEST(TrcBad, TimeMissingOrNaN) {
  EXPECT_INPUT_ERROR(parse_trc(header() + kRow + "2\n", "b.trc"), "b.trc", 8, "without Time");
  EXPECT_INPUT_ERROR(parse_trc(header() + kRow + "2\tNaN\t1\t2\t3\n", "b.trc"), "b.trc", 8, "column 'Time'");
  EXPECT_INPUT_ERROR(parse_trc(header() + "x\t0\t1\t2\t3\n", "b.trc"), "b.trc", 7, "column 'Frame#'");
  EXPECT_INPUT_ERROR(parse_trc(header() + "1.5\t0\t1\t2\t3\n", "b.trc"), "b.trc", 7, "whole number");
}
TEST(TrcBad, MoreCoordinatesThanMarkers) {
  EXPECT_INPUT_ERROR(parse_trc(header() + "1\t0\t1\t2\t3\t4\t5\t6\t7\n", "b.trc"), "b.trc", 7,
                     "7 coordinate fields for 2 markers (2 named on line 4, NumMarkers 2)");
}
TEST(TrcBad, GarbageCoordinateAndALatin1ByteInANumber) {
  // One comma is a decimal comma (DecimalCommasInATabSeparatedFile); two are no number.
  EXPECT_INPUT_ERROR(parse_trc(header() + "1\t0\t1\t2\t3\t4\t5,5,5\t6\n", "b.trc"), "b.trc", 7, "'5,5,5'");
  // Not UTF-8: read as Latin-1, where "6\xC3" is "6" and A-tilde, not a number.
  EXPECT_INPUT_ERROR(parse_trc(header() + "1\t0\t1\t2\t3\t4\t5\t6\xC3\n", "b.trc"), "b.trc", 7, "expected a number");
}

TEST(Trc, MarkerNamesInLatin1AreReadAsUtf8WithAWarning) {
  // Windows exports write names in their code page: "Kn\xF6chel" is Knöchel.
  const MarkerTable t = parse_trc("PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
                                  "100\t100\t1\t2\tmm\nFrame#\tTime\tKn\xF6" "chel\t\t\tH\xFC" "fte\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n"
                                  "1\t0\t1\t2\t3\t4\t5\t6\n",
                                  "a.trc");
  EXPECT_EQ(t.labels, (std::vector<std::string>{"Kn\xC3\xB6" "chel", "H\xC3\xBC" "fte"}));
  bool warned = false;
  for (const auto& w : t.warnings) warned = warned || w.find("not UTF-8") != std::string::npos;
  EXPECT_TRUE(warned);
}
TEST(TrcBad, TooManyEmptyCellsForTheFileSize) {
  std::string names = "Frame#\tTime";
  for (int m = 0; m < 3000; ++m) names += "\tM" + std::to_string(m) + "\t\t";
  std::string text = "PathFileType\t4\nDataRate\tNumFrames\tNumMarkers\tUnits\n100\t1\t3000\tmm\n" + names + "\nX1\n";
  for (int k = 0; k < 2000; ++k) text += std::to_string(k + 1) + "\t0\n";
  EXPECT_THROW(parse_trc(text, "b.trc"), InputError);
}

// ---- adversarial cases --------------------------------------------------------------------------------------

/// A rate computed as (frames - 1) / (t_last - t_first) from short decimals: only binary rounding of the times.
constexpr double kRateRel = 1e-12;

bool has_warning(const MarkerTable& t, const std::string& fragment) {
  for (const auto& w : t.warnings)
    if (w.find(fragment) != std::string::npos) return true;
  return false;
}

TEST(Trc, DroppedFramesAreGapRowsAndDoNotChangeTheRate) {
  // Frame 4 was not exported: five rows over frames 1..6 at 100 Hz. (rows - 1) / span would say 80 Hz, and without a
  // row for frame 4 every later row would pair with the wrong IMU sample.
  const MarkerTable t = parse_trc(header("mm", "6") +
                                      "1\t0.00\t1\t2\t3\t4\t5\t6\n"
                                      "2\t0.01\t1\t2\t3\t4\t5\t6\n"
                                      "3\t0.02\t1\t2\t3\t4\t5\t6\n"
                                      "5\t0.04\t1\t2\t3\t4\t5\t6\n"
                                      "6\t0.05\t1\t2\t3\t4\t5\t6\n",
                                  "a.trc");
  EXPECT_DOUBLE_EQ(t.rate_hz, 100.0);
  ASSERT_EQ(t.frames(), 6);
  EXPECT_NEAR(t.time_s[3], 0.03, kExact);  // the missing frame, halfway between its neighbours
  EXPECT_NEAR(t.time_s[4], 0.04, kExact);
  for (std::size_t m = 0; m < 2; ++m) {
    EXPECT_TRUE(t.positions_m[m].row(3).array().isNaN().all()) << "marker " << m;
    EXPECT_EQ(t.gap_frames[m], 1);
    EXPECT_DOUBLE_EQ(t.positions_m[m](4, 0), 0.001 * (1 + 3 * static_cast<double>(m)));
  }
  EXPECT_TRUE(has_warning(t, "1 frames missing from Frame# (not exported) inserted as gaps"));
  EXPECT_FALSE(has_warning(t, "header says NumFrames"));  // 6, as the header says, of which 5 are rows
  EXPECT_FALSE(has_warning(t, "not consecutive"));
}

TEST(Trc, AFrameNumberThatJumpsPastWhatTheFileCouldHoldIsRefused) {
  EXPECT_THROW(parse_trc(header() + "1\t0.00\t1\t2\t3\t4\t5\t6\n2000000000\t0.01\t1\t2\t3\t4\t5\t6\n", "a.trc"),
               InputError);
}

TEST(Trc, RepeatedOrDecreasingFrameNumbersAreWarnedOfAndInsertNothing) {
  const MarkerTable t = parse_trc(header() +
                                      "1\t0.00\t1\t2\t3\t4\t5\t6\n"
                                      "2\t0.01\t1\t2\t3\t4\t5\t6\n"
                                      "2\t0.02\t1\t2\t3\t4\t5\t6\n",
                                  "a.trc");
  EXPECT_EQ(t.frames(), 3);
  EXPECT_TRUE(has_warning(t, "not consecutive"));
}

TEST(Trc, ImplausibleCoordinateIsAGapWithAWarning) {
  const MarkerTable t = parse_trc(header() +
                                      "1\t0.00\t1\t2\t3\t4\t5\t6\n"
                                      "2\t0.01\t1e12\t2\t3\t4\t5\t6\n"  // 10^12 mm = 10^6 km
                                      "3\t0.02\t1\t2\t3\t4\t5\t-3e300\n",
                                  "a.trc");
  EXPECT_TRUE(std::isnan(t.positions_m[0](1, 0)));
  EXPECT_TRUE(std::isnan(t.positions_m[1](2, 2)));
  EXPECT_EQ(t.gap_frames, (std::vector<long>{1, 1}));
  EXPECT_NEAR(t.positions_m[1](1, 0), 4e-3, kExact);
  EXPECT_TRUE(has_warning(t, "implausible"));
  EXPECT_TRUE(has_warning(t, "line 8"));
  EXPECT_EQ(t.implausible_frames, (std::vector<long>{1, 1}));  // for the study's limits.on_implausible
  EXPECT_EQ(t.first_implausible, "line 8");
}

TEST(Trc, Utf8BomCrLfAndLastLineWithoutNewline) {
  const MarkerTable t = parse_trc("\xEF\xBB\xBF" +
                                      std::string("PathFileType\t4\t(X/Y/Z)\tx.trc\r\n"
                                                  "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\r\n"
                                                  "50\t50\t2\t1\tm\r\n"
                                                  "Frame#\tTime\tR Knee.lat\t\t\t\r\n"
                                                  "\t\tX1\tY1\tZ1\r\n"
                                                  "7\t1.5\t0.1\t0.2\t0.3\r\n"
                                                  "8\t1.52\t0.1\t0.2\t0.4"),
                                  "a.trc");
  ASSERT_EQ(t.frames(), 2);
  EXPECT_EQ(t.labels, (std::vector<std::string>{"R Knee.lat"}));
  EXPECT_EQ(t.first_frame, 7);
  EXPECT_NEAR(t.time_s[0], 1.5, kExact);
  EXPECT_NEAR(t.positions_m[0](1, 2), 0.4, kExact);
  EXPECT_DOUBLE_EQ(t.rate_hz, 50.0);
}

TEST(Trc, WhitespaceSeparatedFile) {
  const MarkerTable t = parse_trc(
      "PathFileType 4 (X/Y/Z) x.trc\n"
      "DataRate CameraRate NumFrames NumMarkers Units OrigDataRate OrigDataStartFrame OrigNumFrames\n"
      "120 120 2 2 cm 120 1 2\n"
      "Frame# Time LKNE RKNE\n"
      "X1 Y1 Z1 X2 Y2 Z2\n"
      "1 0.0 1 2 3 4 5 6\n"
      "2 0.008333 1 2 3 nan nan nan\n",
      "a.trc");
  ASSERT_EQ(t.frames(), 2);
  EXPECT_EQ(t.labels, (std::vector<std::string>{"LKNE", "RKNE"}));
  EXPECT_NEAR(t.positions_m[1](0, 2), 0.06, kExact);
  EXPECT_EQ(t.gap_frames, (std::vector<long>{0, 1}));
}

TEST(Trc, AMarkerNameWithABlankInAFileWithoutTabsIsRefused) {
  // "R Knee" split at its blank gave three names for two markers: "R" took R Knee's coordinates, "Knee" LKNE's,
  // and LKNE became an empty marker, with only a NumMarkers warning.
  const std::string tail =
      "X1 Y1 Z1 X2 Y2 Z2\n"
      "1 0.0 1 2 3 4 5 6\n";
  const std::string head =
      "PathFileType 4 (X/Y/Z) x.trc\n"
      "DataRate CameraRate NumFrames NumMarkers Units\n"
      "120 120 1 2 mm\n";
  EXPECT_INPUT_ERROR(parse_trc(head + "Frame# Time R Knee LKNE\n" + tail, "a.trc"), "a.trc", 4,
                     "3 marker names on this line but line 5 numbers coordinates for 2 markers");
  // With tabs the same name is one name.
  const MarkerTable t = parse_trc(
      "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n120\t120\t1\t2\tmm\n"
      "Frame#\tTime\tR Knee\t\t\tLKNE\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n1\t0.0\t1\t2\t3\t4\t5\t6\n",
      "a.trc");
  EXPECT_EQ(t.labels, (std::vector<std::string>{"R Knee", "LKNE"}));
  EXPECT_NEAR(t.positions_m[1](0, 0), 0.004, kExact);
}

TEST(Trc, CommaSeparatedFile) {
  // Saved from a spreadsheet: every line comma-separated, empty cells as ",,". Refused before as "not a TRC file".
  const MarkerTable t = parse_trc(
      "PathFileType,4,(X/Y/Z),x.trc\r\n"
      "DataRate,CameraRate,NumFrames,NumMarkers,Units\r\n"
      "100,100,2,2,mm\r\n"
      "Frame#,Time,LKNE,,,RKNE,,\r\n"
      ",,X1,Y1,Z1,X2,Y2,Z2\r\n"
      ",,,,,,,\r\n"
      "1,0.00,1,2,3,4,5,6\r\n"
      "2,0.01,1,2,3,,,\r\n",
      "a.trc");
  ASSERT_EQ(t.frames(), 2);
  EXPECT_EQ(t.labels, (std::vector<std::string>{"LKNE", "RKNE"}));
  EXPECT_NEAR(t.positions_m[1](0, 2), 0.006, kExact);
  EXPECT_NEAR(t.time_s[1], 0.01, kExact);
  EXPECT_EQ(t.gap_frames, (std::vector<long>{0, 1}));
  EXPECT_TRUE(t.warnings.empty());
}

TEST(Trc, DecimalCommasInATabSeparatedFile) {
  // Re-saved by a spreadsheet in a comma-decimal locale; refused before ("expected a number, found '12,5'").
  const MarkerTable t = parse_trc(header("mm", "2", "100,0") +
                                      "1\t0,00\t12,5\t-3,25\t1000\t4\t5\t6\n"
                                      "2\t0,01\t12,5\t-3,25\t1000\t4\t5\t6\n",
                                  "a.trc");
  ASSERT_EQ(t.frames(), 2);
  EXPECT_NEAR(t.positions_m[0](0, 0), 0.0125, kExact);
  EXPECT_NEAR(t.positions_m[0](1, 1), -0.00325, kExact);
  EXPECT_NEAR(t.time_s[1], 0.01, kExact);
  EXPECT_DOUBLE_EQ(t.rate_hz, 100.0);
  EXPECT_INPUT_ERROR(parse_trc(header() + "1\t0\t1,2,3\t4\t5\t6\t7\t8\n", "b.trc"), "b.trc", 7,
                     "column 'R.Knee': expected a number, found '1,2,3'");
}

TEST(Trc, MissingMarkersAsEmptyFieldsMidRowAndAbsentAtRowEnd) {
  const MarkerTable t = parse_trc(std::string("PathFileType\t4\t(X/Y/Z)\tx.trc\n"
                                      "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n"
                                      "100\t100\t3\t3\tmm\n"
                                      "Frame#\tTime\tA\t\t\tB\t\t\tC\t\t\t\n"
                                      "\t\tX1\tY1\tZ1\tX2\tY2\tZ2\tX3\tY3\tZ3\n"
                                      "\n"
                                      "1\t0\t1\t2\t3\t\t\t\t7\t8\t9\n"
                                      "2\t0.01\t1\t2\t3\t\t\t\t\t\t\t\n"
                                      "3\t0.02\t1\t2\t3\n"),
                                  "a.trc");
  EXPECT_EQ(t.gap_frames, (std::vector<long>{0, 3, 2}));
  EXPECT_NEAR(t.positions_m[2](0, 2), 9e-3, kExact);
}

TEST(Trc, TimesPrintedWithThreeDecimalsKeepTheHeaderRate) {
  // 1/60 s printed as 0.017: two rows give 58.8 Hz from the Time column, within its printed resolution of 60 Hz.
  const MarkerTable t = parse_trc(header("mm", "2", "60") +
                                      "1\t0.000\t1\t2\t3\t4\t5\t6\n"
                                      "2\t0.017\t1\t2\t3\t4\t5\t6\n",
                                  "a.trc");
  EXPECT_DOUBLE_EQ(t.rate_hz, 60.0);
  EXPECT_FALSE(has_warning(t, "DataRate"));
}

TEST(Trc, RateFromTheTimeColumnWhenTheHeaderIsWrong) {
  const MarkerTable t = parse_trc(header("mm", "3", "60") +
                                      "1\t0.000\t1\t2\t3\t4\t5\t6\n"
                                      "2\t0.005\t1\t2\t3\t4\t5\t6\n"
                                      "3\t0.010\t1\t2\t3\t4\t5\t6\n",
                                  "a.trc");
  EXPECT_NEAR(t.rate_hz, 200.0, 200.0 * kRateRel);
  EXPECT_TRUE(has_warning(t, "DataRate"));
}

TEST(Trc, NumMarkersAboveTheNamesAdmitsUnnamedMarkersTheRowsHold) {
  // NumMarkers 3, two names, and rows with a third triplet from row 2 on: the data win.
  const MarkerTable t = parse_trc(header("mm", "3", "100.0", "3") +
                                      "1\t0.00\t1\t2\t3\t4\t5\t6\n"
                                      "2\t0.01\t1\t2\t3\t4\t5\t6\t7\t8\t9\n"
                                      "3\t0.02\t1\t2\t3\t4\t5\t6\t7\t8\n",
                                  "a.trc");
  ASSERT_EQ(t.labels, (std::vector<std::string>{"R.Knee", "L.Knee", "Marker3"}));
  EXPECT_EQ(t.gap_frames, (std::vector<long>{0, 0, 2}));
  EXPECT_TRUE(std::isnan(t.positions_m[2](0, 0)));
  EXPECT_NEAR(t.positions_m[2](1, 2), 9e-3, kExact);
  EXPECT_TRUE(has_warning(t, "the data rows 3"));
}

TEST(Trc, NumMarkersAboveTheNamesWithoutExtraDataKeepsTheNames) {
  const MarkerTable t = parse_trc(header("mm", "1", "100.0", "3000") + "1\t0.00\t1\t2\t3\t4\t5\t6\n", "a.trc");
  EXPECT_EQ(t.labels.size(), 2u);
  EXPECT_EQ(t.positions_m.size(), 2u);
}

// ---- real files ----------------------------------------------------------------------------------------------

/// Header/data agreement on the real files: NumFrames and NumMarkers match, no warnings.
void expect_clean(const MarkerTable& t) {
  EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
}

TEST(TrcReal, Subject01Static) {
  IMUALIGN_REAL_DATA_OR_SKIP(path, "trc/opensim/subject01_static.trc");
  EXPECT_EQ(std::filesystem::file_size(path), 495520u);  // the README's size: the expected file
  const MarkerTable t = read_trc(path);
  EXPECT_EQ(t.labels.size(), 49u);
  EXPECT_EQ(t.frames(), 300);
  EXPECT_DOUBLE_EQ(t.rate_hz, 60.0);
  EXPECT_EQ(t.units, "mm");
  EXPECT_EQ(t.first_frame, 1);
  EXPECT_GE(t.index_of("R.Thigh.Upper"), 0);
  EXPECT_GE(t.index_of("L.Shank.Rear"), 0);
  EXPECT_GE(t.index_of("R.Knee.Lat"), 0);
  EXPECT_NEAR(t.positions_m[0](0, 0), 0.60866431, 1e-12);  // R.ASIS x, 608.664310 mm
  expect_clean(t);
}

TEST(TrcReal, ConstraintTest) {
  IMUALIGN_REAL_DATA_OR_SKIP(path, "trc/opensim/constraintTest.trc");
  EXPECT_EQ(std::filesystem::file_size(path), 2485906u);  // the README's size: the expected file
  const MarkerTable t = read_trc(path);
  EXPECT_EQ(t.labels.size(), 44u);
  EXPECT_EQ(t.frames(), 2105);
  EXPECT_DOUBLE_EQ(t.rate_hz, 200.0);
  EXPECT_EQ(t.units, "mm");
  EXPECT_NEAR(t.time_s[t.frames() - 1], 10.52, 1e-9);
  for (const char* m : {"R.TH1", "L.TH4", "R.SH4", "L.SH3", "R_HJC", "L_HJC"}) EXPECT_GE(t.index_of(m), 0) << m;
  expect_clean(t);
}

TEST(TrcReal, Init100StartsAtFrame101) {
  IMUALIGN_REAL_DATA_OR_SKIP(path, "trc/opensim/init100.trc");
  EXPECT_EQ(std::filesystem::file_size(path), 80736u);  // the README's size: the expected file
  const MarkerTable t = read_trc(path);
  EXPECT_EQ(t.labels.size(), 22u);
  EXPECT_EQ(t.frames(), 120);
  EXPECT_DOUBLE_EQ(t.rate_hz, 120.0);
  EXPECT_EQ(t.first_frame, 101);
  EXPECT_DOUBLE_EQ(t.time_s[0], 0.0);
  expect_clean(t);
}

}  // namespace
}  // namespace imualign
