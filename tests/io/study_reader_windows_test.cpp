// study.yaml `windows:` placements (explicit starts, select: active) and marker-free studies (no specimen, no
// markers), read from the fixture study with one change each.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "imualign/core/error.h"
#include "imualign/io/study/study_reader.h"
#include "io/study_fixture.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::line_containing;
using testing::replace_in_file;
using testing::TempDir;

class StudyWindows : public ::testing::Test {
 protected:
  void SetUp() override { study_ = testing::write_fixture_study(dir_.path()); }
  void set_windows(const std::string& spec) {
    replace_in_file(study_, "windows: {length: 100, count: 4, offset: 50}", spec);
  }
  InputError read_error() {
    try {
      read_study(study_);
    } catch (const InputError& e) {
      return e;
    }
    ADD_FAILURE() << "read_study accepted the study";
    return InputError("no error");
  }
  TempDir dir_;
  fs::path study_;
};

TEST_F(StudyWindows, ExplicitStartsPerTrial) {
  set_windows("windows: {length: 100, starts: {T01: [0, 250], T02: [10], T03: [400, 500]}}");
  const LoadedStudy loaded = read_study(study_);
  const WindowSpec& w = loaded.study.windows;
  EXPECT_EQ(w.placement, WindowPlacement::starts);
  EXPECT_EQ(w.length, 100);
  EXPECT_EQ(w.starts.at("T01"), (std::vector<int>{0, 250}));
  EXPECT_EQ(w.starts.at("T03"), (std::vector<int>{400, 500}));
}

TEST_F(StudyWindows, ExplicitStartsAreChecked) {
  struct Case {
    std::string spec, message, at;
  };
  const std::vector<Case> cases = {
      {"windows: {length: 100, starts: {T01: [0], T02: [10]}}", "no first samples for trial T03", "starts:"},
      {"windows: {length: 100, starts: {T01: [0], T02: [10], T03: [1], T09: [3]}}", "no trial has the id 'T09'",
       "starts:"},
      {"windows: {length: 100, starts: {T01: [200, 100], T02: [10], T03: [1]}}", "must increase, found 100 after 200",
       "starts:"},
      {"windows: {length: 100, starts: {T01: [-5], T02: [10], T03: [1]}}", "expected first samples >= 0", "starts:"},
      {"windows: {length: 100, starts: {T01: [550], T02: [10], T03: [1]}}",
       "windows.starts.T01: the window from sample 550 needs 650 samples, the trial has 600", "starts:"},
      {"windows: {length: 100, count: 2, starts: {T01: [0], T02: [10], T03: [1]}}", "windows.count: not used",
       "starts:"},
      {"windows: {length: 100, select: active, starts: {T01: [0], T02: [10], T03: [1]}}", "not both", "starts:"},
      {"windows: {length: 100, min_gap: 5}", "windows.min_gap: applies only to select: active", "windows:"},
      {"windows: {length: 100, select: active, min_active_fraction: 1.5}", "expected a fraction in (0, 1]",
       "windows:"},
      {"windows: {length: 100, select: active, min_rate_rad_s: 0}", "expected a positive rate", "windows:"},
      {"windows: {length: 100, select: busy}", "windows.select", "windows:"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.spec);
    TempDir dir;
    study_ = testing::write_fixture_study(dir.path());
    set_windows(c.spec);
    const InputError e = read_error();
    EXPECT_THAT(e.message(), HasSubstr(c.message));
    EXPECT_EQ(e.line(), line_containing(study_, c.at));
  }
}

TEST_F(StudyWindows, SelectActiveReadsItsThresholds) {
  set_windows("windows: {length: 100, select: active, min_rate_rad_s: 0.5, min_active_fraction: 0.9, min_gap: 20, "
              "count: 3}");
  const WindowSpec w = read_study(study_).study.windows;
  EXPECT_EQ(w.placement, WindowPlacement::active);
  EXPECT_DOUBLE_EQ(w.active_min_rate_rad_s, 0.5);
  EXPECT_DOUBLE_EQ(w.active_fraction, 0.9);
  EXPECT_EQ(w.min_gap, 20);
  EXPECT_EQ(w.count, 3);
  replace_in_file(study_, "min_rate_rad_s: 0.5, min_active_fraction: 0.9, min_gap: 20, count: 3", "min_gap: 0");
  EXPECT_EQ(read_study(study_).study.windows.count, 0) << "no limit unless count is given";
}

// A marker-free study: no specimen, no markers (and no marker unit).
void make_marker_free(const fs::path& study) {
  replace_in_file(study, "specimen: specimen.yaml\n", "");
  replace_in_file(study, ", markers: mm}", "}");
  for (const char* id : {"T01", "T02", "T03"})
    replace_in_file(study, fmt::format("    markers: trials/{}/markers.csv\n", id), "");
}

TEST_F(StudyWindows, MarkerFreeStudyHasNoSpecimenAndNoMarkers) {
  make_marker_free(study_);
  const LoadedStudy loaded = read_study(study_);
  EXPECT_FALSE(loaded.study.optical);
  ASSERT_EQ(loaded.study.trials.size(), 3u);
  for (const Trial& t : loaded.study.trials) {
    EXPECT_EQ(t.imu_femur.gyr_rad_s.rows(), 600);
    EXPECT_EQ(t.markers.time_s.size(), 0);
  }
  EXPECT_TRUE(read_study(testing::write_fixture_study(dir_.path() / "with")).study.optical);
}

TEST_F(StudyWindows, MarkerFreeStudyRefusesMarkersAndSync) {
  make_marker_free(study_);
  replace_in_file(study_, "    imu_tibia: trials/T02/imu_tibia.csv\n",
                  "    imu_tibia: trials/T02/imu_tibia.csv\n    markers: trials/T02/markers.csv\n");
  InputError e = read_error();
  EXPECT_THAT(e.message(), HasSubstr("trial T02: markers: a study without a specimen has no use for markers"));
  EXPECT_EQ(e.line(), line_containing(study_, "markers: trials/T02/markers.csv"));

  TempDir dir;
  study_ = testing::write_fixture_study(dir.path());
  make_marker_free(study_);
  replace_in_file(study_, "output: results\n", "output: results\nsync: {offset_s: 0.1}\n");
  e = read_error();
  EXPECT_THAT(e.message(), HasSubstr("a marker-free study has none"));
}

}  // namespace
}  // namespace imualign
