#include "imualign/io/study/study_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>
#include <functional>
#include <sstream>

#include "imualign/core/error.h"
#include "imualign/core/physical_limits.h"
#include "io/study_fixture.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::fixture_acc;
using testing::fixture_cluster;
using testing::fixture_gap;
using testing::fixture_gyr;
using testing::fixture_marker;
using testing::line_containing;
using testing::replace_in_file;
using testing::replace_line;
using testing::StudyFixtureOptions;
using testing::TempDir;

// The fixture prints 12 significant digits: relative rounding 5e-13, plus the unit factor's own rounding.
constexpr double kPrintedRelTol = 1e-11;
constexpr double kPi = 3.14159265358979323846;

class StudyReaderTest : public ::testing::Test {
 protected:
  void SetUp() override { study_ = testing::write_fixture_study(dir_.path()); }
  fs::path at(const std::string& relative) const { return dir_.path() / relative; }
  std::string shown(const std::string& relative) const { return at(relative).lexically_normal().string(); }

  /// Reads the study expecting an InputError; checks that reading wrote nothing.
  InputError read_error() {
    const auto before = testing::snapshot(dir_.path());
    try {
      read_study(study_);
    } catch (const InputError& e) {
      EXPECT_EQ(testing::snapshot(dir_.path()), before) << "reading a broken study wrote something";
      EXPECT_FALSE(fs::exists(at("results")));
      return e;
    }
    ADD_FAILURE() << "read_study accepted the broken study";
    return InputError("no error");
  }

  TempDir dir_;
  fs::path study_;
};

void expect_near_rel(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected, const std::string& what) {
  for (int k = 0; k < 3; ++k)
    EXPECT_NEAR(actual[k], expected[k], kPrintedRelTol * std::max(1.0, std::abs(expected[k]))) << what << " [" << k << "]";
}

TEST_F(StudyReaderTest, ReadsTheFixtureInSiUnits) {
  const auto before = testing::snapshot(dir_.path());
  const LoadedStudy loaded = read_study(study_);
  EXPECT_EQ(testing::snapshot(dir_.path()), before);
  EXPECT_FALSE(fs::exists(at("results")));

  const Study& s = loaded.study;
  EXPECT_EQ(s.name, "fixture");
  EXPECT_EQ(s.sample_rate_hz, 100.0);
  EXPECT_EQ(s.windows.length, 100);
  EXPECT_EQ(s.windows.count, 4);
  EXPECT_EQ(s.windows.offset, 50);
  EXPECT_EQ(s.models, (std::vector<ModelKind>{ModelKind::hinge_norm, ModelKind::hinge_rotation, ModelKind::two_axes}));
  EXPECT_EQ(loaded.output_dir, (dir_.path() / "results").lexically_normal());
  EXPECT_EQ(loaded.root, dir_.path());
  EXPECT_EQ(loaded.specimen_file, dir_.path() / "specimen.yaml");
  EXPECT_EQ(s.specimen.side, Side::left);
  EXPECT_EQ(s.specimen.femur.landmarks.size(), 4u);  // the extra landmark is kept, unused
  expect_near_rel(s.specimen.femur.landmark("FHC"), {0.0, 0.0, 0.42}, "FHC");
  expect_near_rel(s.specimen.tibia.landmark("TAC"), {0.0, 0.0, -0.39}, "TAC");
  ASSERT_EQ(s.specimen.femur.cluster.size(), 3u);
  ASSERT_EQ(s.specimen.tibia.cluster.size(), 3u);
  expect_near_rel(s.specimen.tibia.cluster[2].position_in_ct, fixture_cluster()[5].position_in_ct_m, "T3");

  ASSERT_EQ(s.trials.size(), 3u);
  ASSERT_EQ(loaded.sources.size(), 3u);
  ASSERT_EQ(loaded.inventory.size(), 3u);
  EXPECT_EQ(s.trials[1].info.id, "T02");
  EXPECT_EQ(s.trials[1].info.plane, MovementPlane::horizontal);
  EXPECT_EQ(s.trials[1].info.excitation, Excitation::fast);
  EXPECT_EQ(s.trials[1].info.rom_deg, 110.0);
  EXPECT_EQ(loaded.sources[2].markers, dir_.path() / "trials/T03/markers.csv");
  EXPECT_EQ(loaded.sources[0].line, line_containing(study_, "- id: T01"));
  for (int k = 0; k < 3; ++k) {
    const Trial& t = s.trials[static_cast<std::size_t>(k)];
    ASSERT_EQ(t.imu_femur.time_s.size(), 600);
    ASSERT_EQ(t.imu_tibia.gyr_rad_s.rows(), 600);
    ASSERT_EQ(t.markers.names, (std::vector<std::string>{"F1", "F2", "F3", "T1", "T2", "T3"}));
    EXPECT_EQ(loaded.inventory[static_cast<std::size_t>(k)].samples, 600);
    EXPECT_DOUBLE_EQ(loaded.inventory[static_cast<std::size_t>(k)].duration_s, 6.0);
    for (int i : {0, 1, 299, 599}) {
      const double time = i / 100.0;
      EXPECT_NEAR(t.imu_femur.time_s[i], time, 1e-12);
      expect_near_rel(t.imu_femur.gyr_rad_s.row(i).transpose(), fixture_gyr(k, 0, time), "gyr femur");
      expect_near_rel(t.imu_tibia.acc_m_s2.row(i).transpose(), fixture_acc(k, 1, time), "acc tibia");
      expect_near_rel(t.markers.positions_in_lab[4].row(i).transpose(), fixture_marker(k, 4, time), "T2");
    }
  }
}

