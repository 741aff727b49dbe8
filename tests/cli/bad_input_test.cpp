// Bad input, as a user meets it: each case breaks one thing in a fresh copy of sample_trials and runs the real
// binary. Every case must exit with the stated code, print one line `imualign: error: ...` naming the problem,
// and leave the study folder exactly as it was (no results, no staging folder). IMUALIGN_FAULT_INJECTION=pipeline
// is set for every run: a problem found only after the pipeline started would exit 3 instead, so every case is
// also proven to be caught before any work is done. docs/reliability.md lists the same cases (checked below).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/stat.h>

#include <fstream>
#include <functional>
#include <sstream>

#include "support/command.h"
#include "support/matchers.h"
#include "support/study_copy.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using testing::replace_text;
using testing::set_csv_field;

constexpr const char* kImu = "trials/T01/imu_femur.csv";
constexpr const char* kImuTibia = "trials/T02/imu_tibia.csv";
constexpr const char* kMarkers = "trials/T01/markers.csv";

struct BadInput {
  std::string id;
  std::string input;  ///< what is wrong, for the table in docs/reliability.md
  std::function<void(const fs::path& study)> breaks;
  int exit_code = 2;
  std::string message;  ///< a fragment of the one error line
  std::string arguments = "run study.yaml";
};

/// Rewrites every time_s of a CSV to i / rate_hz.
void retime(const fs::path& dir, const std::string& relative, double rate_hz) {
  testing::edit_file(dir, relative, [&](std::string& text) {
    std::istringstream in(text);
    std::string line, out;
    std::getline(in, line);
    out = line + "\n";
    long i = 0;
    while (std::getline(in, line)) {
      const std::size_t comma = line.find(',');
      std::ostringstream t;
      t.precision(10);
      t << static_cast<double>(i++) / rate_hz;
      out += t.str() + line.substr(comma) + "\n";
    }
    text = out;
  });
}

/// Negates the given 0-based columns of every data row of a CSV.
void negate_columns(const fs::path& dir, const std::string& relative, const std::vector<int>& columns) {
  testing::edit_file(dir, relative, [&](std::string& text) {
    std::istringstream in(text);
    std::string line, out;
    std::getline(in, line);
    out = line + "\n";
    while (std::getline(in, line)) {
      std::vector<std::string> fields;
      std::stringstream ss(line);
      for (std::string f; std::getline(ss, f, ',');) fields.push_back(f);
      for (int c : columns) {
        std::string& f = fields[static_cast<std::size_t>(c)];
        f = f.front() == '-' ? f.substr(1) : "-" + f;
      }
      for (std::size_t i = 0; i < fields.size(); ++i) out += (i ? "," : "") + fields[i];
      out += "\n";
    }
    text = out;
  });
}

void add_to_study(const fs::path& dir, const std::string& yaml) {
  replace_text(dir, "study.yaml", "trials:\n", yaml + "trials:\n");
}

