// IS2B reader: field-level round trips through libmatio (MAT v5 and v7.3) and every bad-input case on synthetic
// .mat files written here with matio directly.
#include "imualign/formats/is2b.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <matio.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <optional>

#include "imualign/core/error.h"
#include "support/command.h"
#include "support/matchers.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;
using testing::TempDir;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// mm -> m is one multiplication by 0.001: a relative rounding error of at most one ulp.
constexpr double kMmToMRelTol = 1e-15;
constexpr int kSamples = 6;

// ---- a tiny tree of MATLAB values, written with matio ----
struct Node {
  std::string name;
  bool is_struct = false;
  Eigen::MatrixXd value;
  bool single = false;  // write as MAT_C_SINGLE instead of double
  std::vector<Node> children;

  Node* child(const std::string& n) {
    for (Node& c : children)
      if (c.name == n) return &c;
    return nullptr;
  }
};

Node leaf(const std::string& name, Eigen::MatrixXd v) {
  return Node{name, false, std::move(v), false, {}};
}
Node branch(const std::string& name, std::vector<Node> children) {
  return Node{name, true, {}, false, std::move(children)};
}

matvar_t* to_matvar(const Node& n) {
  if (n.is_struct) {
    std::vector<const char*> names;
    for (const Node& c : n.children) names.push_back(c.name.c_str());
    names.push_back(nullptr);
    const std::size_t dims[2] = {1, 1};
    matvar_t* s = Mat_VarCreateStruct2(n.name.c_str(), 2, dims, names.data());
    for (const Node& c : n.children) Mat_VarSetStructFieldByName(s, c.name.c_str(), 0, to_matvar(c));
    return s;
  }
  std::size_t dims[2] = {static_cast<std::size_t>(n.value.rows()), static_cast<std::size_t>(n.value.cols())};
  if (n.single) {
    Eigen::MatrixXf f = n.value.cast<float>();
    return Mat_VarCreate(n.name.c_str(), MAT_C_SINGLE, MAT_T_SINGLE, 2, dims, f.data(), 0);
  }
  Eigen::MatrixXd d = n.value;
  return Mat_VarCreate(n.name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, d.data(), 0);
}

void write_mat(const fs::path& path, const std::vector<Node>& vars, mat_ft version = MAT_FT_MAT5,
               matio_compression compression = MAT_COMPRESSION_NONE) {
  mat_t* mat = Mat_CreateVer(path.string().c_str(), nullptr, version);
  ASSERT_NE(mat, nullptr);
  for (const Node& v : vars) {
    matvar_t* m = to_matvar(v);
    EXPECT_EQ(Mat_VarWrite(mat, m, compression), 0);
    Mat_VarFree(m);
  }
  Mat_Close(mat);
}

Eigen::MatrixXd ramp(int rows, int cols, double start) {
  Eigen::MatrixXd m(rows, cols);
  for (int j = 0; j < cols; ++j)
    for (int i = 0; i < rows; ++i) m(i, j) = start + i + 0.5 * j;
  return m;
}

std::vector<Node> good_trial() {
  auto imu_bone = [](double base, bool fs) {
    std::vector<Node> c;
    int k = 0;
    for (const char* n : {"Gyr_X", "Gyr_Y", "Gyr_Z", "Acc_X", "Acc_Y", "Acc_Z"})
      c.push_back(leaf(n, ramp(kSamples, 1, base + 10 * k++)));
    if (fs) c.push_back(leaf("fs", Eigen::MatrixXd::Constant(1, 1, 100.0)));
    return c;
  };
  auto traj_bone = [](double base, const char* landmark) {
    std::vector<Node> o;
    for (int k = 1; k <= 4; ++k) o.push_back(leaf("O" + std::to_string(k), ramp(kSamples, 3, base + 100 * k)));
    return branch("", {branch("o", o), branch("a", {leaf(landmark, ramp(kSamples, 3, base + 1000))})});
  };
  Node traj_femur = traj_bone(0, "FHC");
  traj_femur.name = "femur";
  Node traj_tibia = traj_bone(5000, "TAC");
  traj_tibia.name = "tibia";
  return {branch("imu", {branch("femur", imu_bone(0.0, true)), branch("tibia", imu_bone(1.0, false))}),
          branch("traj", {traj_femur, traj_tibia}),
          branch("kin", {leaf("flexion_dh", ramp(kSamples, 1, 5.0)), leaf("rotation", ramp(kSamples, 1, -3.0)),
                         leaf("abduction", ramp(kSamples, 1, 1.0))})};
}