TEST_F(StudyReaderTest, GapsAreNanInAllThreeColumnsAndCounted) {
  const LoadedStudy loaded = read_study(study_);
  const MarkerRecording& m = loaded.study.trials[0].markers;
  for (int i = 0; i < 600; ++i)
    for (int marker = 0; marker < 6; ++marker)
      EXPECT_EQ(m.positions_in_lab[static_cast<std::size_t>(marker)].row(i).array().isNaN().all(),
                fixture_gap(marker, i))
          << "marker " << marker << " sample " << i;
  const MarkerGaps& f2 = loaded.inventory[0].markers[1];
  EXPECT_EQ(f2.name, "F2");
  EXPECT_EQ(f2.gap_samples, 6);
  EXPECT_EQ(f2.gap_runs, 2);
  EXPECT_EQ(f2.longest_gap, 5);
  EXPECT_EQ(loaded.inventory[0].markers[0].gap_samples, 0);
}

TEST_F(StudyReaderTest, PartlyMissingMarkerSampleIsAGapOfAllThree) {
  const fs::path markers = at("trials/T01/markers.csv");
  const long line = 12;  // sample 10
  std::string row = testing::read_text(markers);
  std::istringstream in(row);
  std::string text;
  for (long n = 1; n <= line; ++n) std::getline(in, text);
  // Empty F1_y only.
  const auto first = text.find(',');
  const auto second = text.find(',', first + 1);
  const auto third = text.find(',', second + 1);
  text = text.substr(0, second + 1) + text.substr(third);
  replace_line(markers, line, text);
  const LoadedStudy loaded = read_study(study_);
  EXPECT_TRUE(loaded.study.trials[0].markers.positions_in_lab[0].row(10).array().isNaN().all());
  EXPECT_EQ(loaded.inventory[0].markers[0].gap_samples, 1);
}

/// Rewrites every cell but the time of a study CSV as f(column, value).
void rewrite_markers(const fs::path& markers, const std::function<std::string(std::size_t, const std::string&)>& f) {
  std::istringstream in(testing::read_text(markers));
  std::string line, out;
  std::getline(in, line);
  out = line + "\n";
  while (std::getline(in, line)) {
    std::istringstream cells(line);
    std::string cell, row;
    for (std::size_t c = 0; std::getline(cells, cell, ','); ++c) row += (c == 0 ? "" : ",") + (c == 0 ? cell : f(c, cell));
    out += row + "\n";
  }
  testing::write_text(markers, out);
}

TEST_F(StudyReaderTest, MarkersInAnotherUnitThanTheClusterAreRefused) {
  // Trial T02's markers written in metres under `markers: mm`: the cluster's rotation still fits, its size not.
  rewrite_markers(at("trials/T02/markers.csv"),
                  [](std::size_t, const std::string& v) {
                    return v.empty() ? v : fmt::format("{:.12g}", std::stod(v) / 1000.0);  // gaps stay gaps
                  });
  const InputError e = read_error();
  EXPECT_EQ(e.file(), shown("trials/T02/markers.csv"));
  EXPECT_THAT(e.message(), HasSubstr("trial T02: the femur cluster (F1, F2, F3) fits the pin coordinates of "));
  EXPECT_THAT(e.message(), HasSubstr("more than the 5 mm a rigid pin cluster allows (limits.cluster_fit_mm)"));
  EXPECT_THAT(e.message(), HasSubstr("units.markers"));
  // A study whose clusters are not rigid to 5 mm (a skin plate) raises the bound and is read.
  replace_in_file(study_, "trials:\n", "limits: {cluster_fit_mm: 200}\ntrials:\n");
  EXPECT_NO_THROW(read_study(study_));
}

