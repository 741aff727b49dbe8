#pragma once
// Reader for Xsens MT Manager text exports ("*_00B4227C.txt"): the `//` header block (the old five-line form and
// the 2019+/2022 block form), then one delimited row per packet. Packets missing from PacketCounter become NaN rows.
#include <filesystem>
#include <string>
#include <string_view>

#include "imualign/formats/imu_table.h"

namespace imualign {

struct XsensOptions {
  /// f_fallback, Hz, default 0 (none): the rate used when the file has neither `// Update Rate` nor SampleTimeFine.
  double fallback_rate_hz = 0.0;
  void validate() const;
};

/// Reads an MT Manager export. Rate: `// Update Rate` ("header"), else the median SampleTimeFine step (10 kHz ticks,
/// wrapping at 2^32; "SampleTimeFine"), else options.fallback_rate_hz ("option"), else 0 with a warning.
/// time_s = (sample index from the first packet) / rate. Throws InputError(file, line, ...) on broken input.
ImuTable read_xsens(const std::filesystem::path& path, const XsensOptions& options = {});

/// The same on text in memory; `display_name` names the file in messages and gives the sensor id suffix.
ImuTable parse_xsens(std::string_view text, const std::string& display_name, const XsensOptions& options = {});

}  // namespace imualign
