#pragma once
// Writes a study folder in the format imualign-study/1 (docs/study-format.md): study.yaml, specimen.yaml,
// trials/<id>/{imu_femur,imu_tibia,markers}.csv, and for a phantom also truth.yaml (docs/phantom.md).
// Units on disk: rad/s, m/s^2, marker and specimen coordinates in mm. Data numbers carry 7 significant digits
// (truth.yaml 9), formatted by fmt, so the same study gives the same bytes on every machine. The folder is
// assembled under a temporary sibling name and renamed into place: it appears complete or not at all.
#include <filesystem>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "imualign/core/study.h"
#include "imualign/simulation/phantom.h"

namespace imualign {

struct StudyWriteOptions {
  /// Replace an existing study folder (one holding study.yaml); default false: an existing non-empty folder is
  /// an InputError.
  bool replace_existing = false;
  /// Comment lines written at the top of study.yaml (without "# ").
  std::vector<std::string> comments;
};

/// Writes the study files. Throws InputError when `folder` exists and may not be replaced, RuntimeFailure on an
/// I/O error (nothing is left behind).
void write_study(const Study& study, const std::filesystem::path& folder, const StudyWriteOptions& options = {});

/// Writes the phantom's study plus truth.yaml (kept out of what `run` reads).
void write_phantom_study(const PhantomStudy& phantom, const std::filesystem::path& folder,
                         const StudyWriteOptions& options = {});

/// Creates `folder` all at once: `fill` writes into a fresh hidden sibling staging folder, renamed into place when
/// it returns; on any exception the staging folder is removed and nothing appears. An existing non-empty `folder`
/// is an InputError unless `replace_existing` and it holds `identifying_file` (then it is replaced).
void write_folder_atomically(const std::filesystem::path& folder,
                             const std::function<void(const std::filesystem::path& staging)>& fill,
                             bool replace_existing, const std::string& identifying_file);
/// write_folder_atomically for (relative path, content) pairs; a replaceable folder holds study.yaml.
void write_files_atomically(const std::filesystem::path& folder,
                            const std::vector<std::pair<std::string, std::string>>& files, bool replace_existing);

/// File contents, for tests and for callers that stage files themselves.
std::string study_yaml_text(const Study& study, const std::vector<std::string>& comments = {});
std::string specimen_yaml_text(const Specimen& specimen);
std::string imu_csv_text(const ImuRecording& imu);
std::string markers_csv_text(const MarkerRecording& markers);
std::string truth_yaml_text(const PhantomTruth& truth);

}  // namespace imualign
