#pragma once
// A trial file in a foreign format (C3D, TRC, Xsens, APDM, STO; formats/registry.h) turned into the table the study
// reader checks for its own CSV files, so that every check (time steps, plausibility, synchronisation, windows)
// is the same whatever the format. Values are SI units already (factor 1 downstream).
#include <map>
#include <string>
#include <vector>

#include "imualign/calibration/clock_offset.h"
#include "imualign/core/study.h"
#include "imualign/formats/imu_table.h"
#include "imualign/formats/marker_table.h"
#include "imualign/geometry/cluster_tracking.h"
#include "imualign/io/tables/csv.h"

namespace imualign {

enum class SyncMode {
  hardware,  ///< sample i of the markers is sample i of the IMUs; rates must agree
  offset,    ///< marker time = IMU time + offset_s; markers resampled onto the IMU time base
  estimate,  ///< as offset, with offset_s estimated from the data (calibration/clock_offset.h)
};

/// How the optical and inertial clocks relate (study.yaml `sync:`, per study or per trial). Marker time counts
/// from the marker file's first frame, IMU time from the IMU file's first sample.
struct SyncSpec {
  SyncMode mode = SyncMode::hardware;
  double offset_s = 0.0;         ///< offset: as given; estimate: filled in once estimated
  ClockOffsetOptions estimate;   ///< the search, for SyncMode::estimate
};

/// An IMU recording as the study IMU table (time_s, gyr_*, acc_* in rad/s and m/s^2). A file without a rate is
/// read at `study_rate_hz`; one whose rate differs from it by more than `rate_tolerance` is an error, as is one
/// without gyroscope or accelerometer channels. Dropped samples stay NaN rows (gaps the windows skip).
CsvTable imu_as_study_table(const ImuTable& imu, double study_rate_hz, double rate_tolerance);

/// The specimen's cluster markers of a marker recording as the study marker table (time_s, <name>_x/_y/_z in
/// metres). `file_label` maps a cluster name to the file's label (specimen.yaml `marker_names:`; a name without an
/// entry is looked up as itself); a missing label is an error listing the file's labels. With hardware sync the
/// frames are taken as they are (the rate must be study_rate_hz within rate_tolerance); with an offset they are
/// resampled at imu_time_s + offset_s by linear interpolation between the two bracketing frames, a gap where either
/// is a gap or the time lies outside the recording (gaps stay gaps; the tracker decides what to bridge).
/// Index in `markers` of each cluster name's label (`file_label` as for markers_as_study_table); a missing label
/// is an InputError listing the file's labels.
std::vector<int> cluster_label_indices(const MarkerTable& markers, const std::vector<std::string>& cluster_names,
                                       const std::map<std::string, std::string>& file_label);

/// `sync: estimate`: the offset of the marker clock against the IMU clock of one trial, from each bone's
/// gyroscope (rad/s, NaN rows unknown, on imu_time_s) and its cluster tracked on the marker file's own frames.
/// The marker file's time counts from its first frame.
ClockOffsetResult estimate_marker_clock_offset(const MarkerTable& markers, const Specimen& specimen,
                                               const std::map<std::string, std::string>& file_label,
                                               const Series3& femur_gyr_rad_s, const Series3& tibia_gyr_rad_s,
                                               const Eigen::VectorXd& imu_time_s, const TrackingOptions& tracking,
                                               const ClockOffsetOptions& options);

CsvTable markers_as_study_table(const MarkerTable& markers, const std::vector<std::string>& cluster_names,
                                const std::map<std::string, std::string>& file_label, const SyncSpec& sync,
                                const std::vector<double>& imu_time_s, double study_rate_hz, double rate_tolerance);

}  // namespace imualign
