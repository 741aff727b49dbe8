#pragma once
// The IS2B dataset as a whole (docs/formats/is2b.md): a folder of trial .mat files plus ct.mat and align.mat,
// imported into an imualign-study/1 folder (`imualign import is2b`), and the phantom written in that layout
// (`imualign simulate --layout is2b`). The per-file readers and writers are formats/is2b.h.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "imualign/core/study.h"
#include "imualign/formats/is2b.h"
#include "imualign/geometry/cluster_tracking.h"
#include "imualign/simulation/phantom.h"

namespace imualign {

struct Is2bDataset {
  std::filesystem::path root;
  std::vector<Is2bTrial> trials;  ///< in design order: plane V, H, M; excitation s, f, m; RoM; duration
  Is2bCt ct;
  Is2bAlign align;
};

/// Reads DATASET_DIR: ct.mat and align.mat (each exactly once), and every other *.mat file as a trial, searched in
/// the folder and its immediate subfolders (the Figshare download unpacks one folder per item). A .mat file whose
/// name does not parse as a trial is an InputError (no file is skipped silently). At least one trial.
Is2bDataset read_is2b_dataset(const std::filesystem::path& dataset_dir, const Is2bOptions& options = {});

struct Is2bImportOptions {
  Side side = Side::left;  ///< the IS2B specimen is a left leg (Weygers et al. 2021, Section 2.1); not in the files
  WindowSpec windows;      ///< written to study.yaml; default the paper's 4 x 500 samples from sample 0
  std::string name;        ///< study name; default the dataset folder's name
  bool replace_existing = false;
  TrackingOptions tracking;  ///< cluster tracking for the reference-kinematics comparison
};

/// The study of a dataset (SI units). Trial ids are the trial stems; femur pin markers O<k> become F<k>, tibia
/// T<k>; the specimen cluster holds the markers of ct.mat (every one must have a trajectory in every trial).
Study study_from_is2b(const Is2bDataset& dataset, const Is2bImportOptions& options);

/// Per trial: the dataset's reference kinematics against imualign's Grood & Suntay angles from the tracked clusters
/// and the CT landmarks (geometry/joint_angles.h), as reference - imualign, degrees.
struct AngleDifference {
  double rms_deg = 0.0;
  double mean_deg = 0.0;
  double max_abs_deg = 0.0;
};
struct Is2bKinematicsComparison {
  std::string trial;
  long samples = 0;
  long compared = 0;          ///< samples with both clusters tracked and all three reference angles finite
  AngleDifference flexion;    ///< kin.flexion_dh - flexion
  AngleDifference rotation;   ///< kin.rotation - external rotation (= -internal)
  AngleDifference abduction;  ///< kin.abduction - abduction (= -adduction)
};
std::vector<Is2bKinematicsComparison> compare_reference_kinematics(const Is2bDataset& dataset, const Study& study,
                                                                   const TrackingOptions& tracking = {});

struct Is2bImportSummary {
  Study study;
  std::vector<Is2bKinematicsComparison> comparison;
  std::vector<std::string> warnings;
};

/// Writes OUT: study.yaml, specimen.yaml, trials/<id>/{imu_femur,imu_tibia,markers,reference_kinematics}.csv and
/// import-report.md, all at once (nothing on error). OUT must be absent or empty unless replace_existing and it
/// holds a study.yaml.
Is2bImportSummary import_is2b(const std::filesystem::path& dataset_dir, const std::filesystem::path& out,
                              const Is2bImportOptions& options = {}, const Is2bOptions& reader = {});

/// Text of reference_kinematics.csv (time_s, flexion_deg, rotation_deg, abduction_deg; 7 significant digits, NaN
/// as an empty field) and of import-report.md.
std::string reference_kinematics_csv_text(const Is2bTrial& trial);
std::string is2b_import_report_text(const Is2bDataset& dataset, const Is2bImportSummary& summary);

/// Writes the phantom (its truth.config and truth.seed) as an IS2B dataset folder: <plane>_<duration>_<exc>_<rom>.mat
/// per trial, ct.mat, align.mat, and truth.yaml (not part of IS2B; the phantom's truth). kin holds the Grood & Suntay
/// angles of the noise-free anatomical frames. Atomic like write_study; a replaceable folder holds ct.mat.
void write_is2b_phantom(const PhantomStudy& phantom, const std::filesystem::path& folder, MatVersion version,
                        bool replace_existing);

}  // namespace imualign