Node* at(std::vector<Node>& vars, const std::vector<std::string>& path) {
  Node* n = nullptr;
  for (Node& v : vars)
    if (v.name == path[0]) n = &v;
  for (std::size_t i = 1; n && i < path.size(); ++i) n = n->child(path[i]);
  return n;
}

void remove_at(std::vector<Node>& vars, const std::vector<std::string>& path) {
  std::vector<std::string> parent(path.begin(), path.end() - 1);
  auto& list = parent.empty() ? vars : at(vars, parent)->children;
  std::erase_if(list, [&](const Node& n) { return n.name == path.back(); });
}

class Is2bFiles : public ::testing::Test {
 protected:
  TempDir dir_{"is2b"};
  fs::path trial_path(const std::string& name = "V_30_s_110.mat") const { return dir_.path() / name; }

  /// Writes the good trial after `edit` and returns the reader's error message ("" when it reads).
  std::string error_of(const std::function<void(std::vector<Node>&)>& edit,
                       const std::string& name = "V_30_s_110.mat") {
    std::vector<Node> vars = good_trial();
    edit(vars);
    write_mat(trial_path(name), vars);
    try {
      (void)read_is2b_trial(trial_path(name));
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
};

TEST_F(Is2bFiles, ReadsEveryFieldOfASyntheticTrialInSiUnits) {
  std::vector<Node> vars = good_trial();
  at(vars, {"traj", "femur", "o", "O2"})->value(3, 1) = kNaN;  // a gap in one coordinate
  write_mat(trial_path(), vars);
  const Is2bTrial t = read_is2b_trial(trial_path());
  EXPECT_EQ(t.name.stem, "V_30_s_110");
  EXPECT_EQ(t.samples, kSamples);
  EXPECT_EQ(t.sample_rate_hz, 100.0);
  EXPECT_TRUE(std::isnan(t.tibia_imu.fs_hz));  // absent, as in the dataset
  EXPECT_EQ(t.femur_imu.gyr_rad_s(2, 0), 2.0);
  EXPECT_EQ(t.femur_imu.gyr_rad_s(2, 2), 22.0);
  EXPECT_EQ(t.femur_imu.acc_m_s2(0, 0), 30.0);
  EXPECT_EQ(t.tibia_imu.acc_m_s2(5, 2), 1.0 + 50 + 5);
  ASSERT_EQ(t.femur_traj.markers.size(), 4u);
  EXPECT_EQ(t.femur_traj.markers[3].name, "O4");
  EXPECT_NEAR(t.femur_traj.markers[0].position_m(1, 2), (100 + 1 + 1.0) * 1e-3, kMmToMRelTol);
  for (int c = 0; c < 3; ++c) EXPECT_TRUE(std::isnan(t.femur_traj.markers[1].position_m(3, c))) << c;
  ASSERT_EQ(t.tibia_traj.landmarks.size(), 1u);
  EXPECT_EQ(t.tibia_traj.landmarks[0].name, "TAC");
  EXPECT_NEAR(t.tibia_traj.landmarks[0].position_m(0, 0), 6.0, 6.0 * kMmToMRelTol);
  EXPECT_EQ(t.kin.flexion_deg[4], 9.0);
  EXPECT_EQ(t.kin.rotation_deg[0], -3.0);
  EXPECT_EQ(t.kin.abduction_deg[1], 2.0);
  EXPECT_EQ(t.kin.third_angle_field, "abduction");
  EXPECT_TRUE(t.warnings.empty());
}

TEST_F(Is2bFiles, WriterRoundTripsInMat5AndMat73) {
  for (MatVersion version : {MatVersion::mat5, MatVersion::mat73}) {
    if (version == MatVersion::mat73 && !mat73_supported()) continue;
    SCOPED_TRACE(version == MatVersion::mat5 ? "MAT v5" : "MAT v7.3");
    Is2bTrial t;
    t.name = parse_is2b_trial_name("M_15_f_60");
    t.samples = kSamples;
    t.sample_rate_hz = 100.0;
    t.femur_imu = {100.0, ramp(kSamples, 3, 0.25), ramp(kSamples, 3, -9.5)};
    t.tibia_imu = {100.0, ramp(kSamples, 3, 0.5), ramp(kSamples, 3, 9.5)};
    for (auto* b : {&t.femur_traj, &t.tibia_traj})
      for (int k = 1; k <= 3; ++k)
        b->markers.push_back({"O" + std::to_string(k), Series3(ramp(kSamples, 3, 0.01 * k))});
    t.femur_traj.markers[0].position_m(2, 1) = kNaN;
    t.kin.flexion_deg = ramp(kSamples, 1, 1.0).col(0);
    t.kin.rotation_deg = ramp(kSamples, 1, 2.0).col(0);
    t.kin.abduction_deg = ramp(kSamples, 1, 3.0).col(0);
    const fs::path path = dir_.path() / "M_15_f_60.mat";
    write_is2b_trial(path, t, nullptr, version);
    const Is2bTrial back = read_is2b_trial(path);
    EXPECT_EQ(back.name.duration_s, 15);
    EXPECT_EQ(back.femur_imu.gyr_rad_s, t.femur_imu.gyr_rad_s);  // doubles stored as doubles: exact
    EXPECT_EQ(back.tibia_imu.acc_m_s2, t.tibia_imu.acc_m_s2);
    EXPECT_EQ(back.kin.abduction_deg, t.kin.abduction_deg);
    EXPECT_TRUE(std::isnan(back.femur_traj.markers[0].position_m(2, 0)));
    EXPECT_NEAR(back.tibia_traj.markers[2].position_m(4, 2), t.tibia_traj.markers[2].position_m(4, 2), 1e-17);

    Is2bCt ct;
    ct.femur.landmarks = {{"FHC", {0.1, 0.2, 0.3}}, {"FMCC", {0.01, 0, 0}}};
    ct.femur.markers = {{"O1", {1, 0, 0}}, {"O2", {0, 1, 0}}, {"O3", {0, 0, 1}}};
    ct.tibia = ct.femur;
    write_is2b_ct(dir_.path() / "ct.mat", ct, version);
    const Is2bCt ct_back = read_is2b_ct(dir_.path() / "ct.mat");
    ASSERT_EQ(ct_back.femur.landmarks.size(), 2u);
    EXPECT_EQ(ct_back.femur.landmarks[1].name, "FMCC");
    EXPECT_NEAR(ct_back.tibia.landmarks[0].position_in_ct.z(), 0.3, 0.3 * kMmToMRelTol);
    EXPECT_EQ(ct_back.tibia.markers[2].position_in_ct, Eigen::Vector3d(0, 0, 1));

    Is2bAlign align;
    align.femur_wxyz = Eigen::Vector4d(0.5, 0.5, -0.5, 0.5);
    write_is2b_align(dir_.path() / "align.mat", align, version);
    EXPECT_EQ(read_is2b_align(dir_.path() / "align.mat").femur_wxyz, align.femur_wxyz);
  }
}

TEST(Is2bName, ParsesPlaneDurationExcitationRom) {
  const Is2bTrialName n = parse_is2b_trial_name("some/folder/H_120_m_60.mat");
  EXPECT_EQ(n.stem, "H_120_m_60");
  EXPECT_EQ(n.plane, MovementPlane::horizontal);
  EXPECT_EQ(n.duration_s, 120);
  EXPECT_EQ(n.excitation, Excitation::mixed);
  EXPECT_EQ(n.rom_deg, 60);
  EXPECT_EQ(is2b_trial_stem(n.plane, n.duration_s, n.excitation, n.rom_deg), "H_120_m_60");
  EXPECT_EQ(parse_is2b_trial_name("V_30_s_110").plane, MovementPlane::vertical);
}

TEST(Is2bName, RefusesNamesThatDoNotParse) {
  const std::pair<const char*, const char*> bad[] = {{"X_30_s_110.mat", "plane 'X'"},
                                                     {"v_30_s_110.mat", "plane 'v'"},
                                                     {"V_30_q_110.mat", "excitation 'q'"},
                                                     {"V_30_s.mat", "3 '_'-separated parts"},
                                                     {"V_030_s_110.mat", "duration '030'"},
                                                     {"V_30_s_abc.mat", "range of motion 'abc'"},
                                                     {"V_30_s_180.mat", "range of motion '180'"},
                                                     {"V_Fun_FemFix_rot.mat", "functional-movement"},
                                                     {"ct2.mat", "1 '_'-separated parts"}};
  for (const auto& [name, why] : bad) {
    try {
      (void)parse_is2b_trial_name(name);
      ADD_FAILURE() << name << " parsed";
    } catch (const InputError& e) {
      EXPECT_EQ(e.file(), name);
      EXPECT_THAT(e.message(), HasSubstr("not an IS2B trial name"));
      EXPECT_THAT(e.message(), HasSubstr(why)) << name;
    }
  }
}

TEST_F(Is2bFiles, MissingStructNamesItAndWhatTheFileDefines) {
  EXPECT_EQ(error_of([](auto& v) { remove_at(v, {"kin"}); }),
            "V_30_s_110.mat: missing struct 'kin' (the file defines: imu, traj)");
}

TEST_F(Is2bFiles, MissingFieldNamesItsPath) {
  EXPECT_THAT(error_of([](auto& v) {
                remove_at(v, {"imu", "femur", "Gyr_X"});
              }),
              HasSubstr("V_30_s_110.mat: imu.femur.Gyr_X: missing field (the struct imu.femur has: Gyr_Y"));
  EXPECT_THAT(error_of([](auto& v) {
                remove_at(v, {"traj", "tibia", "o", "O3"});
              }),
              HasSubstr("traj.tibia.o.O3: missing field"));
  EXPECT_THAT(error_of([](auto& v) {
                remove_at(v, {"imu", "femur", "fs"});
              }),
              HasSubstr("imu.femur.fs: missing field"));
  EXPECT_THAT(error_of([](auto& v) { remove_at(v, {"kin", "abduction"}); }), HasSubstr("kin.abduction: missing field"));
}

TEST_F(Is2bFiles, WrongShapeSaysExpectedAndFound) {
  EXPECT_EQ(error_of([](auto& v) {
              at(v, {"imu", "femur", "Gyr_X"})->value = ramp(3, 2, 0);
            }),
            "V_30_s_110.mat: imu.femur.Gyr_X: expected a double N x 1 vector, found 3 x 2");
  EXPECT_EQ(error_of([](auto& v) {
              at(v, {"traj", "femur", "o", "O1"})->value = ramp(kSamples, 2, 0);
            }),
            "V_30_s_110.mat: traj.femur.o.O1: expected a double N x 3 array (mm), found 6 x 2");
  EXPECT_THAT(error_of([](auto& v) {
                at(v, {"imu", "femur", "fs"})->value = ramp(1, 2, 100);
              }),
              HasSubstr("imu.femur.fs: expected a double scalar (sample rate, Hz), found 1 x 2"));
  EXPECT_THAT(error_of([](auto& v) {
                at(v, {"imu", "tibia", "Acc_Z"})->value = ramp(kSamples - 1, 1, 0);
              }),
              HasSubstr("imu.tibia.Acc_Z: 5 samples, but imu.tibia.Gyr_X has 6"));
}

TEST_F(Is2bFiles, WrongClassSaysWhatWasFound) {
  EXPECT_EQ(error_of([](auto& v) {
              at(v, {"imu", "femur", "Gyr_Y"})->single = true;
            }),
            "V_30_s_110.mat: imu.femur.Gyr_Y: expected a double N x 1 vector, found a 6 x 1 single array");
  EXPECT_EQ(error_of([](auto& v) { *at(v, {"kin"}) = leaf("kin", ramp(1, 1, 0)); }),
            "V_30_s_110.mat: kin: expected a 1 x 1 struct, found 1 x 1");
  EXPECT_EQ(error_of([](auto& v) {
              *at(v, {"imu", "tibia"}) = leaf("tibia", ramp(2, 2, 0));
            }),
            "V_30_s_110.mat: imu.tibia: expected a 1 x 1 struct, found 2 x 2");
}

TEST_F(Is2bFiles, NanPolicyImuRefusedMarkersGapsKinAllowedInfRefused) {
  EXPECT_EQ(error_of([](auto& v) {
              at(v, {"imu", "tibia", "Gyr_Z"})->value(2, 0) = kNaN;
            }),
            "V_30_s_110.mat: imu.tibia.Gyr_Z: row 3: expected a finite number, found nan (gaps are not allowed in IMU "
            "data)");
  EXPECT_EQ(error_of([](auto& v) { at(v, {"kin", "rotation"})->value(1, 0) = kNaN; }), "");
  EXPECT_THAT(error_of([](auto& v) {
                at(v, {"traj", "tibia", "o", "O2"})->value(0, 2) = std::numeric_limits<double>::infinity();
              }),
              HasSubstr("traj.tibia.o.O2: row 1: expected a finite number or NaN (a gap), found inf"));
  EXPECT_THAT(error_of([](auto& v) {
                at(v, {"imu", "femur", "fs"})->value(0, 0) = 0.0;
              }),
              HasSubstr("imu.femur.fs: expected a positive sample rate in Hz, found 0"));
}

TEST_F(Is2bFiles, StreamLengthsWithinTwoSamplesAreTruncatedBeyondRefused) {
  std::vector<Node> vars = good_trial();
  for (const char* f : {"flexion_dh", "rotation", "abduction"}) at(vars, {"kin", f})->value = ramp(kSamples - 2, 1, 0);
  write_mat(trial_path(), vars);
  const Is2bTrial t = read_is2b_trial(trial_path());
  EXPECT_EQ(t.samples, kSamples - 2);
  EXPECT_EQ(t.femur_imu.gyr_rad_s.rows(), kSamples - 2);
  ASSERT_EQ(t.warnings.size(), 1u);
  EXPECT_THAT(t.warnings[0], HasSubstr("truncated to 4"));
  EXPECT_THAT(error_of([](auto& v) {
                for (const char* f : {"flexion_dh", "rotation", "abduction"})
                  at(v, {"kin", f})->value = ramp(kSamples - 3, 1, 0);
              }),
              HasSubstr("imu.femur: 6 samples, but kin has 3: more than 2 samples apart"));
}

TEST_F(Is2bFiles, AdductionIsReadAsMinusAbduction) {
  std::vector<Node> vars = good_trial();
  at(vars, {"kin", "abduction"})->name = "adduction";
  write_mat(trial_path(), vars);
  const Is2bTrial t = read_is2b_trial(trial_path());
  EXPECT_EQ(t.kin.third_angle_field, "adduction");
  EXPECT_EQ(t.kin.abduction_deg[0], -1.0);
}

TEST_F(Is2bFiles, UnparsableTrialNameIsRefusedBeforeOpening) {
  EXPECT_THAT(error_of([](auto&) {}, "V_30_x_110.mat"),
              HasSubstr("V_30_x_110.mat: not an IS2B trial name: excitation 'x'"));
}

TEST_F(Is2bFiles, TruncatedAndForeignFilesAreInputErrors) {
  for (mat_ft version : {MAT_FT_MAT5, MAT_FT_MAT73}) {
    if (version == MAT_FT_MAT73 && !mat73_supported()) continue;
    write_mat(trial_path(), good_trial(), version);
    const auto size = fs::file_size(trial_path());
    for (std::uintmax_t keep : {size / 2, size - 9, std::uintmax_t{300}, std::uintmax_t{100}}) {
      write_mat(trial_path(), good_trial(), version);
      fs::resize_file(trial_path(), keep);
      try {
        (void)read_is2b_trial(trial_path());
        ADD_FAILURE() << (version == MAT_FT_MAT5 ? "MAT5" : "MAT73") << " truncated to " << keep << " of " << size
                      << " bytes read without error";
      } catch (const InputError& e) {
        EXPECT_EQ(e.file(), "V_30_s_110.mat") << e.what();
      }
    }
  }
  { std::ofstream(trial_path()) << std::string(200, 'x'); }
  EXPECT_THROW((void)read_is2b_trial(trial_path()), InputError);
  { std::ofstream(trial_path()) << "short"; }
  try {
    (void)read_is2b_trial(trial_path());
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_THAT(e.message(), HasSubstr("shorter than the 128-byte MAT header"));
  }
  fs::remove(trial_path());
  EXPECT_THAT([&] { (void)read_is2b_trial(trial_path()); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("file not found")));
}

// ---- found by the STO/IS2B review (sto-is2b-review): each failed before its fix ----------------------------------

TEST_F(Is2bFiles, CompressedV5ReadsAndADamagedByteInItIsAnInputError) {
  // MATLAB's `save` writes compressed v5 (v7) by default. libmatio inflates only what it needs and never checks
  // zlib's checksum: one flipped byte gave wrong IMU numbers without an error.
  write_mat(trial_path(), good_trial(), MAT_FT_MAT5, MAT_COMPRESSION_ZLIB);
  const Is2bTrial good = read_is2b_trial(trial_path());
  EXPECT_EQ(good.femur_imu.gyr_rad_s(2, 2), 22.0);
  EXPECT_EQ(good.kin.flexion_deg[4], 9.0);
  std::string bytes;
  {
    std::ifstream in(trial_path(), std::ios::binary);
    bytes.assign(std::istreambuf_iterator<char>(in), {});
  }
  // The first variable's tag is at byte 128; its zlib stream follows the 8-byte tag.
  constexpr std::size_t kFirstStream = 128 + 8;
  ASSERT_GT(bytes.size(), kFirstStream + 64);
  long silently_wrong = 0, refused = 0;
  for (std::size_t at_byte = kFirstStream; at_byte < bytes.size(); at_byte += 7) {
    std::string damaged = bytes;
    damaged[at_byte] = static_cast<char>(damaged[at_byte] ^ 0x5a);
    { std::ofstream(trial_path(), std::ios::binary) << damaged; }
    try {
      const Is2bTrial t = read_is2b_trial(trial_path());
      // Read without an error: then every number must be the original's.
      const bool same = t.femur_imu.gyr_rad_s == good.femur_imu.gyr_rad_s &&
                        t.tibia_imu.acc_m_s2 == good.tibia_imu.acc_m_s2 &&
                        t.kin.rotation_deg == good.kin.rotation_deg &&
                        t.femur_traj.markers[0].position_m == good.femur_traj.markers[0].position_m;
      if (!same) ++silently_wrong;
      EXPECT_TRUE(same) << "byte " << at_byte << " flipped: read without error, numbers changed";
    } catch (const InputError& e) {
      ++refused;
      EXPECT_EQ(e.file(), "V_30_s_110.mat") << e.what();
    }
  }
  EXPECT_EQ(silently_wrong, 0);
  EXPECT_GT(refused, 0);
  // A damaged byte inside the stream names the variable's byte offset and zlib's verdict.
  std::string damaged = bytes;
  damaged[kFirstStream + 40] = static_cast<char>(damaged[kFirstStream + 40] ^ 0x5a);
  { std::ofstream(trial_path(), std::ios::binary) << damaged; }
  EXPECT_THAT([&] { (void)read_is2b_trial(trial_path()); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("byte 128: compressed variable is damaged")));
}

TEST_F(Is2bFiles, SampleRateOutsideThePlausibleRangeIsRefused) {
  // Before: any positive fs was taken, so the sample period (0.01 s) stored as fs made every time 10^4 times too long.
  EXPECT_THAT(error_of([](auto& v) {
                at(v, {"imu", "femur", "fs"})->value(0, 0) = 0.01;
              }),
              HasSubstr("imu.femur.fs: 0.01 Hz is not a plausible IMU sample rate"));
  EXPECT_THAT(error_of([](auto& v) {
                at(v, {"imu", "femur", "fs"})->value(0, 0) = 1e6;
              }),
              HasSubstr("imu.femur.fs: 1000000 Hz is not a plausible IMU sample rate"));
  EXPECT_EQ(error_of([](auto& v) { at(v, {"imu", "femur", "fs"})->value(0, 0) = 60.0; }), "");
}

TEST_F(Is2bFiles, CtAndAlignFieldErrors) {
  std::vector<Node> ct{branch(
      "CT", {branch("femur", {branch("a", {leaf("FHC", ramp(1, 2, 0))}), branch("o", {leaf("O1", ramp(1, 3, 0))})}),
             branch("tibia", {})})};
  write_mat(dir_.path() / "ct.mat", ct);
  EXPECT_THAT([&] { (void)read_is2b_ct(dir_.path() / "ct.mat"); },
              ::testing::ThrowsMessage<InputError>(HasSubstr(
                  "ct.mat: CT.femur.a.FHC: expected a double vector of 3 or more elements (mm), found 1 x 2")));
  at(ct, {"CT", "femur", "a", "FHC"})->value = ramp(1, 4, 0);  // 4 elements: first three taken
  write_mat(dir_.path() / "ct.mat", ct);
  EXPECT_THAT([&] { (void)read_is2b_ct(dir_.path() / "ct.mat"); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("CT.femur.o.O2: missing field")));
  std::vector<Node> align{branch("align", {leaf("femur", ramp(1, 4, 0)), leaf("tibia", ramp(1, 4, 0))})};
  write_mat(dir_.path() / "align.mat", align);
  EXPECT_THAT([&] { (void)read_is2b_align(dir_.path() / "align.mat"); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("align.femur: expected a unit quaternion")));
}

}  // namespace
}  // namespace imualign

