#pragma once
// Reads and validates a study folder in the format imualign-study/1 (docs/study-format.md): study.yaml,
// the specimen file and every trial's CSV files, converting all values to SI units. Reading never writes.
// Every problem is an InputError naming the file and line (YAML node mark, 1-based CSV line) and what was
// expected.
#include <array>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "imualign/core/study.h"
#include "imualign/io/study/plausibility.h"
#include "imualign/pipeline/pipeline_options.h"
#include "imualign/stats/analysis_plan.h"

namespace imualign {

/// The format string required in study.yaml.
inline constexpr const char* kStudyFormat = "imualign-study/1";

/// Units of the files as declared in study.yaml / specimen.yaml.
struct StudyUnits {
  std::string gyroscope = "rad/s";        ///< rad/s | deg/s
  std::string accelerometer = "m/s^2";    ///< m/s^2 | g (g = 9.80665 m/s^2)
  std::string markers = "mm";             ///< mm | m
  std::string specimen = "mm";            ///< mm | m
};

/// Where a trial came from: paths as written in study.yaml, resolved against the study folder.
struct TrialSource {
  std::filesystem::path imu_femur;
  std::filesystem::path imu_tibia;
  std::filesystem::path markers;
  long line = 0;  ///< line of the trial's entry in study.yaml
};

/// Gaps of one marker in one trial (a gap sample has no usable x, y, z).
struct MarkerGaps {
  std::string name;
  int gap_samples = 0;  ///< samples without the marker
  int gap_runs = 0;     ///< maximal runs of consecutive gap samples
  int longest_gap = 0;  ///< samples in the longest run
};

/// One trial file as read: what `imualign check` shows per file of a trial in another format than the study CSV.
struct FileInventory {
  std::string role;      ///< imu_femur, imu_tibia or markers
  std::string file;      ///< as named in messages (relative to the study folder)
  std::string format;    ///< csv, c3d, trc, xsens, apdm, sto
  double rate_hz = 0.0;  ///< the file's own rate (0 when it gives none)
  double duration_s = 0.0;
  std::string contents;  ///< sensor and channels, or the markers used of the file's labels
  long gaps = 0;         ///< dropped IMU samples, or gap frames over the markers used
  /// What the file's reader warned of (a rate or frame count the data overrule, a value read as a gap, no
  /// PacketCounter, ...): printed by `imualign check` and `imualign run`, and kept in run.json.
  std::vector<std::string> warnings;
};

struct TrialInventory {
  int samples = 0;
  double duration_s = 0.0;          ///< samples / sample_rate_hz
  std::vector<MarkerGaps> markers;  ///< cluster markers, femur then tibia, in specimen order
  int implausible_imu_samples = 0;     ///< gyroscope/accelerometer triples made gaps (limits.on_implausible: gap)
  int implausible_marker_samples = 0;  ///< marker positions made gaps (limits.on_implausible: gap)
  int trimmed_samples = 0;  ///< samples past the common span of files of other formats, dropped
  /// How two IMU files of other formats were paired (formats/imu_pairing.h, in words); "" otherwise.
  std::string imu_pairing;
  long imu_leading_samples_dropped = 0;  ///< samples before the first common sample (femur's + tibia's), dropped
  std::string formats;      ///< formats of imu_femur, imu_tibia, markers
  std::vector<FileInventory> files;  ///< per file, for trials with a file in another format than the study CSV
  std::string sync;         ///< how markers and IMUs were synchronised, in words
  std::string sync_mode = "hardware";  ///< hardware, offset or estimate (study.yaml `sync:`)
  double sync_offset_s = 0.0;          ///< marker time = IMU time + sync_offset_s (0 for hardware)
  double sync_peak_correlation = std::numeric_limits<double>::quiet_NaN();  ///< estimate: correlation at the offset
  double sync_second_peak_correlation = std::numeric_limits<double>::quiet_NaN();  ///< estimate: next best peak
  /// The figures the plausibility checks judged (docs/reliability.md, "Physical limits"), femur then tibia; NaN
  /// where not computed (no markers, too little motion or tilt, no accelerometer).
  std::array<double, 2> cluster_fit_mm{kNoFigure, kNoFigure};  ///< median rigid-fit RMS of the pin cluster
  std::array<double, 2> acc_median_m_s2{kNoFigure, kNoFigure};  ///< median |acceleration|
  std::array<double, 2> gyro_tilt_ratio{kNoFigure, kNoFigure};  ///< gyroscope turn over accelerometer tilt
  std::array<double, 2> gyro_gravity_misfit{kNoFigure, kNoFigure};  ///< gravity turned by the gyroscope: miss / tilt
  std::array<double, 2> gyro_gravity_misfit_reversed{kNoFigure, kNoFigure};  ///< the same, the gyroscope's sign reversed
  static constexpr double kNoFigure = std::numeric_limits<double>::quiet_NaN();
};

struct LoadedStudy {
  Study study;
  PipelineOptions pipeline;
  StudyUnits units;
  PlausibilityLimits limits;            ///< physical ranges (study.yaml `limits:`, else the defaults)
  std::filesystem::path study_file;     ///< the study.yaml given
  std::filesystem::path root;           ///< folder of study.yaml; every path of the study is relative to it
  std::filesystem::path specimen_file;  ///< resolved specimen path
  std::filesystem::path output_dir;     ///< root / output; not created by reading
  stats::AnalysisPlan analysis_plan;    ///< the study's `analysis:` plan, or the paper's plan when absent
  std::filesystem::path analysis_plan_file;  ///< resolved `analysis:` path; empty for the paper's plan
  std::vector<TrialSource> sources;     ///< one per trial, same order as study.trials
  std::vector<TrialInventory> inventory;  ///< one per trial, same order as study.trials
};

/// Reads and validates the whole study (all CSV files). Throws InputError on the first problem.
LoadedStudy read_study(const std::filesystem::path& study_yaml);
/// The same with study.yaml's text given: as if `text` were the content of `study_yaml`, whose folder is the
/// study's root (the specimen and trial files are read from there).
LoadedStudy parse_study(const std::string& text, const std::filesystem::path& study_yaml);

/// Reads and validates a specimen file on its own (units mm | m, converted to metres).
Specimen read_specimen(const std::filesystem::path& specimen_yaml, const std::string& display_name = {});
/// The same from the specimen file's text; `file` names it in messages.
Specimen parse_specimen(const std::string& text, const std::string& file);

/// Smallest accepted point_spread_ratio (geometry/rigid_registration.h: second over first singular value of the
/// centred CT pin-marker coordinates) of a cluster. Below it the markers lie within 5% of their spread from one
/// line: on a ~50 mm cluster that is ~2.5 mm, a few times the CT marker noise (0.5-1 mm), so the rotation about
/// that line would be tracked to tens of degrees at best.
inline constexpr double kMinClusterSpreadRatio = 0.05;
/// RMS distance of the pin markers from their centroid (metres) below which they count as coincident:
/// 1 mm is about the CT marker noise.
inline constexpr double kMinClusterSpread_m = 1e-3;

}  // namespace imualign