std::vector<BadInput> cases() {
  std::vector<BadInput> c;
  const auto field = [](const char* file, long line, int column, std::string value) {
    return [=](const fs::path& d) { set_csv_field(d, file, line, column, value); };
  };
  const auto text = [](const char* file, std::string from, std::string to) {
    return [=](const fs::path& d) { replace_text(d, file, from, to); };
  };
  // --- implausible values (physical ranges, docs/reliability.md) ---
  c.push_back({"gyro-1e3", "one gyroscope sample of 1000 rad/s", field(kImu, 900, 1, "1000"), 2,
               "imu_femur.csv:900: column 'gyr_x': angular rate 1000 rad/s is outside the plausible range"});
  c.push_back({"gyro-1e100", "one gyroscope sample of 1e100 rad/s", field(kImu, 900, 2, "1e100"), 2,
               "column 'gyr_y': angular rate 1e+100 rad/s is outside the plausible range"});
  c.push_back({"gyro-1e300", "one gyroscope sample of 1e300 rad/s", field(kImu, 1200, 3, "-1e300"), 2,
               "imu_femur.csv:1200: column 'gyr_z'"});
  c.push_back({"gyro-deg", "gyroscope in deg/s declared as rad/s (values x57)",
               [](const fs::path& d) { set_csv_field(d, kImu, 1500, 1, "85.9"); }, 2, "outside the plausible range of +-4000 deg/s"});
  c.push_back({"acc-1e6", "one accelerometer sample of 1e6 m/s^2", field(kImuTibia, 40, 5, "1e6"), 2,
               "imu_tibia.csv:40: column 'acc_y': acceleration 1e+06 m/s^2 is outside the plausible range of +-32 g"});
  c.push_back({"marker-1e300", "one marker coordinate of 1e300 mm", field(kMarkers, 700, 4, "1e300"), 2,
               "markers.csv:700: column 'F2_x': marker coordinate 1e+297 m is outside the plausible range of +-50 m"});
  c.push_back({"marker-1e9", "one marker coordinate 10^9 mm away", field(kMarkers, 33, 18, "1e9"), 2,
               "markers.csv:33: column 'T3_z'"});
  c.push_back({"landmark-1e300", "a CT landmark at 1e300 mm", text("specimen.yaml", "FHC: [399.9301", "FHC: [1e300"), 2,
               "specimen.yaml:4: femur.landmarks.FHC: coordinate 1e+297 m is outside the plausible range of +-10 m"});
  c.push_back({"pin-1e12", "a CT pin marker at 1e12 mm", text("specimen.yaml", "T2: [-82.14885", "T2: [1e12"), 2,
               "tibia.cluster.T2: coordinate 1e+09 m is outside the plausible range"});
  c.push_back({"rate-100-vs-70", "time column at 100 Hz in a study declaring 70 Hz",
               [](const fs::path& d) {
                 replace_text(d, "study.yaml", "sample_rate_hz: 100", "sample_rate_hz: 70");
                 retime(d, kImu, 100.0);
               },
               2, "imu_femur.csv:3001: time_s: 3000 samples over 29.99 s is 100 Hz, but sample_rate_hz is 70"});
  c.push_back({"rate-1.5pct", "time column at 101.5 Hz in a 100 Hz study", [](const fs::path& d) { retime(d, kImu, 101.5); }, 2,
               "is 101.5 Hz, but sample_rate_hz is 100 (more than 1 % apart"});
  c.push_back({"sync-unknown", "an unknown sync: mode", [](const fs::path& d) { add_to_study(d, "sync: gps\n"); }, 2,
               "study.yaml:12: sync: expected one of hardware, estimate, found 'gps'"});
  c.push_back({"sync-both", "sync: with both an offset and an estimate",
               [](const fs::path& d) { add_to_study(d, "sync: {offset_s: 0.1, estimate: {}}\n"); }, 2,
               "sync: expected exactly one of offset_s or estimate"});
  c.push_back({"sync-estimate-option", "a negative search range for sync: estimate",
               [](const fs::path& d) { add_to_study(d, "sync: {estimate: {max_offset_s: -1}}\n"); }, 2,
               "sync.estimate: max_offset_s must be positive and finite, got -1"});
  c.push_back({"sync-estimate-csv", "sync: estimate for study CSV markers (no own clock)",
               [](const fs::path& d) { add_to_study(d, "sync: estimate\n"); }, 2,
               "trial T01: sync: estimate needs a marker recording with its own time base (C3D or TRC)"});
  c.push_back({"limits-unknown-key", "unknown key in limits:", [](const fs::path& d) { add_to_study(d, "limits: {gyro: 3}\n"); },
               2, "study.yaml:12: unknown key 'gyro'"});
  c.push_back({"limits-negative", "negative limit", [](const fs::path& d) { add_to_study(d, "limits: {markers_m: -1}\n"); }, 2,
               "limits.markers_m: expected a positive number, found -1"});
  c.push_back({"limits-gyro-above-range", "gyroscope_deg_s above the 4000 the models accept",
               [](const fs::path& d) { add_to_study(d, "limits: {gyroscope_deg_s: 8000}\n"); }, 2,
               "limits.gyroscope_deg_s: expected at most 4000 (the physical range the models accept"});
  c.push_back({"limits-policy", "on_implausible not error|gap",
               [](const fs::path& d) { add_to_study(d, "limits: {on_implausible: clamp}\n"); }, 2, "limits.on_implausible"});
  c.push_back({"limits-cluster-fit", "cluster_fit_mm of 0",
               [](const fs::path& d) { add_to_study(d, "limits: {cluster_fit_mm: 0}\n"); }, 2,
               "limits.cluster_fit_mm: expected a positive number, found 0"});
  c.push_back({"limits-alignment-spread", "alignment_spread_deg of 0",
               [](const fs::path& d) { add_to_study(d, "limits: {alignment_spread_deg: 0}\n"); }, 2,
               "limits.alignment_spread_deg: expected a positive number, found 0"});
  c.push_back({"limits-rate-tol", "rate_tolerance of 2 (200 %)",
               [](const fs::path& d) { add_to_study(d, "limits: {rate_tolerance: 2}\n"); }, 2,
               "limits.rate_tolerance: expected a fraction in (0, 0.5), found 2"});
  // --- output location and files named on the command line, all checked before the pipeline ---
  c.push_back({"output-escapes", "study.yaml output: ../../elsewhere", text("study.yaml", "output: results", "output: ../../elsewhere"),
               2, "study.yaml:11: output: expected a folder inside the study folder, found '../../elsewhere'"});
  c.push_back({"output-dot", "study.yaml output: . (the study folder)", text("study.yaml", "output: results", "output: ."), 2,
               "(the study folder itself)"});
  c.push_back({"output-absolute", "study.yaml output: /tmp/x", text("study.yaml", "output: results", "output: /tmp/x"), 2,
               "found the absolute path '/tmp/x'"});
  c.push_back({"output-is-file", "-o names an existing file",
               [](const fs::path& d) { std::ofstream(d / "out.txt") << "x"; }, 2, "out.txt: output exists and is not a folder",
               "run study.yaml -o out.txt"});
  c.push_back({"output-foreign", "-o names a non-empty folder imualign did not write",
               [](const fs::path& d) {
                 fs::create_directories(d / "mine");
                 std::ofstream(d / "mine" / "notes.txt") << "x";
               },
               2, "no run.json): refusing to replace it", "run study.yaml -o mine"});
  c.push_back({"output-study", "-o names the study folder", [](const fs::path&) {}, 2,
               "output: the results folder would replace the study folder", "run study.yaml -o ."});
  c.push_back({"output-parent", "-o names a folder holding the study", [](const fs::path&) {}, 2,
               "would replace the study folder", "run study.yaml -o .."});
  c.push_back({"plan-missing", "--plan names a missing file", [](const fs::path&) {}, 2, "nope.yaml: file not found",
               "run study.yaml --plan nope.yaml"});
  c.push_back({"plan-broken", "--plan file with an unknown key",
               [](const fs::path& d) { std::ofstream(d / "plan.yaml") << "analysis:\n  alpah: 0.01\n"; }, 2,
               "plan.yaml:2: unknown key 'alpah'", "run study.yaml --plan plan.yaml"});
  c.push_back({"paper-values-missing", "--paper-values names a missing file", [](const fs::path&) {}, 2,
               "pv.yaml: file not found", "run study.yaml --paper-values pv.yaml"});
  c.push_back({"analysis-missing", "study.yaml analysis: names a missing file",
               [](const fs::path& d) { add_to_study(d, "analysis: plan.yaml\n"); }, 2, "analysis: file not found: "});
  // --- study.yaml ---
  c.push_back({"study-missing", "study.yaml does not exist", [](const fs::path& d) { fs::remove(d / "study.yaml"); }, 2,
               "study.yaml: file not found"});
  c.push_back({"study-format", "wrong format string", text("study.yaml", "format: imualign-study/1", "format: imualign-study/9"), 2,
               "format: expected 'imualign-study/1', found 'imualign-study/9'"});
  c.push_back({"study-unknown-key", "misspelt top-level key", text("study.yaml", "output: results", "outptu: results"), 2,
               "unknown key 'outptu'; did you mean 'output'?"});
  c.push_back({"study-yaml-syntax", "YAML syntax error", text("study.yaml", "models: [hinge_norm,", "models: [hinge_norm,,{"), 2,
               "study.yaml:9:"});
  c.push_back({"study-rate", "sample_rate_hz: -100", text("study.yaml", "sample_rate_hz: 100", "sample_rate_hz: -100"), 2,
               "sample_rate_hz: expected a positive number, found -100"});
  c.push_back({"study-units", "units.gyroscope: rpm", text("study.yaml", "gyroscope: rad/s", "gyroscope: rpm"), 2,
               "units.gyroscope"});
  c.push_back({"study-model", "unknown model", text("study.yaml", "two_axes]", "two_axis]"), 2, "models"});
  c.push_back({"study-model-twice", "a model listed twice", text("study.yaml", "two_axes]", "hinge_norm]"), 2,
               "models: 'hinge_norm' is listed twice"});
  c.push_back({"study-window-length", "windows.length: 0", text("study.yaml", "length: 500", "length: 0"), 2,
               "windows.length: expected a positive number of samples, found 0"});
  c.push_back({"study-windows-too-long", "windows need more samples than a trial has", text("study.yaml", "count: 4", "count: 7"),
               2, "3000 samples, but windows need offset + count x length = 0 + 7 x 500 = 3500 samples"});
  c.push_back({"study-pipeline-key", "unknown pipeline key", text("study.yaml", "pipeline: {}", "pipeline: {tracker: {}}"), 2,
               "unknown key 'tracker'"});
  c.push_back({"study-no-trials", "empty trial list",
               [](const fs::path& d) {
                 testing::edit_file(d, "study.yaml", [](std::string& t) { t = t.substr(0, t.find("trials:")) + "trials: []\n"; });
               },
               2, "trials: expected a non-empty list of trials"});
  c.push_back({"trial-duplicate-id", "two trials with one id", text("study.yaml", "id: T02", "id: T01"), 2,
               "duplicate trial id 'T01' (first used on line 13)"});
  c.push_back({"trial-plane", "plane: diagonal", text("study.yaml", "plane: vertical", "plane: diagonal"), 2, "plane"});
  c.push_back({"trial-rom", "rom_deg: -60", text("study.yaml", "rom_deg: 60", "rom_deg: -60"), 2,
               "rom_deg: expected a positive range of motion in degrees, at most 180 (a knee flexes through about 160 at "
               "most), found -60"});
  c.push_back({"trial-file-missing", "a trial's IMU file is missing", [](const fs::path& d) { fs::remove(d / kImu); }, 2,
               "imu_femur file not found: "});
  // --- specimen.yaml ---
  c.push_back({"specimen-landmark", "a required landmark is missing", text("specimen.yaml", "FHC:", "FHX:"), 2,
               "femur.landmarks: missing landmark 'FHC'"});
  c.push_back({"specimen-collinear", "collinear tibia pin markers",
               text("specimen.yaml", "T3: [-115.0415, 137.8325, 259.1531]", "T3: [-102.57042, 184.44278, 157.7538]"), 2,
               "tibia.cluster: pin markers are collinear"});
  c.push_back({"specimen-coincident", "coincident femur pin markers",
               text("specimen.yaml", "F1: [213.1359, 123.1682, -104.3239], F2: [224.5499, 90.15724, -42.12004], F3: [175.3534, 90.93732, -75.52719]",
                    "F1: [1, 1, 1], F2: [1, 1, 1.0001], F3: [1.0001, 1, 1]"),
               2, "femur.cluster: pin markers coincide"});
  c.push_back({"specimen-name-reused", "a tibia pin marker named like a femur one", text("specimen.yaml", "T1: [", "F1: ["), 2,
               "marker name 'F1' is also used in femur.cluster"});
  c.push_back({"specimen-side", "side: middle", text("specimen.yaml", "side: left", "side: middle"), 2, "side"});
  c.push_back({"specimen-pins-swapped", "two femur pin markers' CT coordinates swapped (the pins nearly isosceles)",
               text("specimen.yaml", "F1: [213.1359, 123.1682, -104.3239], F2: [224.5499, 90.15724, -42.12004]",
                    "F1: [224.5499, 90.15724, -42.12004], F2: [213.1359, 123.1682, -104.3239]"),
               2, "the femur cluster's markers fit the pin coordinates of specimen.yaml 3.37 times better relabelled"});
  // --- IMU CSV ---
  c.push_back({"imu-gyro-negated", "a gyroscope of the opposite sign (x, y and z negated)",
               [](const fs::path& d) { negate_columns(d, kImu, {1, 2, 3}); }, 2,
               "imu_femur.csv: trial T01: turned by the gyroscope, gravity's direction misses where the accelerometer "
               "finds it 1.82 times as far as it tilts (RMS over 99 lags of 0.5 s), but only 0.274 times with the "
               "gyroscope's sign reversed"});
  c.push_back({"imu-header", "IMU header with a renamed column", text(kImu, "gyr_x", "gyro_x"), 2,
               "imu_femur.csv:1: wrong IMU header"});
  c.push_back({"imu-text", "a word in a number column", field(kImu, 50, 4, "abc"), 2,
               "imu_femur.csv:50: column 'acc_x': expected a number, found 'abc'"});
  c.push_back({"imu-empty-field", "an empty IMU field", field(kImu, 51, 2, ""), 2,
               "imu_femur.csv:51: column 'gyr_y': expected a number, found an empty field or NaN; a sample is complete or, "
               "when dropped, empty in all six channels"});
  c.push_back({"imu-nan", "NaN in an IMU column", field(kImu, 52, 3, "NaN"), 2,
               "imu_femur.csv:52: column 'gyr_z': expected a number, found an empty field or NaN"});
  c.push_back({"imu-inf", "inf in an IMU column", field(kImu, 53, 6, "inf"), 2,
               "imu_femur.csv:53: column 'acc_z': expected a finite number, found 'inf'"});
  c.push_back({"imu-overflow", "1e999 (overflows a double)", field(kImu, 54, 1, "1e999"), 2, "number out of range: '1e999'"});
  c.push_back({"imu-short-row", "an IMU row with a field missing",
               [](const fs::path& d) { replace_text(d, kImu, "\n0.01,", "\n0.01,1,"); replace_text(d, kImu, "\n0.02,", "\n"); }, 2,
               "imu_femur.csv:"});
  c.push_back({"imu-long-row", "an IMU row with an extra field", field(kImu, 60, 6, "1,2"), 2,
               "imu_femur.csv:60: expected 7 comma-separated fields (as in the header), found 8"});
  c.push_back({"imu-time-order", "time going backwards", field(kImu, 100, 0, "0.5"), 2, "imu_femur.csv:100: time_s not strictly increasing"});
  c.push_back({"imu-dropped-sample", "a dropped sample (time jumps by two steps)",
               [](const fs::path& d) {
                 testing::edit_file(d, kImu, [](std::string& t) {
                   const std::size_t a = t.find("\n1.01,");
                   t.erase(a, t.find('\n', a + 1) - a);
                 });
               },
               2, "imu_femur.csv:103: time_s step 0.02 s from line 102 does not match sample_rate_hz 100"});
  c.push_back({"imu-blank-line", "a blank line between rows", text(kImu, "\n0.05,", "\n\n0.05,"), 2,
               "blank line between data rows"});
  c.push_back({"imu-header-only", "an IMU file with no data rows",
               [](const fs::path& d) { testing::edit_file(d, kImu, [](std::string& t) { t = t.substr(0, t.find('\n') + 1); }); }, 2,
               "no data rows after the header"});
  c.push_back({"imu-rows-differ", "tibia IMU file one row shorter",
               [](const fs::path& d) {
                 testing::edit_file(d, "trials/T01/imu_tibia.csv", [](std::string& t) {
                   t.pop_back();
                   t = t.substr(0, t.rfind('\n') + 1);
                 });
               },
               2, "the IMU and marker files of a trial must have the same row count"});
  // --- marker CSV ---
  c.push_back({"markers-column", "a cluster marker's column missing", text(kMarkers, "F2_y", "F9_y"), 2,
               "markers.csv:1: wrong marker header: missing column 'F2_y'"});
  c.push_back({"markers-twice", "a marker column appearing twice", [](const fs::path& d) {
                 replace_text(d, kMarkers, "T3_z\n", "T3_z,F1_x\n");
                 testing::edit_file(d, kMarkers, [](std::string& t) {
                   std::string out;
                   std::istringstream in(t);
                   std::string line;
                   std::getline(in, line);
                   out = line + "\n";
                   while (std::getline(in, line)) out += line + ",0\n";
                   t = out;
                 });
               },
               2, "column 'F1_x' appears twice"});
  c.push_back({"markers-inf", "inf in a marker coordinate", field(kMarkers, 80, 7, "-inf"), 2,
               "markers.csv:80: column 'F3_x': expected a finite number, found '-inf'"});
  c.push_back({"markers-time", "marker time_s out of step with the IMU", field(kMarkers, 300, 0, "2.9861"), 2,
               "markers.csv:300: time_s step"});
  // --- special files, text and size (core/file_read.h, core/text.h, io/tables/csv.h) ---
  c.push_back({"study-dev-zero", "a device as the study file", [](const fs::path&) {}, 2,
               "/dev/zero: is not a regular file (a character device)", "run /dev/zero"});
  c.push_back({"study-fifo", "a FIFO as study.yaml (must not block)",
               [](const fs::path& d) {
                 fs::remove(d / "study.yaml");
                 ::mkfifo((d / "study.yaml").c_str(), 0600);
               },
               2, "study.yaml: is not a regular file (a FIFO)"});
  c.push_back({"study-directory", "a folder named study.yaml",
               [](const fs::path& d) {
                 fs::remove(d / "study.yaml");
                 fs::create_directory(d / "study.yaml");
               },
               2, "study.yaml: is a directory, expected a file"});
  c.push_back({"trial-file-directory", "a folder where a trial CSV is expected",
               [](const fs::path& d) {
                 fs::remove(d / kImu);
                 fs::create_directory(d / kImu);
               },
               2, "imu_femur.csv: is a directory, expected a file"});
  c.push_back({"study-utf8", "an invalid UTF-8 byte in study.yaml", text("study.yaml", "name: weygers", "name: wey\xffgers"), 2,
               "study.yaml:4: invalid UTF-8"});
  c.push_back({"trial-id-control", "a trial id with a control character", text("study.yaml", "id: T01", "id: \"T\\x0101\""), 2,
               "study.yaml:13:"});
  c.push_back({"markers-wide-header", "a marker header with 100,000 extra columns",
               [](const fs::path& d) {
                 testing::edit_file(d, kMarkers, [](std::string& t) {
                   std::string extra;
                   for (int i = 0; i < 100000; ++i) extra += ",x" + std::to_string(i);
                   t.insert(t.find('\n'), extra);
                 });
               },
               2, "markers.csv:1:"});
  c.push_back({"markers-utf8", "an invalid UTF-8 byte in a marker header", text(kMarkers, "F1_x", "F1_\xfex"), 2,
               "markers.csv:1:"});
  c.push_back({"usage-no-study", "run without a study", [](const fs::path&) {}, 1, "study is required", "run"});
  c.push_back({"usage-jobs", "--jobs -1", [](const fs::path&) {}, 1, "--jobs: must be an integer from 0 to 1024, found '-1'",
               "run study.yaml --jobs -1"});
  c.push_back({"usage-option", "an unknown option", [](const fs::path&) {}, 1, "--fast", "run study.yaml --fast"});
  return c;
}