namespace imualign {
namespace {

// A damaged MAT v7.3 file found by fuzzing tests/fuzz/fuzz_is2b.cpp (an HDF5 file with mutated bytes): reading it
// in-process segfaults inside libhdf5 (H5HG_read under Mat_VarRead). The forked probe turns that into an InputError.
// A damaged MAT v5 file found by fuzzing in the STO/IS2B review (a mutation of a small uncompressed trial): its header
// declares a struct array of enormous dimensions without fields, and the reader's check of the declared sizes looped
// over its elements (stopped after 10 minutes). A struct without fields now counts as no data.
TEST(Is2bDamagedV5, StructArrayWithoutFieldsIsRefusedPromptly) {
  TempDir dir("is2b_damaged");
  const fs::path path = dir.path() / "V_30_s_110.mat";
  fs::copy_file(testing::source_path("tests/formats/fixtures/damaged_v5_nested_struct_arrays_hang.mat"), path);
  const auto start = std::chrono::steady_clock::now();
  EXPECT_THROW((void)read_is2b_trial(path), InputError);
  // Refused in well under a second on an idle machine; 30 s leaves room for a loaded one and a sanitizer build.
  constexpr double kMaxSeconds = 30.0;
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), kMaxSeconds);
}

TEST(Is2bDamagedV73, HdfCrashBecomesAnInputError) {
  if (!mat73_supported()) GTEST_SKIP() << "libmatio without HDF5";
  TempDir dir("is2b_damaged");
  const fs::path path = dir.path() / "V_30_s_110.mat";
  fs::copy_file(testing::source_path("tests/formats/fixtures/damaged_v73_hdf5_segfault.mat"), path);
  EXPECT_THAT([&] { (void)read_is2b_trial(path); },
              ::testing::ThrowsMessage<InputError>(HasSubstr("crashed (signal")));
}

}  // namespace
}  // namespace imualign
