#pragma once
// A study in memory: specimen, protocol and synchronised recordings, in SI units
// (metres, rad/s, m/s^2, seconds). io/ reads and writes it; simulation/ produces it; nothing here sees files.
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "imualign/core/series.h"

namespace imualign {

enum class Side { left, right };
enum class MovementPlane { vertical, horizontal, mixed };
enum class Excitation { slow, fast, mixed };
enum class Bone { femur, tibia };
/// The alignment models of the paper (Sections 2.4, 2.5) plus the batch optimum of the two-axes criterion, and
/// knee_2dof (beyond the paper: flexion + axial rotation, models/knee_2dof.h; opt-in through `models:`).
enum class ModelKind { hinge_norm, hinge_rotation, two_axes, two_axes_pca, knee_2dof };
/// The models a study runs when it lists none: the paper's three (Eq. (2), Eq. (3), two-axes).
std::vector<ModelKind> paper_models();
/// True for the models of Weygers et al. 2021 and the batch two-axes optimum; false for the models beyond it.
bool is_paper_model(ModelKind v);

std::string to_string(Side v);
std::string to_string(MovementPlane v);
std::string to_string(Excitation v);
std::string to_string(Bone v);
std::string to_string(ModelKind v);
/// Parsers return nullopt for an unknown spelling; callers report where it came from.
std::optional<Side> parse_side(const std::string& s);
std::optional<MovementPlane> parse_plane(const std::string& s);
std::optional<Excitation> parse_excitation(const std::string& s);
std::optional<ModelKind> parse_model(const std::string& s);

struct NamedPoint {
  std::string name;
  Eigen::Vector3d position_in_ct;  ///< metres, CT frame
};

/// One bone of the specimen in CT coordinates: anatomical landmarks and the pin-marker cluster.
struct BoneSpecimen {
  std::vector<NamedPoint> landmarks;  ///< femur: FHC, FMCC, FLCC; tibia: TMCC, TLCC, TAC (extras allowed)
  std::vector<NamedPoint> cluster;    ///< 3 or more pin markers

  /// Position of a landmark by name; throws InputError naming it when absent.
  const Eigen::Vector3d& landmark(const std::string& name) const;
};

struct Specimen {
  Side side = Side::left;
  BoneSpecimen femur;
  BoneSpecimen tibia;
};

/// An IMU recording in the sensor frame.
struct ImuRecording {
  Eigen::VectorXd time_s;
  Series3 gyr_rad_s;
  Series3 acc_m_s2;
};

/// Optical marker trajectories in the lab frame; a gap (marker not seen) is NaN in all three columns.
struct MarkerRecording {
  Eigen::VectorXd time_s;
  std::vector<std::string> names;
  std::vector<Series3> positions_in_lab;  ///< metres, one per name

  /// Index of a marker by name, or -1.
  int index_of(const std::string& name) const;
};

struct TrialInfo {
  std::string id;
  MovementPlane plane = MovementPlane::vertical;
  Excitation excitation = Excitation::slow;
  double rom_deg = 60.0;
};

struct Trial {
  TrialInfo info;
  ImuRecording imu_femur;
  ImuRecording imu_tibia;
  MarkerRecording markers;  ///< empty in a marker-free study
};

/// Where a trial's windows lie (`windows:` of study.yaml).
enum class WindowPlacement {
  consecutive,  ///< `count` consecutive windows from sample `offset` (the paper's design)
  starts,       ///< explicit first samples per trial (`windows: starts:`)
  active,       ///< only where both bones move (`windows: select: active`, pipeline/window_selection.h)
};

/// Windows of `length` samples; by default `count` consecutive ones starting at sample `offset` (paper: 4 x 500).
struct WindowSpec {
  int length = 500;
  int count = 4;  ///< consecutive: the number of windows; active: at most this many per trial (0: no limit)
  int offset = 0;  ///< consecutive: first sample of the first window; active: first sample searched
  WindowPlacement placement = WindowPlacement::consecutive;
  std::map<std::string, std::vector<int>> starts;  ///< placement starts: first samples per trial id, increasing
  /// placement active: a sample is active when both gyroscope rate norms reach this (rad/s), and a window is placed
  /// where at least active_fraction of its samples are active, at least min_gap samples after the previous one.
  double active_min_rate_rad_s = 0.3;
  double active_fraction = 0.8;
  int min_gap = 0;
};

struct Study {
  std::string name;
  /// false: a marker-free study (no specimen, no marker recordings): the models run on the IMUs alone and there is
  /// no truth to compare with (pipeline/imu_only.h).
  bool optical = true;
  double sample_rate_hz = 100.0;
  WindowSpec windows;
  std::vector<ModelKind> models = paper_models();
  Specimen specimen;
  std::vector<Trial> trials;
};

}  // namespace imualign