TEST_F(StudyReaderTest, IMULimitsMayBeLoweredButNotRaisedAboveThePhysicalRange) {
  // The models refuse readings beyond core/physical_limits.h's ranges whatever the study says, so a study limit
  // above them would only move the error from the file's line to a model's sample index: refused at its line.
  replace_in_file(study_, "trials:\n", "limits: {gyroscope_deg_s: 8000}\ntrials:\n");
  EXPECT_THAT(read_error().message(), HasSubstr("limits.gyroscope_deg_s: expected at most 4000"));
  replace_in_file(study_, "gyroscope_deg_s: 8000", "accelerometer_g: 64");
  EXPECT_THAT(read_error().message(), HasSubstr("limits.accelerometer_g: expected at most 32"));
  // The maxima themselves are the library's limits to the bit (4000 * kDegToRad is one rounding above), and a
  // lower limit is taken as given.
  replace_in_file(study_, "accelerometer_g: 64", "gyroscope_deg_s: 4000, accelerometer_g: 32");
  const PlausibilityLimits at_maximum = read_study(study_).limits;
  EXPECT_EQ(at_maximum.gyroscope_rad_s, kMaxGyroscope_rad_s);
  EXPECT_EQ(at_maximum.accelerometer_m_s2, kMaxAccelerometer_m_s2);
  replace_in_file(study_, "gyroscope_deg_s: 4000, accelerometer_g: 32", "gyroscope_deg_s: 2000, accelerometer_g: 16");
  const PlausibilityLimits lowered = read_study(study_).limits;
  EXPECT_EQ(lowered.gyroscope_rad_s, 2000.0 * kDegToRad);
  EXPECT_EQ(lowered.accelerometer_m_s2, 16.0 * kStandardGravity_m_s2);
}

TEST_F(StudyReaderTest, AccelerometerInGUnderMetresPerSecondSquaredIsRefused) {
  // Trial T03's tibia accelerometer written in g under `accelerometer: m/s^2`: median |a| about 1.
  rewrite_markers(at("trials/T03/imu_tibia.csv"), [](std::size_t column, const std::string& v) {
    return column >= 4 && !v.empty() ? fmt::format("{:.12g}", std::stod(v) / 9.80665) : v;
  });
  const InputError e = read_error();
  EXPECT_EQ(e.file(), shown("trials/T03/imu_tibia.csv"));
  EXPECT_THAT(e.message(), HasSubstr("trial T03: the median |acceleration| over the recording is "));
  EXPECT_THAT(e.message(), HasSubstr("expected about gravity's 9.81 (at most 3 times either way)"));
  EXPECT_THAT(e.message(), HasSubstr("units.accelerometer in study.yaml"));
}

TEST_F(StudyReaderTest, AnAccelerometerOfZerosIsNotRecordedNotImplausible) {
  rewrite_markers(at("trials/T03/imu_tibia.csv"),
                  [](std::size_t column, const std::string& v) { return column >= 4 ? std::string("0") : v; });
  EXPECT_NO_THROW(read_study(study_));
}

TEST_F(StudyReaderTest, ClusterFitIsAMedianSoAFewSwappedFramesPass) {
  // F1 and F2 swapped in the first quarter of the trial (a labelling slip): those frames fit to tens of mm, so a
  // mean over the checked frames would pass 5 mm, the median stays at the noise level; tracking handles those
  // frames (their fit is poor, not a unit mistake).
  const fs::path markers = at("trials/T01/markers.csv");
  std::istringstream in(testing::read_text(markers));
  std::string line, out;
  std::vector<std::string> rows;
  while (std::getline(in, line)) rows.push_back(line);
  for (std::size_t r = 1; r < 1 + (rows.size() - 1) / 4; ++r) {
    std::vector<std::string> cells;
    std::istringstream cs(rows[r]);
    for (std::string c; std::getline(cs, c, ',');) cells.push_back(c);
    for (int k = 0; k < 3; ++k) std::swap(cells[static_cast<std::size_t>(1 + k)], cells[static_cast<std::size_t>(4 + k)]);
    rows[r].clear();
    for (std::size_t c = 0; c < cells.size(); ++c) rows[r] += (c ? "," : "") + cells[c];
  }
  for (const std::string& r : rows) out += r + "\n";
  testing::write_text(markers, out);
  EXPECT_NO_THROW(read_study(study_));
}

TEST(StudyReaderUnits, ConvertsDegreesPerSecondGAndMetres) {
  TempDir dir;
  StudyFixtureOptions o;
  o.gyroscope_unit = "deg/s";
  o.accelerometer_unit = "g";
  o.marker_unit = "m";
  o.specimen_unit = "m";
  const LoadedStudy loaded = read_study(testing::write_fixture_study(dir.path(), o));
  EXPECT_EQ(loaded.units.gyroscope, "deg/s");
  EXPECT_EQ(loaded.units.accelerometer, "g");
  const Trial& t = loaded.study.trials[2];
  for (int i : {0, 137, 599}) {
    const double time = i / 100.0;
    expect_near_rel(t.imu_tibia.gyr_rad_s.row(i).transpose(), fixture_gyr(2, 1, time), "gyr from deg/s");
    expect_near_rel(t.imu_femur.acc_m_s2.row(i).transpose(), fixture_acc(2, 0, time), "acc from g");
    expect_near_rel(t.markers.positions_in_lab[0].row(i).transpose(), fixture_marker(2, 0, time), "marker from m");
  }
  expect_near_rel(loaded.study.specimen.femur.cluster[1].position_in_ct, fixture_cluster()[1].position_in_ct_m,
                  "specimen from m");
  // The factors themselves: 1 deg/s and 1 g.
  TempDir dir2;
  const fs::path study = testing::write_fixture_study(dir2.path(), o);
  replace_line(dir2.path() / "trials/T01/imu_femur.csv", 2, "0,1,0,0,1,0,0");
  const LoadedStudy one = read_study(study);
  EXPECT_DOUBLE_EQ(one.study.trials[0].imu_femur.gyr_rad_s(0, 0), kPi / 180.0);
  EXPECT_DOUBLE_EQ(one.study.trials[0].imu_femur.acc_m_s2(0, 0), 9.80665);
}