/// A case id as a test name (gtest allows letters, digits and underscores).
std::string test_name(std::string id) {
  for (char& ch : id)
    if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
  return id;
}

class BadInputTest : public ::testing::TestWithParam<BadInput> {};

TEST_P(BadInputTest, ExitsWithOneErrorLineAndWritesNothing) {
  const BadInput& bad = GetParam();
  testing::TempDir dir("bad-input-" + bad.id);
  testing::copy_sample_trials(dir.path());
  bad.breaks(dir.path());
  const auto before = testing::snapshot_tree(dir.path());
  // Run from inside the study folder, as a user would, so the arguments are the ones shown in the docs.
  const fs::path cwd = fs::current_path();
  fs::current_path(dir.path());
  ::setenv("IMUALIGN_FAULT_INJECTION", "pipeline", 1);
  const auto r = testing::run_imualign("-q " + bad.arguments);
  ::unsetenv("IMUALIGN_FAULT_INJECTION");
  fs::current_path(cwd);
  EXPECT_EQ(r.exit_code, bad.exit_code) << r.err;
  EXPECT_THAT(r.err, ::testing::StartsWith("imualign: error: "));
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr(bad.message));
  EXPECT_EQ(testing::snapshot_tree(dir.path()), before) << "the study folder changed";
}

