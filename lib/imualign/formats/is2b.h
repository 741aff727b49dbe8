#pragma once
// The IS2B knee dataset (Weygers et al., Sci Data 8:208, 2021; layout in docs/formats/is2b.md) -> project types.
// Three kinds of MATLAB file, read with libmatio (MAT v5, and v7.3 when matio was built with HDF5):
//  * a trial `<plane>_<duration>_<excitation>_<rom>.mat` with structs imu, traj, kin;
//  * `ct.mat` with struct CT (landmarks and pin markers in the CT frame);
//  * `align.mat` with struct align (one averaged sensor-to-cluster quaternion per bone).
// The format's own words (imu, traj, kin, CT, O1..O4, Gyr_X) stay here. Units are converted at this edge:
// marker and landmark coordinates mm -> m; gyroscope rad/s and accelerometer m/s^2 as stored; angles stay degrees.
// Every problem is an InputError(file, 0, "<field path>: <what was expected, what was found>").
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "imualign/core/series.h"
#include "imualign/core/study.h"

namespace imualign {

/// Factors read from a trial file name `<P>_<D>_<E>_<R>[.mat]`: P in {V, H, M} (vertical, horizontal, mixed plane),
/// D the duration in whole seconds (1-3600), E in {s, f, m} (slow, fast, mixed excitation), R the range of motion in
/// whole degrees (1-179). Case-sensitive, as in the dataset; anything else does not parse.
struct Is2bTrialName {
  std::string stem;  ///< the name without ".mat", e.g. "V_30_s_110"
  MovementPlane plane = MovementPlane::vertical;
  int duration_s = 0;
  Excitation excitation = Excitation::slow;
  int rom_deg = 0;
};

/// Parses a trial file name (a path's file name is taken). Throws InputError(file_name, 0, ...) saying which part
/// did not parse and what is expected.
Is2bTrialName parse_is2b_trial_name(const std::string& file_name);
/// The canonical file stem of a trial, the inverse of parse_is2b_trial_name: "V_30_s_110".
std::string is2b_trial_stem(MovementPlane plane, int duration_s, Excitation excitation, int rom_deg);

/// A named trajectory (marker or landmark) in the optical frame, metres; NaN rows are gaps.
struct Is2bTrajectory {
  std::string name;  ///< as in the file: "O1", "FHC"
  Series3 position_m;
};

struct Is2bImu {
  double fs_hz = 0.0;  ///< imu.<bone>.fs; NaN when the field is absent (the dataset stores it for the femur)
  Series3 gyr_rad_s;   ///< Gyr_X, Gyr_Y, Gyr_Z
  Series3 acc_m_s2;    ///< Acc_X, Acc_Y, Acc_Z
};

struct Is2bBoneTrajectories {
  std::vector<Is2bTrajectory> markers;    ///< traj.<bone>.o: O1, O2, O3 required, O4.. optional, in order
  std::vector<Is2bTrajectory> landmarks;  ///< traj.<bone>.a: every N x 3 field, in file order (may be empty)
};

/// kin: the dataset's reference knee kinematics, degrees, as stored (its own sign conventions).
struct Is2bKinematics {
  Eigen::VectorXd flexion_deg;    ///< kin.flexion_dh
  Eigen::VectorXd rotation_deg;   ///< kin.rotation (external rotation per the companion script)
  Eigen::VectorXd abduction_deg;  ///< kin.abduction, or minus kin.adduction when only that name is present
  std::string third_angle_field;  ///< "abduction" or "adduction": which field was read
};

struct Is2bTrial {
  std::string source;  ///< the file as named in messages
  Is2bTrialName name;
  double sample_rate_hz = 0.0;  ///< imu.femur.fs
  Is2bImu femur_imu;
  Is2bImu tibia_imu;
  Is2bBoneTrajectories femur_traj;
  Is2bBoneTrajectories tibia_traj;
  Is2bKinematics kin;
  long samples = 0;  ///< common length: every stream truncated to the shortest (see warnings)
  std::vector<std::string> warnings;
};

/// One bone of ct.mat: CT.<bone>.a landmarks and CT.<bone>.o pin markers, CT frame, metres (first 3 elements).
struct Is2bCtBone {
  std::vector<NamedPoint> landmarks;  ///< every field of CT.<bone>.a, in file order
  std::vector<NamedPoint> markers;    ///< CT.<bone>.o: O1, O2, O3 required, O4.. optional, in order
};

struct Is2bCt {
  std::string source;
  Is2bCtBone femur;
  Is2bCtBone tibia;
};

/// align.mat: align.femur, align.tibia, each one quaternion (w, x, y, z; the Aerospace Toolbox order) of the
/// averaged sensor-to-cluster rotation. Which way it maps (cluster_from_sensor or its inverse) is not stated by
/// the dataset; imualign does not use it for alignment (it estimates its own), only reports it.
struct Is2bAlign {
  std::string source;
  Eigen::Vector4d femur_wxyz = Eigen::Vector4d(1, 0, 0, 0);
  Eigen::Vector4d tibia_wxyz = Eigen::Vector4d(1, 0, 0, 0);
};

/// Limits of the IS2B reader.
struct Is2bOptions {
  /// Largest sample-count difference between the streams of a trial (imu, traj, kin) that is truncated to the
  /// shortest with a warning; default 2 (the dataset's streams differ by 0-2 samples). More is an InputError.
  long max_length_mismatch = 2;
  void validate() const;
};

/// Reads one trial file. NaN policy: IMU fields and fs must be finite; marker and landmark trajectories may hold
/// NaN (gaps: a row with any NaN becomes NaN in all three coordinates); kin angles may hold NaN (not compared).
Is2bTrial read_is2b_trial(const std::filesystem::path& path, const Is2bOptions& options = {},
                          const std::string& display_name = {});
/// Reads ct.mat; every coordinate must be finite.
Is2bCt read_is2b_ct(const std::filesystem::path& path, const std::string& display_name = {});
/// Reads align.mat; each quaternion must be 4 finite numbers with norm within 1e-3 of 1.
Is2bAlign read_is2b_align(const std::filesystem::path& path, const std::string& display_name = {});

/// MAT file versions the writer can produce.
enum class MatVersion { mat5, mat73 };
/// True when this libmatio can create MAT v7.3 (HDF5) files.
bool mat73_supported();

/// Writers of the same layout (used by `imualign simulate --layout is2b` and the tests). Throw RuntimeFailure on an
/// I/O error. The trial writer needs equal lengths; kin.femur.I/J/K and kin.tibia.i/j/k are written when given.
struct Is2bKinFrames {
  Series3 femur_i, femur_j, femur_k;  ///< unit base vectors of the femur anatomical frame in the optical frame
  Series3 tibia_i, tibia_j, tibia_k;
};
void write_is2b_trial(const std::filesystem::path& path, const Is2bTrial& trial, const Is2bKinFrames* frames,
                      MatVersion version);
void write_is2b_ct(const std::filesystem::path& path, const Is2bCt& ct, MatVersion version);
void write_is2b_align(const std::filesystem::path& path, const Is2bAlign& align, MatVersion version);

}  // namespace imualign