TEST(StudyReaderColumns, ExtraMarkerColumnsAreIgnored) {
  TempDir dir;
  StudyFixtureOptions o;
  o.extra_marker_columns = true;  // an unused marker with an empty and a text field, and a text column
  const LoadedStudy loaded = read_study(testing::write_fixture_study(dir.path(), o));
  EXPECT_EQ(loaded.study.trials[0].markers.names.size(), 6u);
  expect_near_rel(loaded.study.trials[0].markers.positions_in_lab[5].row(7).transpose(), fixture_marker(0, 5, 0.07),
                  "T3 beside extra columns");
}

TEST_F(StudyReaderTest, MissingCsvFileNamesTheStudyLine) {
  fs::remove(at("trials/T02/imu_tibia.csv"));
  const InputError e = read_error();
  EXPECT_EQ(e.file(), study_.string());
  EXPECT_EQ(e.line(), line_containing(study_, "trials/T02/imu_tibia.csv"));
  EXPECT_THAT(e.message(), HasSubstr("trial T02: imu_tibia file not found: " + shown("trials/T02/imu_tibia.csv")));
}

TEST_F(StudyReaderTest, MissingSpecimenFile) {
  fs::remove(at("specimen.yaml"));
  const InputError e = read_error();
  EXPECT_EQ(e.line(), line_containing(study_, "specimen: specimen.yaml"));
  EXPECT_THAT(e.message(), HasSubstr("specimen: file not found"));
}

TEST(StudyReaderFiles, MissingStudyFile) {
  TempDir dir;
  try {
    read_study(dir.path() / "study.yaml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), (dir.path() / "study.yaml").string());
    EXPECT_THAT(e.message(), HasSubstr("file not found"));
  }
  EXPECT_TRUE(fs::is_empty(dir.path()));
}

TEST_F(StudyReaderTest, UnknownKeyInStudySuggestsTheRightOne) {
  replace_in_file(study_, "sample_rate_hz:", "sample_rate:");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), study_.string());
  EXPECT_EQ(e.line(), line_containing(study_, "sample_rate:"));
  EXPECT_THAT(e.message(), HasSubstr("unknown key 'sample_rate'"));
  EXPECT_THAT(e.message(), HasSubstr("did you mean 'sample_rate_hz'?"));
}

TEST_F(StudyReaderTest, UnknownKeyInTrial) {
  replace_in_file(study_, "    rom_deg: 110\n", "    rom_deg: 110\n    notes: knee 2\n");
  const InputError e = read_error();
  EXPECT_EQ(e.line(), line_containing(study_, "notes: knee 2"));
  EXPECT_THAT(e.message(), HasSubstr("unknown key 'notes' in trials[1]"));
}

TEST_F(StudyReaderTest, UnknownKeyInSpecimen) {
  replace_in_file(at("specimen.yaml"), "  cluster:", "  clusters:");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), shown("specimen.yaml"));
  EXPECT_EQ(e.line(), 5);
  EXPECT_THAT(e.message(), HasSubstr("unknown key 'clusters' in femur"));
}

TEST_F(StudyReaderTest, UnknownKeyInPipeline) {
  replace_in_file(study_, "interpolation: cubic", "interpolation: cubic, max_gap: 4");
  const InputError e = read_error();
  EXPECT_EQ(e.line(), line_containing(study_, "max_gap: 4"));
  EXPECT_THAT(e.message(), HasSubstr("unknown key 'max_gap' in pipeline.tracking"));
}

TEST_F(StudyReaderTest, WrongFormat) {
  replace_in_file(study_, "imualign-study/1", "imualign-study/2");
  const InputError e = read_error();
  EXPECT_EQ(e.line(), 1);
  EXPECT_THAT(e.message(), HasSubstr("format: expected 'imualign-study/1', found 'imualign-study/2'"));
}

TEST_F(StudyReaderTest, WrongImuHeader) {
  replace_in_file(at("trials/T03/imu_femur.csv"), "gyr_y", "gyro_y");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), shown("trials/T03/imu_femur.csv"));
  EXPECT_EQ(e.line(), 1);
  EXPECT_THAT(e.message(), HasSubstr("wrong IMU header: expected 'time_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z', found "
                                     "'time_s,gyr_x,gyro_y,gyr_z,acc_x,acc_y,acc_z'"));
}

