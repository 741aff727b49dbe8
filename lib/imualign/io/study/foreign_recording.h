#pragma once
// A trial file in a foreign format (C3D, TRC, Xsens, APDM, STO; formats/registry.h) turned into the table the study
// reader checks for its own CSV files, so that every check (time steps, plausibility, synchronisation, windows)
// is the same whatever the format. Values are SI units already (factor 1 downstream).
#include <map>
#include <string>
#include <vector>

#include "imualign/formats/imu_table.h"
#include "imualign/formats/marker_table.h"
#include "imualign/io/tables/csv.h"

namespace imualign {

/// How the optical and inertial clocks relate (study.yaml `sync:`, per study or per trial).
struct SyncSpec {
  bool hardware = true;   ///< sample i of the markers is sample i of the IMUs; rates must agree
  double offset_s = 0.0;  ///< else: marker time = IMU time + offset_s, markers resampled onto the IMU time base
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
CsvTable markers_as_study_table(const MarkerTable& markers, const std::vector<std::string>& cluster_names,
                                const std::map<std::string, std::string>& file_label, const SyncSpec& sync,
                                const std::vector<double>& imu_time_s, double study_rate_hz, double rate_tolerance);

}  // namespace imualign
