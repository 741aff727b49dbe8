#pragma once
// What a marker file holds once read: named 3-D trajectories on the file's own time base, in metres, with gaps
// as NaN in all three coordinates. Every marker reader (C3D, TRC, the study CSV) returns this type.
#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "imualign/core/series.h"

namespace imualign {

/// |coordinate| above which a marker reader makes a sample a gap (and says so in a warning): such a value is a
/// corrupt number or a wrong scale or unit, not a measurement. 10 km is 200 times the study's default marker limit
/// (50 m, limits.markers_m), so the study's own check, error or gap as configured, still sees every value a
/// capture volume could produce.
inline constexpr double kMaxPlausibleMarkerCoordinateM = 1e4;

struct MarkerTable {
  std::string source;                     ///< the file as named in messages
  std::string format;                     ///< "c3d", "trc", "csv"
  double rate_hz = 0.0;                   ///< frames per second as stored in the file (or derived, see notes)
  long first_frame = 1;                   ///< the file's number of its first frame (C3D header word 4, TRC Frame#)
  Eigen::VectorXd time_s;                 ///< one per frame; (first_frame - 1) / rate_hz for the first
  std::vector<std::string> labels;        ///< marker names as in the file, trimmed
  std::vector<Series3> positions_m;       ///< one per label, frames x 3, metres; NaN rows are gaps
  std::vector<long> gap_frames;           ///< per label: frames that are gaps
  /// Per label: of those gaps, the frames with a coordinate beyond kMaxPlausibleMarkerCoordinateM, which the file
  /// flagged valid (empty when the reader found none). A study reads them by its own `limits.on_implausible`.
  std::vector<long> implausible_frames;
  std::string first_implausible;          ///< where the first of them is ("line 12", "point 3 ('RTH1'), frame 5, byte ...")
  std::string units;                      ///< the file's length unit as written ("mm", "m", ...)
  /// Format-specific facts for `imualign check FILE` (e.g. {"processor", "Intel"}, {"storage", "float"}).
  std::vector<std::pair<std::string, std::string>> info;
  std::vector<std::string> warnings;      ///< things the reader decided (e.g. "header says 100 frames, data has 98")

  long frames() const { return static_cast<long>(time_s.size()); }
  /// Index of a label, or -1.
  int index_of(const std::string& label) const;
};

}  // namespace imualign
