#pragma once
// Shared by the libFuzzer harnesses of tests/fuzz: the one rule of a reader under fuzzing (a bad input is an
// InputError or a RuntimeFailure; anything else escaping, or a sanitizer report, is a finding), and a reduced
// copy of sample_trials/ in a temporary folder for the harnesses that need a study on disk.
#include <unistd.h>

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <system_error>
#include <vector>

#include "imualign/core/error.h"

namespace imualign::fuzz {

/// Runs `read`; only the two documented exception types are swallowed. std::bad_alloc, std::out_of_range, a
/// yaml-cpp exception or any other type escapes, and libFuzzer reports it as a crash with its reproducer.
template <class Read>
void expect_only_input_errors(Read&& read) {
  try {
    read();
  } catch (const InputError&) {
  } catch (const RuntimeFailure&) {
  }
}

inline std::string_view as_text(const std::uint8_t* data, std::size_t size) {
  return {reinterpret_cast<const char*>(data), size};
}

/// The project's source folder: $IMUALIGN_SOURCE_DIR, else the one this harness was built from.
inline std::filesystem::path source_dir() {
  const char* env = std::getenv("IMUALIGN_SOURCE_DIR");
  return env && *env ? std::filesystem::path(env) : std::filesystem::path(IMUALIGN_SOURCE_DIR);
}

inline std::string read_file(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream out;
  out << in.rdbuf();
  return out.str();
}

inline void write_file(const std::filesystem::path& path, std::string_view text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(text.data(), static_cast<std::streamsize>(text.size()));
}

/// The header and the first `rows` data rows of a CSV text.
inline std::string first_rows(const std::string& csv, std::size_t rows) {
  std::size_t pos = 0;
  for (std::size_t line = 0; line <= rows && pos != std::string::npos; ++line) {
    pos = csv.find('\n', pos);
    if (pos != std::string::npos) ++pos;
  }
  return pos == std::string::npos ? csv : csv.substr(0, pos);
}

/// A study of sample_trials/ cut down so that one read + pipeline run takes milliseconds: trials T01 (vertical)
/// and T07 (horizontal), their first `rows` samples, windows of `window_length` samples, in a fresh temporary
/// folder that lives as long as the harness process.
struct ReducedStudy {
  std::filesystem::path root;
  std::filesystem::path study_yaml;
  std::vector<std::filesystem::path> csv_files;  ///< absolute paths of the trial CSVs, T01 then T07
  std::vector<std::string> csv_texts;            ///< their original content
};

/// Removes a folder when the harness process exits normally (a crash leaves it for inspection).
struct RemoveAtExit {
  std::filesystem::path folder;
  ~RemoveAtExit() {
    std::error_code ec;
    std::filesystem::remove_all(folder, ec);
  }
};

inline ReducedStudy make_reduced_study(std::size_t rows, int window_length, int window_count) {
  namespace fs = std::filesystem;
  const fs::path sample = source_dir() / "sample_trials";
  ReducedStudy s;
  std::string pattern = (fs::temp_directory_path() / "imualign-fuzz-XXXXXX").string();
  if (::mkdtemp(pattern.data()) == nullptr) std::abort();
  s.root = pattern;
  s.study_yaml = s.root / "study.yaml";
  fs::copy_file(sample / "specimen.yaml", s.root / "specimen.yaml");
  std::string trials;
  for (const char* id : {"T01", "T07"}) {
    const std::string plane = std::string(id) == "T01" ? "vertical" : "horizontal";
    trials += "  - {id: " + std::string(id) + ", plane: " + plane +
              ", excitation: slow, rom_deg: 60, imu_femur: trials/" + id + "/imu_femur.csv, imu_tibia: trials/" + id +
              "/imu_tibia.csv, markers: trials/" + id + "/markers.csv}\n";
    fs::create_directories(s.root / "trials" / id);
    for (const char* file : {"imu_femur.csv", "imu_tibia.csv", "markers.csv"}) {
      const fs::path target = s.root / "trials" / id / file;
      s.csv_texts.push_back(first_rows(read_file(sample / "trials" / id / file), rows));
      s.csv_files.push_back(target);
      write_file(target, s.csv_texts.back());
    }
  }
  write_file(s.study_yaml,
             "format: imualign-study/1\nname: fuzz\nspecimen: specimen.yaml\nsample_rate_hz: 100\n"
             "units: {gyroscope: rad/s, accelerometer: m/s^2, markers: mm}\n"
             "windows: {length: " +
                 std::to_string(window_length) + ", count: " + std::to_string(window_count) +
                 ", offset: 0}\n"
                 "models: [hinge_norm, hinge_rotation, two_axes]\npipeline: {}\noutput: results\n"
                 "trials:\n" +
                 trials);
  return s;
}

}  // namespace imualign::fuzz