TEST_F(StudyReaderTest, MarkerHeaderMissingAClusterMarker) {
  replace_in_file(at("trials/T01/markers.csv"), "T2_z", "T2_w");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), shown("trials/T01/markers.csv"));
  EXPECT_EQ(e.line(), 1);
  EXPECT_THAT(e.message(), HasSubstr("missing column 'T2_z' for cluster marker T2"));
}

TEST_F(StudyReaderTest, RowCountMismatch) {
  const fs::path markers = at("trials/T02/markers.csv");
  std::string text = testing::read_text(markers);
  text.erase(text.rfind('\n', text.size() - 2) + 1);  // drop the last row
  testing::write_text(markers, text);
  const InputError e = read_error();
  EXPECT_EQ(e.file(), shown("trials/T02/imu_femur.csv"));
  EXPECT_EQ(e.line(), 601);  // the first row the markers file lacks
  EXPECT_THAT(e.message(), HasSubstr("trial T02: 600 data rows, but " + shown("trials/T02/markers.csv") + " has 599"));
  EXPECT_THAT(e.message(), HasSubstr("same row count"));
}

TEST_F(StudyReaderTest, NonMonotonicTime) {
  const fs::path imu = at("trials/T01/imu_tibia.csv");
  replace_in_file(imu, "\n0.11,", "\n0.09,");  // sample 11 (line 13) goes back to 0.09 s
  const InputError e = read_error();
  EXPECT_EQ(e.file(), shown("trials/T01/imu_tibia.csv"));
  EXPECT_EQ(e.line(), 13);
  EXPECT_THAT(e.message(), HasSubstr("time_s not strictly increasing: 0.09 s follows 0.1 s on line 12"));
}

TEST_F(StudyReaderTest, SampleIntervalInconsistentWithRate) {
  // Steps of 10 ms against the 25 ms of 40 Hz: off by more than half a sample.
  replace_in_file(study_, "sample_rate_hz: 100", "sample_rate_hz: 40");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), shown("trials/T01/imu_femur.csv"));
  EXPECT_EQ(e.line(), 3);
  EXPECT_THAT(e.message(), HasSubstr("time_s step 0.01 s from line 2 does not match sample_rate_hz 40"));
}

TEST_F(StudyReaderTest, FilesNotSynchronised) {
  // Marker clock 7 ms late (more than half a 10 ms sample) on every row.
  const fs::path markers = at("trials/T03/markers.csv");
  std::istringstream in(testing::read_text(markers));
  std::string out, line;
  std::getline(in, line);
  out = line + "\n";
  while (std::getline(in, line)) {
    const auto comma = line.find(',');
    out += fmt::format("{:.9g}", std::stod(line.substr(0, comma)) + 0.007) + line.substr(comma) + "\n";
  }
  testing::write_text(markers, out);
  const InputError e = read_error();
  EXPECT_EQ(e.file(), shown("trials/T03/markers.csv"));
  EXPECT_EQ(e.line(), 2);
  EXPECT_THAT(e.message(), HasSubstr("by more than half a sample"));
}

TEST_F(StudyReaderTest, WrongUnitString) {
  replace_in_file(study_, "gyroscope: rad/s", "gyroscope: rad/sec");
  const InputError e = read_error();
  EXPECT_EQ(e.line(), line_containing(study_, "rad/sec"));
  EXPECT_THAT(e.message(), HasSubstr("units.gyroscope: expected one of rad/s, deg/s, found 'rad/sec'"));
}

TEST_F(StudyReaderTest, WrongSpecimenUnit) {
  replace_in_file(at("specimen.yaml"), "units: mm", "units: cm");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), shown("specimen.yaml"));
  EXPECT_EQ(e.line(), 2);
  EXPECT_THAT(e.message(), HasSubstr("units: expected one of mm, m, found 'cm'"));
}

TEST_F(StudyReaderTest, FewerThanThreeClusterMarkers) {
  const long f3 = line_containing(at("specimen.yaml"), "    F3:");
  replace_line(at("specimen.yaml"), f3, "");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), shown("specimen.yaml"));
  EXPECT_EQ(e.line(), line_containing(at("specimen.yaml"), "    F1:"));
  EXPECT_THAT(e.message(), HasSubstr("femur.cluster: expected 3 or more pin markers, found 2"));
}

TEST_F(StudyReaderTest, CollinearClusterMarkers) {
  // T3 on the line through T1 [20, 50, -120] and T2 [70, 40, -110] (mm), 0.1 mm off it.
  const long t3 = line_containing(at("specimen.yaml"), "    T3:");
  replace_line(at("specimen.yaml"), t3, "    T3: [120, 30, -100.1]");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), shown("specimen.yaml"));
  EXPECT_THAT(e.message(), HasSubstr("tibia.cluster: pin markers are collinear"));
}

