// What a study may put into output files: trial ids and the study name are non-empty, valid UTF-8, free of control
// characters and at most 128 bytes; invalid UTF-8 anywhere in a YAML input is rejected at its line before
// yaml-cpp parses it; a directory named as a study file is reported as a directory, not as missing.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "imualign/core/error.h"
#include "imualign/io/study/study_reader.h"
#include "imualign/io/yaml/yaml_util.h"
#include "io/study_fixture.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::line_containing;
using testing::replace_in_file;

class StudyTextTest : public ::testing::Test {
 protected:
  void SetUp() override { study_ = testing::write_fixture_study(dir_.path()); }

  InputError read_error() {
    try {
      read_study(study_);
    } catch (const InputError& e) {
      EXPECT_FALSE(fs::exists(dir_.path() / "results"));
      return e;
    }
    ADD_FAILURE() << "read_study accepted the study";
    return InputError("no error");
  }

  /// Replaces the id line of trial `id` by `line` and expects an error at that line of study.yaml.
  InputError id_error(const std::string& line, const std::string& id = "T02") {
    const long n = line_containing(study_, "id: " + id);
    testing::replace_line(study_, n, line);
    const InputError e = read_error();
    EXPECT_EQ(e.file(), study_.string());
    EXPECT_EQ(e.line(), n);
    return e;
  }

  testing::TempDir dir_;
  fs::path study_;
};

TEST_F(StudyTextTest, TrialIdsWithCommasAndQuotesAreAccepted) {
  replace_in_file(study_, "id: T01", "id: 'knee, \"left\"'");
  replace_in_file(study_, "id: T02",
                  "id: Kn\xC3\xA9"
                  "e-\xE2\x82\xAC");
  const LoadedStudy loaded = read_study(study_);
  EXPECT_EQ(loaded.study.trials[0].info.id, "knee, \"left\"");
  EXPECT_EQ(loaded.study.trials[1].info.id,
            "Kn\xC3\xA9"
            "e-\xE2\x82\xAC");
}

TEST_F(StudyTextTest, TrialIdWithControlCharacterIsRejected) {
  EXPECT_EQ(id_error("  - id: \"T\\n2\"").message(),
            "trials[1].id: the trial id holds the control character 0x0A (byte 2); control characters are not "
            "allowed");
}

TEST_F(StudyTextTest, TrialIdWithEscapeIsRejected) {
  EXPECT_THAT(id_error("  - id: \"\\e[31mT2\"").message(), HasSubstr("control character 0x1B"));
}

TEST_F(StudyTextTest, TrialIdWithDelIsRejected) {
  EXPECT_THAT(id_error("  - id: \"T\\x7f\"").message(), HasSubstr("control character 0x7F"));
}

TEST_F(StudyTextTest, OverlongTrialIdIsRejected) {
  EXPECT_EQ(id_error("  - id: " + std::string(129, 'x')).message(),
            "trials[1].id: the trial id is 129 bytes long, at most 128 are allowed");
}

TEST_F(StudyTextTest, StudyNameIsRestrictedToo) {
  replace_in_file(study_, "name: fixture", "name: \"fix\\tture\"");
  const InputError e = read_error();
  EXPECT_EQ(e.line(), line_containing(study_, "name:"));
  EXPECT_THAT(e.message(), HasSubstr("name: the study name holds the control character 0x09"));
}

TEST_F(StudyTextTest, InvalidUtf8InStudyYamlNamesTheLine) {
  const long n = line_containing(study_, "id: T03");
  replace_in_file(study_, "id: T03",
                  "id: T\xFF"
                  "3");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), study_.string());
  EXPECT_EQ(e.line(), n);
  EXPECT_THAT(e.message(), HasSubstr("invalid UTF-8 byte 0xFF"));
}

TEST_F(StudyTextTest, InvalidUtf8InSpecimenYamlNamesTheLine) {
  const fs::path specimen = dir_.path() / "specimen.yaml";
  const long n = line_containing(specimen, "tibia:");
  replace_in_file(specimen, "tibia:", "tibia: # \xC0\xAF\n");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), specimen.lexically_normal().string());
  EXPECT_EQ(e.line(), n);
  EXPECT_THAT(e.message(), HasSubstr("invalid UTF-8 byte 0xC0"));
}

TEST_F(StudyTextTest, InvalidUtf8InTrialCsvNamesTheLine) {
  const fs::path csv = dir_.path() / "trials/T02/imu_tibia.csv";
  replace_in_file(csv, "time_s,gyr_x", "time_s,gyr\xE9x");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), csv.lexically_normal().string());
  EXPECT_EQ(e.line(), 1);
  EXPECT_THAT(e.message(), HasSubstr("invalid UTF-8 byte 0xE9"));
}

TEST_F(StudyTextTest, DirectoryAsTrialCsvIsADirectoryNotMissing) {
  fs::remove(dir_.path() / "trials/T02/markers.csv");
  fs::create_directory(dir_.path() / "trials/T02/markers.csv");
  const InputError e = read_error();
  EXPECT_EQ(e.file(), (dir_.path() / "trials/T02/markers.csv").lexically_normal().string());
  EXPECT_EQ(e.line(), 0);
  EXPECT_EQ(e.message(), "is a directory, expected a file");
}

TEST_F(StudyTextTest, DirectoryAsSpecimenIsADirectoryNotMissing) {
  fs::remove(dir_.path() / "specimen.yaml");
  fs::create_directory(dir_.path() / "specimen.yaml");
  const InputError e = read_error();
  EXPECT_EQ(e.message(), "is a directory, expected a file");
}

// Every YAML input (study, specimen, analysis plan, pipeline options, sweep file) goes through YamlDocument.
TEST(YamlUtf8, InvalidByteIsReportedAtItsLineBeforeParsing) {
  try {
    YamlDocument::parse("format: imualign-sweep/1\ngrid:\n  preset: [p\xE2\x82]\n", "sweep.yaml");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "sweep.yaml");
    EXPECT_EQ(e.line(), 3);
    EXPECT_THAT(e.message(), HasSubstr("invalid UTF-8 byte 0xE2"));
  }
  EXPECT_NO_THROW(
      YamlDocument::parse("name: Kn\xC3\xA9"
                          "e\n",
                          "ok.yaml"));
}

}  // namespace
}  // namespace imualign