INSTANTIATE_TEST_SUITE_P(Cases, BadInputTest, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<BadInput>& p) { return test_name(p.param.id); });

// The femur and tibia IMU files of one trial swapped: well-formed, in the right units, turning as far as the clusters
// they are paired with, so only the mounting check (pipeline stage) sees it: an error naming the trial, nothing
// written. A study that declares its own fits may scatter (limits.alignment_spread_deg) runs. (T08: with the wrong
// alignment its two accelerometers still find gravity in one half-space, 53 deg apart; swapped files of some other
// trials, T01 and T05, also fail the gravity check at 96 and 90.1 deg.)
TEST(SwappedImuFiles, AreAnErrorOfTheRunUnlessTheStudyAllowsTheSpread) {
  testing::TempDir dir("swapped-imus");
  testing::copy_sample_trials(dir.path());
  const fs::path trial = dir.path() / "trials" / "T08";
  fs::rename(trial / "imu_femur.csv", trial / "swap.csv");
  fs::rename(trial / "imu_tibia.csv", trial / "imu_femur.csv");
  fs::rename(trial / "swap.csv", trial / "imu_tibia.csv");
  const std::string run = "-q run '" + (dir.path() / "study.yaml").string() + "' --no-report";
  auto r = testing::run_imualign(run);
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr("trial T08: the femur IMU's own sensor-to-cluster rotation is "));
  EXPECT_THAT(r.err, ::testing::HasSubstr("(limits.alignment_spread_deg)"));
  EXPECT_FALSE(fs::exists(dir.path() / "results"));
  add_to_study(dir.path(), "limits: {alignment_spread_deg: 180}\n");
  r = testing::run_imualign(run);
  EXPECT_EQ(r.exit_code, 0) << r.err;
}