TEST_F(StudyReaderTest, LandmarksInMetresUnderMillimetresAreRefused) {
  // The fixture's femur landmarks (mm) written in metres: condyle centres 0.05 "mm" apart.
  const long femur_landmarks = line_containing(at("specimen.yaml"), "  landmarks: {FHC:");
  replace_line(at("specimen.yaml"), femur_landmarks,
               "  landmarks: {FHC: [0, 0, 0.42], FMCC: [-0.025, 0, 0], FLCC: [0.025, 0, 0]}");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), shown("specimen.yaml"));
  EXPECT_EQ(e.line(), femur_landmarks);
  EXPECT_THAT(e.message(), HasSubstr("femur.landmarks: FMCC and FLCC are 0.05 mm apart, expected 10 mm to 250 mm "
                                     "between the condyle centres"));
  EXPECT_THAT(e.message(), HasSubstr("units: m"));
}

TEST_F(StudyReaderTest, ImplausibleLandmarkGeometryIsRefused) {
  const long tibia_landmarks = line_containing(at("specimen.yaml"), "  landmarks: {TMCC:");
  // The ankle centre 30 mm below the condyles (a bone length of 3 cm).
  replace_line(at("specimen.yaml"), tibia_landmarks,
               "  landmarks: {TMCC: [-25, 0, -10], TLCC: [25, 0, -10], TAC: [0, 0, -40]}");
  InputError e = read_error();
  EXPECT_EQ(e.line(), tibia_landmarks);
  EXPECT_THAT(e.message(), HasSubstr("tibia.landmarks: TAC is 30 mm from the midpoint of TMCC and TLCC, expected "
                                     "80 mm to 1000 mm"));
  // The long axis along the condyle line.
  replace_line(at("specimen.yaml"), tibia_landmarks,
               "  landmarks: {TMCC: [-25, 0, -10], TLCC: [25, 0, -10], TAC: [380, 0, -10]}");
  e = read_error();
  EXPECT_EQ(e.line(), tibia_landmarks);
  EXPECT_THAT(e.message(), HasSubstr("tibia.landmarks: the long axis (condyle midpoint to TAC) makes 0.0 deg with "
                                     "the line TMCC-TLCC, expected 30 to 150 deg"));
  // A tibia 300 mm from the femur: not the same knee, or not the same CT frame.
  replace_line(at("specimen.yaml"), tibia_landmarks,
               "  landmarks: {TMCC: [275, 0, -10], TLCC: [325, 0, -10], TAC: [300, 0, -390]}");
  e = read_error();
  EXPECT_EQ(e.line(), tibia_landmarks);
  EXPECT_THAT(e.message(), HasSubstr("tibia.landmarks: the tibial condyle midpoint is 300.2 mm from the femoral one, "
                                     "expected at most 150 mm"));
}

TEST_F(StudyReaderTest, CoincidentClusterMarkers) {
  for (const char* name : {"    F1:", "    F2:", "    F3:"})
    replace_line(at("specimen.yaml"), line_containing(at("specimen.yaml"), name),
                 std::string(name) + " [10, 10, 10]");
  const InputError e = read_error();
  EXPECT_THAT(e.message(), HasSubstr("femur.cluster: pin markers coincide"));
}

TEST_F(StudyReaderTest, MissingLandmark) {
  replace_in_file(at("specimen.yaml"), "TAC:", "TAX:");
  const InputError e = read_error();
  EXPECT_EQ(e.line(), line_containing(at("specimen.yaml"), "TAX:"));
  EXPECT_THAT(e.message(), HasSubstr("tibia.landmarks: missing landmark 'TAC' (required: TMCC, TLCC, TAC)"));
}

TEST_F(StudyReaderTest, MarkerNameInBothClusters) {
  replace_in_file(at("specimen.yaml"), "    T1:", "    F1:");
  const InputError e = read_error();
  EXPECT_THAT(e.message(), HasSubstr("marker name 'F1' is also used in femur.cluster"));
}

TEST_F(StudyReaderTest, NanInImuData) {
  const fs::path imu = at("trials/T02/imu_femur.csv");
  replace_line(imu, 20, "0.18,0.1,NaN,0.2,0.1,0.1,9.8");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), shown("trials/T02/imu_femur.csv"));
  EXPECT_EQ(e.line(), 20);
  EXPECT_THAT(e.message(), HasSubstr("column 'gyr_y': expected a number, found an empty field or NaN; a sample is "
                                     "complete or, when dropped, empty in all six channels"));
}

TEST_F(StudyReaderTest, EmptyFieldInImuData) {
  replace_line(at("trials/T01/imu_tibia.csv"), 7, "0.05,0.1,0.2,0.2,,0.1,9.8");
  const InputError e = read_error();
  EXPECT_EQ(e.line(), 7);
  EXPECT_THAT(e.message(), HasSubstr("column 'acc_x': expected a number, found an empty field or NaN"));
}

