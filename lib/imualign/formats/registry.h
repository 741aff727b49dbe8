#pragma once
// The one place that chooses a reader for a foreign recording: from an explicit format name, else from the file's
// extension, and for `.csv` from its first line (an APDM export or the study format's own CSV). Callers never switch
// on formats (the shape of OpenSim's DataAdapter registry).
#include <filesystem>
#include <string>
#include <vector>

#include "imualign/formats/imu_table.h"
#include "imualign/formats/marker_table.h"

namespace imualign {

enum class RecordingKind { markers, imu };

/// What to read and how.
struct RecordingRequest {
  std::filesystem::path path;
  std::string display_name;      ///< names the file in messages; default: the path
  std::string format;            ///< c3d | trc | xsens | apdm | sto | csv; "" = detect_format()
  std::string sensor;            ///< a multi-sensor file's sensor (APDM label or id, STO column); "" = the only one
  double fallback_rate_hz = 0.0; ///< an IMU file's rate when the file gives none (Xsens without Update Rate)
};

/// Format names that hold `kind`, for messages and --help.
std::vector<std::string> formats_for(RecordingKind kind);

/// The format of a file: by extension (.c3d, .trc, .txt = Xsens, .sto/.mot, .csv), a `.csv` whose first line
/// starts with "Format=" or names "<sensor>/Accelerometer/..." columns being APDM. Throws InputError naming the
/// file when nothing matches.
std::string detect_format(const std::filesystem::path& path, const std::string& display_name);

/// Reads a marker file (c3d, trc). Throws InputError for a format that holds no markers, or one the reader refuses.
MarkerTable read_marker_recording(const RecordingRequest& request);

/// Reads one sensor of an IMU file (xsens, apdm, sto orientation tables). Throws InputError likewise.
ImuTable read_imu_recording(const RecordingRequest& request);

}  // namespace imualign