// Mistakes the pipeline's own checks see (after tracking, so not in the table above, whose runs stop at the
// pipeline's start): each is an error naming the trial and the likely cause, with nothing written.
struct PipelineStageCase {
  std::string id;
  std::function<void(const fs::path& study)> breaks;
  std::string message;
};

class PipelineStageBadInput : public ::testing::TestWithParam<PipelineStageCase> {};

TEST_P(PipelineStageBadInput, IsAnErrorNamingTheTrialAndWritesNothing) {
  const PipelineStageCase& bad = GetParam();
  testing::TempDir dir("pipeline-stage-" + bad.id);
  testing::copy_sample_trials(dir.path());
  bad.breaks(dir.path());
  const auto r = testing::run_imualign("-q run '" + (dir.path() / "study.yaml").string() + "' --no-report");
  EXPECT_EQ(r.exit_code, 2) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr(bad.message));
  EXPECT_FALSE(fs::exists(dir.path() / "results"));
}

std::vector<PipelineStageCase> pipeline_stage_cases() {
  const auto text = [](const char* file, std::string from, std::string to) {
    return [=](const fs::path& d) { replace_text(d, file, from, to); };
  };
  const auto swap = [](const char* a, const char* b) {
    return [=](const fs::path& d) {
      replace_text(d, "specimen.yaml", std::string(a) + ":", "SWAP:");
      replace_text(d, "specimen.yaml", std::string(b) + ":", std::string(a) + ":");
      replace_text(d, "specimen.yaml", "SWAP:", std::string(b) + ":");
    };
  };
  return {
      {"side-wrong", text("specimen.yaml", "side: left", "side: right"),
       "trial T01: the knee's flexion from the markers (Grood & Suntay, through the specimen's landmarks) runs from "
       "-62 to -3 deg (5th to 95th percentile) and its axial rotation is -2 deg (median): a knee flexes the other "
       "way; check `side:` (right here)"},
      {"femur-condyles-swapped", swap("FMCC", "FLCC"),
       "the femur's frame is turned half a turn about its long axis, so flexion runs backwards; check that the "
       "femur's medial and lateral condyle centres (FMCC, FLCC) are not swapped"},
      {"tibia-condyles-swapped", swap("TMCC", "TLCC"),
       "axial rotation is -177 deg (median): the tibia's frame is turned half a turn about its long axis against the "
       "femur's; check that the tibia's medial and lateral condyle centres (TMCC, TLCC) are not swapped"},
      {"accelerometer-negated", [](const fs::path& d) { negate_columns(d, "trials/T04/imu_tibia.csv", {4, 5, 6}); },
       "trial T04: in the lab frame (each sample turned by its cluster's pose and the sensor-to-cluster alignment), "
       "the femur and tibia accelerometers find gravity 179.9 deg apart"},
  };
}