TEST_F(StudyReaderTest, ADroppedImuSampleIsAGapAndCounted) {
  // As `imualign convert` writes a dropped Xsens packet: the time, then six empty channels.
  replace_line(at("trials/T01/imu_tibia.csv"), 7, "0.05,,,,,,");
  replace_line(at("trials/T01/imu_tibia.csv"), 8, "0.06,NaN,NaN,NaN,NaN,NaN,NaN");
  const LoadedStudy loaded = read_study(study_);
  const Trial& t = loaded.study.trials[0];
  for (Eigen::Index row : {5, 6}) {  // lines 7 and 8
    EXPECT_TRUE(t.imu_tibia.gyr_rad_s.row(row).array().isNaN().all()) << row;
    EXPECT_TRUE(t.imu_tibia.acc_m_s2.row(row).array().isNaN().all()) << row;
  }
  EXPECT_TRUE(t.imu_tibia.gyr_rad_s.row(4).allFinite());
  EXPECT_TRUE(t.imu_tibia.gyr_rad_s.row(7).allFinite());
  const auto& files = loaded.inventory[0].files;
  const auto tibia = std::find_if(files.begin(), files.end(), [](const FileInventory& f) { return f.role == "imu_tibia"; });
  ASSERT_NE(tibia, files.end());
  EXPECT_EQ(tibia->gaps, 2);
}

TEST_F(StudyReaderTest, InfiniteMarkerCoordinate) {
  const fs::path markers = at("trials/T01/markers.csv");
  std::string text = testing::read_text(markers);
  const long line = 40;
  std::istringstream in(text);
  std::string row;
  for (long n = 1; n <= line; ++n) std::getline(in, row);
  replace_line(markers, line, row.substr(0, row.find(',')) + ",inf" + row.substr(row.find(',', row.find(',') + 1)));
  const InputError e = read_error();
  EXPECT_EQ(e.line(), line);
  EXPECT_THAT(e.message(), HasSubstr("column 'F1_x': expected a finite number, found 'inf'"));
}

TEST_F(StudyReaderTest, TextInImuData) {
  replace_line(at("trials/T01/imu_femur.csv"), 9, "0.07,0.1,0.2,zero,0.1,0.1,9.8");
  const InputError e = read_error();
  EXPECT_EQ(e.line(), 9);
  EXPECT_THAT(e.message(), HasSubstr("column 'gyr_z': expected a number, found 'zero'"));
}

TEST_F(StudyReaderTest, DuplicateTrialId) {
  replace_in_file(study_, "id: T03", "id: T01");
  const InputError e = read_error();
  EXPECT_EQ(e.line(), line_containing(study_, "id: T01", line_containing(study_, "id: T02")));
  EXPECT_THAT(e.message(),
              HasSubstr(fmt::format("duplicate trial id 'T01' (first used on line {})", line_containing(study_, "T01"))));
}

TEST_F(StudyReaderTest, FactorLevelsFromTheAllowedSets) {
  replace_in_file(study_, "plane: horizontal", "plane: sagittal");
  InputError e = read_error();
  EXPECT_THAT(e.message(), HasSubstr("trial T02: plane: expected one of vertical, horizontal, mixed, found 'sagittal'"));
  replace_in_file(study_, "plane: sagittal", "plane: horizontal");
  replace_in_file(study_, "excitation: slow", "excitation: medium");
  e = read_error();
  EXPECT_THAT(e.message(), HasSubstr("trial T01: excitation: expected one of slow, fast, mixed, found 'medium'"));
}

TEST_F(StudyReaderTest, RomMustBePositive) {
  replace_in_file(study_, "rom_deg: 110", "rom_deg: -110");
  const InputError e = read_error();
  EXPECT_EQ(e.line(), line_containing(study_, "rom_deg: -110"));
  EXPECT_THAT(e.message(), HasSubstr("trial T02: rom_deg: expected a positive range of motion in degrees"));
}

TEST_F(StudyReaderTest, RomBeyondAKneesIsRefused) {
  for (const char* value : {"720", "180.5"}) {  // (.nan and .inf are "expected a number" already)
    replace_in_file(study_, "rom_deg: 110", std::string("rom_deg: ") + value);
    const InputError e = read_error();
    EXPECT_EQ(e.line(), line_containing(study_, std::string("rom_deg: ") + value)) << value;
    EXPECT_THAT(e.message(), HasSubstr(std::string("trial T02: rom_deg: expected a positive range of motion in "
                                                   "degrees, at most 180 (a knee flexes through about 160 at most), "
                                                   "found ") +
                                       value))
        << value;
    replace_in_file(study_, std::string("rom_deg: ") + value, "rom_deg: 110");
  }
}

TEST_F(StudyReaderTest, WindowsMustBePositive) {
  replace_in_file(study_, "length: 100", "length: 0");
  InputError e = read_error();
  EXPECT_THAT(e.message(), HasSubstr("windows.length: expected a positive number of samples, found 0"));
  replace_in_file(study_, "length: 0", "length: 100");
  replace_in_file(study_, "offset: 50", "offset: -1");
  e = read_error();
  EXPECT_THAT(e.message(), HasSubstr("windows.offset: expected a number of samples >= 0, found -1"));
  replace_in_file(study_, "offset: -1", "offset: 0");
  replace_in_file(study_, "count: 4", "count: 2.5");
  e = read_error();
  EXPECT_THAT(e.message(), HasSubstr("windows.count: expected an integer, found '2.5'"));
}

