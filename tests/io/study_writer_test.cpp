// The study writer: exact text format, and a write -> read round trip through the study reader.
#include "imualign/io/study/study_writer.h"

#include <cmath>
#include <limits>

#include "imualign/core/error.h"
#include "imualign/io/study/study_reader.h"
#include "support/command.h"
#include "support/matchers.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// 7 significant digits d.dddddd x 10^e round by at most 0.5e-6 x 10^e, i.e. 5e-7 of the largest magnitude.
constexpr double kSevenDigitRel = 5.01e-7;

TEST(StudyWriter, CsvTextHasTheHeaderSevenDigitsAndEmptyGaps) {
  ImuRecording imu;
  imu.time_s = Eigen::Vector2d(0.0, 0.01);
  imu.gyr_rad_s.resize(2, 3);
  imu.acc_m_s2.resize(2, 3);
  imu.gyr_rad_s << 0.123456789, -1.0, 2e-9, 3.0, 4.0, 5.0;
  imu.acc_m_s2 << 9.81, 0.0, -0.5, 1.0, 2.0, 3.0;
  EXPECT_EQ(imu_csv_text(imu),
            "time_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n"
            "0,0.1234568,-1,2e-09,9.81,0,-0.5\n"
            "0.01,3,4,5,1,2,3\n");

  MarkerRecording m;
  m.time_s = Eigen::Vector2d(0.0, 0.01);
  m.names = {"F1"};
  m.positions_in_lab.assign(1, Series3(2, 3));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  m.positions_in_lab[0] << 1.2345678, 0.001, -0.25, nan, nan, nan;
  EXPECT_EQ(markers_csv_text(m), "time_s,F1_x,F1_y,F1_z\n0,1234.568,1,-250\n0.01,,,\n");
}

TEST(StudyWriter, StudyYamlFollowsTheFormat) {
  const PhantomStudy p = simulate_phantom(phantom_preset("hinge"), 1);
  const std::string yaml = study_yaml_text(p.study, {"a comment"});
  EXPECT_THAT(yaml, StartsWith("# a comment\nformat: imualign-study/1\nname: weygers2021-phantom-hinge\n"));
  EXPECT_THAT(yaml, HasSubstr("units: {gyroscope: rad/s, accelerometer: m/s^2, markers: mm}\n"));
  EXPECT_THAT(yaml, HasSubstr("windows: {length: 500, count: 4, offset: 0}\n"));
  EXPECT_THAT(yaml, HasSubstr("models: [hinge_norm, hinge_rotation, two_axes]\npipeline: {}\noutput: results\n"));
  EXPECT_THAT(yaml, HasSubstr("  - id: T18\n    plane: mixed\n    excitation: mixed\n    rom_deg: 110\n"
                              "    imu_femur: trials/T18/imu_femur.csv\n"));
  const std::string specimen = specimen_yaml_text(p.study.specimen);
  EXPECT_THAT(specimen, StartsWith("side: left\nunits: mm\nfemur:\n  landmarks: {FHC: ["));
  EXPECT_THAT(specimen, HasSubstr("  cluster: {T1: ["));
  const std::string truth = truth_yaml_text(p.truth);
  EXPECT_THAT(truth, HasSubstr("format: imualign-phantom-truth/1\npreset: hinge\nseed: 1\n"));
  EXPECT_THAT(truth, HasSubstr("  flexion_axis_in_anat: [1, "));
}

TEST(StudyWriter, WrittenStudyReadsBackWithinTheDigitsWritten) {
  testing::TempDir dir("study_writer");
  const PhantomStudy p = simulate_phantom(phantom_preset("paper"), 7);
  write_phantom_study(p, dir.path() / "study");
  EXPECT_TRUE(fs::exists(dir.path() / "study" / "truth.yaml"));
  const LoadedStudy loaded = read_study(dir.path() / "study" / "study.yaml");
  const Study& s = loaded.study;
  ASSERT_EQ(s.trials.size(), p.study.trials.size());
  EXPECT_EQ(s.name, p.study.name);
  EXPECT_EQ(s.specimen.side, p.study.specimen.side);
  for (std::size_t k = 0; k < s.specimen.femur.landmarks.size(); ++k)
    EXPECT_LT(
        (s.specimen.femur.landmarks[k].position_in_ct - p.study.specimen.femur.landmarks[k].position_in_ct).norm(),
        1e-6);  // mm with 7 digits on coordinates < 1 m: < 1 um
  for (std::size_t i = 0; i < s.trials.size(); i += 5) {
    const Trial& a = s.trials[i];
    const Trial& b = p.study.trials[i];
    EXPECT_EQ(a.info.id, b.info.id);
    EXPECT_EQ(a.info.plane, b.info.plane);
    EXPECT_EQ(a.info.excitation, b.info.excitation);
    ASSERT_EQ(a.imu_femur.gyr_rad_s.rows(), b.imu_femur.gyr_rad_s.rows());
    const double gyro_err = (a.imu_femur.gyr_rad_s - b.imu_femur.gyr_rad_s).cwiseAbs().maxCoeff();
    EXPECT_LE(gyro_err, kSevenDigitRel * b.imu_femur.gyr_rad_s.cwiseAbs().maxCoeff());
    const double acc_err = (a.imu_tibia.acc_m_s2 - b.imu_tibia.acc_m_s2).cwiseAbs().maxCoeff();
    EXPECT_LE(acc_err, kSevenDigitRel * b.imu_tibia.acc_m_s2.cwiseAbs().maxCoeff());
    ASSERT_EQ(a.markers.names, b.markers.names);
    for (std::size_t m = 0; m < a.markers.names.size(); ++m) {
      const Series3& x = a.markers.positions_in_lab[m];
      const Series3& y = b.markers.positions_in_lab[m];
      for (Eigen::Index r = 0; r < x.rows(); ++r) {
        ASSERT_EQ(std::isnan(x(r, 0)), std::isnan(y(r, 0))) << "gap mismatch at row " << r;
        if (!std::isnan(y(r, 0))) {
          ASSERT_LT((x.row(r) - y.row(r)).norm(), 1e-6);
        }
      }
    }
  }
}

TEST(StudyWriter, ExistingFolderIsRefusedUnlessItIsAStudyAndReplacing) {
  testing::TempDir dir("study_writer_replace");
  const PhantomStudy p = simulate_phantom(phantom_preset("hinge"), 2);
  const fs::path out = dir.path() / "s";
  write_phantom_study(p, out);
  EXPECT_THROW(write_phantom_study(p, out), InputError);
  StudyWriteOptions replace;
  replace.replace_existing = true;
  EXPECT_NO_THROW(write_phantom_study(p, out, replace));
  fs::create_directories(dir.path() / "empty");
  EXPECT_NO_THROW(write_phantom_study(p, dir.path() / "empty"));  // an empty folder is filled
  int entries = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) entries += e.is_directory() ? 1 : 100;
  EXPECT_EQ(entries, 2);  // s and empty, no staging or old folders left
}

}  // namespace
}  // namespace imualign