INSTANTIATE_TEST_SUITE_P(Cases, PipelineStageBadInput, ::testing::ValuesIn(pipeline_stage_cases()),
                         [](const ::testing::TestParamInfo<PipelineStageCase>& p) {
                           return test_name(p.param.id);
                         });

/// One row of the table in docs/reliability.md.
std::string table_row(const BadInput& b) {
  std::string message = b.message;
  for (std::size_t at = 0; (at = message.find('|', at)) != std::string::npos; at += 2) message.replace(at, 1, "\\|");
  return "| " + b.id + " | " + b.input + " | `imualign " + b.arguments + "` | " + std::to_string(b.exit_code) + " | `" +
         message + "` |";
}

TEST(BadInputDocs, ReliabilityMdListsEveryCase) {
  const std::vector<BadInput> all = cases();
  EXPECT_GE(all.size(), 60u);
  const std::string doc = testing::read_text(testing::source_path("docs/reliability.md"));
  std::string expected;
  for (const BadInput& b : all) {
    expected += table_row(b) + "\n";
    EXPECT_NE(doc.find(table_row(b) + "\n"), std::string::npos) << "docs/reliability.md lacks the row\n" << table_row(b);
  }
  if (::testing::Test::HasFailure()) std::cout << "Rows for docs/reliability.md:\n" << expected;
}

}  // namespace
}  // namespace imualign
