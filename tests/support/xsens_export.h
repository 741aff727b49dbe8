#pragma once
// A study IMU CSV (time_s,gyr_x..z,acc_x..z) written as an Xsens MT Manager text export, for tests of the lab-file
// routes: the numbers are copied as text, so nothing is rounded on the way.
#include <filesystem>

namespace imualign::testing {

/// Writes `txt` from `csv`, the first sample with PacketCounter `first_packet` (the 16-bit counter wraps at 65536).
/// With `leading` > 0, that many packets of other motion (1 rad/s about x) come before it, as when this sensor's
/// recording started earlier.
void write_xsens_export(const std::filesystem::path& csv, const std::filesystem::path& txt, long first_packet = 1001,
                        int leading = 0);

}  // namespace imualign::testing
