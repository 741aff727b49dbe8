#pragma once
// Reader for APDM (Opal, Mobility Lab / Motion Studio) CSV exports: the "Format=7" three-row header (row 1 Format=7
// and, per sensor, its device number and label; row 2 quantity names; row 3 axes) and the single-row header
// `Time,<Sensor>/Accelerometer/X,...`. One sensor is read per call.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "imualign/formats/imu_table.h"

namespace imualign {

struct ApdmOptions {
  /// The sensor to read, by label ("Right Ankle") or device id ("5778"); default "" = the file's only sensor.
  std::string sensor;
};

/// Reads one sensor. Units from the header where given ("(m/s^2)", "(g)", "(deg/s)", ...), else APDM's defaults
/// (m/s^2, rad/s, µT, time in µs); converted to m/s^2, rad/s and seconds from the first sample. The Barometer
/// column is skipped (exports print its bit pattern as an integer). Throws InputError(file, line, ...) on broken input
/// and when the sensor is missing or ambiguous (the message lists the sensors present).
ImuTable read_apdm(const std::filesystem::path& path, const ApdmOptions& options = {});
ImuTable parse_apdm(std::string_view text, const std::string& display_name, const ApdmOptions& options = {});

/// "label (device)" for each sensor in the file's header, in file order.
std::vector<std::string> apdm_sensors(std::string_view text, const std::string& display_name);

}  // namespace imualign
