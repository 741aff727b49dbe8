#pragma once
// A tiny valid study folder (3 trials x 600 samples of analytic signals) written into a temporary directory,
// for tests that then break it in one way. Header-only: shared by tests/io and tests/cli.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <Eigen/Core>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace imualign::testing {

namespace fs = std::filesystem;

/// A fresh directory under the system temp dir, removed with everything in it on destruction.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    const std::string name = info ? fmt::format("{}.{}", info->test_suite_name(), info->name()) : "imualign";
    std::random_device rd;
    path_ = fs::temp_directory_path() / fmt::format("imualign-{}-{}-{:08x}", name, ::getpid(), rd());
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

struct StudyFixtureOptions {
  int trials = 3;
  int samples = 600;
  double sample_rate_hz = 100.0;
  std::string gyroscope_unit = "rad/s";      // rad/s | deg/s
  std::string accelerometer_unit = "m/s^2";  // m/s^2 | g
  std::string marker_unit = "mm";            // mm | m
  std::string specimen_unit = "mm";          // mm | m
  bool extra_marker_columns = false;  ///< add an unused marker and a text column to every markers.csv
};

constexpr double kFixturePi = 3.14159265358979323846;
constexpr double kFixtureG = 9.80665;

/// SI truth of the fixture's gyroscope (rad/s) of trial `trial`, bone 0 femur / 1 tibia, at time t.
inline Eigen::Vector3d fixture_gyr(int trial, int bone, double t) {
  const double w = 2.0 * kFixturePi * (0.5 + 0.1 * trial);
  return {0.8 * std::sin(w * t) + 0.1 * bone, 0.3 * std::cos(w * t), -0.2 + 0.05 * trial};
}
/// SI truth of the fixture's accelerometer (m/s^2).
inline Eigen::Vector3d fixture_acc(int trial, int bone, double t) {
  return {0.5 * std::sin(3.0 * t + trial), 0.2 * bone - 0.1, 9.81 + 0.3 * std::cos(2.0 * t)};
}

struct FixtureMarker {
  std::string name;
  Eigen::Vector3d position_in_ct_m;
};
/// The pin markers of the fixture specimen (CT frame, metres), femur F1..F3 then tibia T1..T3.
inline std::vector<FixtureMarker> fixture_cluster() {
  return {{"F1", {0.030, 0.040, 0.150}}, {"F2", {0.080, 0.045, 0.160}}, {"F3", {0.050, 0.090, 0.140}},
          {"T1", {0.020, 0.050, -0.120}}, {"T2", {0.070, 0.040, -0.110}}, {"T3", {0.045, 0.095, -0.130}}};
}
/// SI truth (metres, lab frame) of marker `m` (index into fixture_cluster()) at time t.
inline Eigen::Vector3d fixture_marker(int trial, int m, double t) {
  const Eigen::Vector3d offset(0.5 + 0.01 * std::sin(t + trial), 0.2, 0.9 + 0.02 * std::cos(0.5 * t));
  return fixture_cluster()[static_cast<std::size_t>(m)].position_in_ct_m + offset + 0.001 * m * Eigen::Vector3d::Ones();
}
/// Marker samples left out of the fixture: F2 of every trial, samples 100..104 as empty fields, 300 as NaN.
inline bool fixture_gap(int m, int sample) { return m == 1 && ((sample >= 100 && sample <= 104) || sample == 300); }

inline std::string fixture_trial_id(int trial) { return fmt::format("T{:02d}", trial + 1); }

inline void write_text(const fs::path& path, const std::string& text) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary);
  out << text;
  ASSERT_TRUE(out.good()) << "cannot write " << path;
}