TEST_F(StudyReaderTest, TrialTooShortForTheWindowsNamesTheTrial) {
  replace_in_file(study_, "count: 4", "count: 6");  // 50 + 6 x 100 = 650 > 600 samples
  const InputError e = read_error();
  EXPECT_EQ(e.line(), line_containing(study_, "- id: T01"));
  EXPECT_THAT(e.message(),
              HasSubstr("trial T01: 600 samples, but windows need offset + count x length = 50 + 6 x 100 = 650"));
}

TEST_F(StudyReaderTest, UnknownOrRepeatedModel) {
  replace_in_file(study_, "two_axes]", "two_axis]");
  InputError e = read_error();
  EXPECT_THAT(e.message(),
              HasSubstr("models: expected one of hinge_norm, hinge_rotation, two_axes, two_axes_pca, knee_2dof, found 'two_axis'"));
  replace_in_file(study_, "two_axis]", "hinge_norm]");
  e = read_error();
  EXPECT_THAT(e.message(), HasSubstr("models: 'hinge_norm' is listed twice"));
}

TEST_F(StudyReaderTest, OutputMustBeRelative) {
  replace_in_file(study_, "output: results", "output: /tmp/elsewhere");
  const InputError e = read_error();
  EXPECT_THAT(e.message(), HasSubstr("output: expected a folder relative to the study folder"));
}

TEST_F(StudyReaderTest, PipelineValuesAreParsed) {
  replace_in_file(study_, "  tracking: {max_gap_samples: 10, interpolation: cubic}",
                  "  tracking: {max_gap_samples: 3, interpolation: linear}\n  alignment: per_trial\n"
                  "  hinge: {solver: nlopt}");
  const LoadedStudy loaded = read_study(study_);
  EXPECT_EQ(loaded.pipeline.tracking.max_gap_samples, 3);
  EXPECT_EQ(loaded.pipeline.tracking.interpolation, GapInterpolation::linear);
  EXPECT_EQ(loaded.pipeline.alignment_mode, AlignmentMode::per_trial);
  EXPECT_EQ(loaded.pipeline.hinge.solver, HingeSolver::nlopt);
}

TEST_F(StudyReaderTest, LowPassCutoffCheckedAgainstTheSampleRate) {
  replace_in_file(study_, "  tracking:", "  alignment_options: {cutoff_hz: 60}\n  tracking:");
  const InputError e = read_error();
  EXPECT_EQ(e.line(), line_containing(study_, "cutoff_hz: 60"));
  EXPECT_THAT(e.message(), HasSubstr("pipeline.alignment_options"));
}

TEST_F(StudyReaderTest, AnalysisPlanOfTheStudyIsReadAndChecked) {
  EXPECT_EQ(read_study(study_).analysis_plan.alpha, stats::paper_analysis_plan().alpha);
  std::ofstream(at("plan.yaml")) << "analysis:\n  alpha: 0.01\n";
  replace_in_file(study_, "output: results", "analysis: plan.yaml\noutput: results");
  const LoadedStudy loaded = read_study(study_);
  EXPECT_EQ(loaded.analysis_plan.alpha, 0.01);
  EXPECT_EQ(loaded.analysis_plan_file, at("plan.yaml"));

  std::ofstream(at("plan.yaml")) << "analysis:\n  alpah: 0.01\n";
  InputError e = read_error();
  EXPECT_THAT(e.file(), HasSubstr("plan.yaml"));
  EXPECT_EQ(e.line(), 2);
  fs::remove(at("plan.yaml"));
  e = read_error();
  EXPECT_EQ(e.line(), line_containing(study_, "analysis: plan.yaml"));
  EXPECT_THAT(e.message(), HasSubstr("analysis: file not found"));
}

TEST_F(StudyReaderTest, YamlSyntaxErrorHasItsLine) {
  replace_in_file(study_, "models: [hinge_norm,", "models: [hinge_norm,,");
  replace_in_file(study_, "two_axes]", "two_axes");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), study_.string());
  EXPECT_GT(e.line(), 0);
  EXPECT_THAT(e.message(), HasSubstr("invalid YAML"));
}

TEST(StudyReaderSpecimen, ReadsASpecimenOnItsOwn) {
  TempDir dir;
  testing::write_fixture_study(dir.path());
  const Specimen s = read_specimen(dir.path() / "specimen.yaml");
  EXPECT_EQ(s.side, Side::left);
  expect_near_rel(s.femur.landmark("FMCC"), {-0.025, 0.0, 0.0}, "FMCC");
  EXPECT_THROW(s.femur.landmark("TAC"), InputError);
}

}  // namespace
}  // namespace imualign