inline std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Writes the fixture study into dir and returns the path of its study.yaml.
inline fs::path write_fixture_study(const fs::path& dir, const StudyFixtureOptions& o = {}) {
  const double gyr_scale = o.gyroscope_unit == "deg/s" ? 180.0 / kFixturePi : 1.0;
  const double acc_scale = o.accelerometer_unit == "g" ? 1.0 / kFixtureG : 1.0;
  const double marker_scale = o.marker_unit == "mm" ? 1000.0 : 1.0;
  const double specimen_scale = o.specimen_unit == "mm" ? 1000.0 : 1.0;
  const auto cluster = fixture_cluster();

  std::string study = fmt::format(
      "format: imualign-study/1\n"
      "name: fixture\n"
      "specimen: specimen.yaml\n"
      "sample_rate_hz: {}\n"
      "units: {{gyroscope: {}, accelerometer: {}, markers: {}}}\n"
      "windows: {{length: 100, count: 4, offset: 50}}\n"
      "models: [hinge_norm, hinge_rotation, two_axes]\n"
      "pipeline:\n"
      "  tracking: {{max_gap_samples: 10, interpolation: cubic}}\n"
      "output: results\n"
      "trials:\n",
      o.sample_rate_hz, o.gyroscope_unit, o.accelerometer_unit, o.marker_unit);
  const char* planes[] = {"vertical", "horizontal", "mixed"};
  const char* excitations[] = {"slow", "fast", "mixed"};
  for (int k = 0; k < o.trials; ++k) {
    const std::string id = fixture_trial_id(k);
    study += fmt::format(
        "  - id: {0}\n"
        "    plane: {1}\n"
        "    excitation: {2}\n"
        "    rom_deg: {3}\n"
        "    imu_femur: trials/{0}/imu_femur.csv\n"
        "    imu_tibia: trials/{0}/imu_tibia.csv\n"
        "    markers: trials/{0}/markers.csv\n",
        id, planes[k % 3], excitations[k % 3], k % 2 == 0 ? 60 : 110);
  }
  write_text(dir / "study.yaml", study);

  const auto point = [&](const Eigen::Vector3d& p_m) {
    const Eigen::Vector3d p = p_m * specimen_scale;
    return fmt::format("[{:.9g}, {:.9g}, {:.9g}]", p.x(), p.y(), p.z());
  };
  std::string specimen = fmt::format(
      "side: left\n"
      "units: {}\n"
      "femur:\n"
      "  landmarks: {{FHC: {}, FMCC: {}, FLCC: {}, EXTRA: {}}}\n"
      "  cluster:\n",
      o.specimen_unit, point({0.0, 0.0, 0.42}), point({-0.025, 0.0, 0.0}), point({0.025, 0.0, 0.0}),
      point({0.0, 0.01, 0.2}));
  for (int m = 0; m < 3; ++m) specimen += fmt::format("    {}: {}\n", cluster[m].name, point(cluster[m].position_in_ct_m));
  specimen += fmt::format(
      "tibia:\n"
      "  landmarks: {{TMCC: {}, TLCC: {}, TAC: {}}}\n"
      "  cluster:\n",
      point({-0.025, 0.0, -0.01}), point({0.025, 0.0, -0.01}), point({0.0, 0.0, -0.39}));
  for (int m = 3; m < 6; ++m) specimen += fmt::format("    {}: {}\n", cluster[m].name, point(cluster[m].position_in_ct_m));
  write_text(dir / "specimen.yaml", specimen);

  for (int k = 0; k < o.trials; ++k) {
    const fs::path trial_dir = dir / "trials" / fixture_trial_id(k);
    for (int bone = 0; bone < 2; ++bone) {
      std::string csv = "time_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
      for (int i = 0; i < o.samples; ++i) {
        const double t = i / o.sample_rate_hz;
        const Eigen::Vector3d g = fixture_gyr(k, bone, t) * gyr_scale;
        const Eigen::Vector3d a = fixture_acc(k, bone, t) * acc_scale;
        csv += fmt::format("{:.9g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g},{:.12g}\n", t, g.x(), g.y(), g.z(), a.x(),
                           a.y(), a.z());
      }
      write_text(trial_dir / (bone == 0 ? "imu_femur.csv" : "imu_tibia.csv"), csv);
    }
    std::string csv = "time_s";
    for (const auto& m : cluster) csv += fmt::format(",{0}_x,{0}_y,{0}_z", m.name);
    if (o.extra_marker_columns) csv += ",X9_x,X9_y,X9_z,label";
    csv += "\n";
    for (int i = 0; i < o.samples; ++i) {
      const double t = i / o.sample_rate_hz;
      csv += fmt::format("{:.9g}", t);
      for (int m = 0; m < static_cast<int>(cluster.size()); ++m) {
        if (fixture_gap(m, i)) {
          csv += i == 300 ? ",NaN,NaN,NaN" : ",,,";
          continue;
        }
        const Eigen::Vector3d p = fixture_marker(k, m, t) * marker_scale;
        csv += fmt::format(",{:.12g},{:.12g},{:.12g}", p.x(), p.y(), p.z());
      }
      if (o.extra_marker_columns) csv += ",1,,x,not-a-number";
      csv += "\n";
    }
    write_text(trial_dir / "markers.csv", csv);
  }
  return dir / "study.yaml";
}

/// Replaces the first occurrence of `from` in a file; fails the test when it is absent.
inline void replace_in_file(const fs::path& path, const std::string& from, const std::string& to) {
  std::string text = read_text(path);
  const auto pos = text.find(from);
  ASSERT_NE(pos, std::string::npos) << "'" << from << "' not in " << path;
  text.replace(pos, from.size(), to);
  write_text(path, text);
}

/// 1-based line of the first line containing `needle` (0 when absent).
inline long line_containing(const fs::path& path, const std::string& needle, long from_line = 1) {
  std::istringstream in(read_text(path));
  std::string line;
  for (long n = 1; std::getline(in, line); ++n)
    if (n >= from_line && line.find(needle) != std::string::npos) return n;
  return 0;
}

/// Replaces 1-based line `n` of a file by `text` (no newline).
inline void replace_line(const fs::path& path, long n, const std::string& text) {
  std::istringstream in(read_text(path));
  std::string out, line;
  long k = 1;
  bool found = false;
  for (; std::getline(in, line); ++k) {
    if (k == n) line = text, found = true;
    out += line + "\n";
  }
  ASSERT_TRUE(found) << path << " has no line " << n;
  write_text(path, out);
}

/// Every file and folder under dir with its size and modification time: equal snapshots mean nothing was written.
inline std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> snapshot(const fs::path& dir) {
  std::map<std::string, std::pair<std::uintmax_t, fs::file_time_type>> files;
  for (const auto& e : fs::recursive_directory_iterator(dir))
    files[e.path().string()] = {e.is_regular_file() ? e.file_size() : 0, e.last_write_time()};
  return files;
}

}  // namespace imualign::testing
