#include "support/xsens_export.h"

#include <fstream>
#include <string>

#include "support/command.h"
#include "support/study_copy.h"

namespace imualign::testing {

void write_xsens_export(const std::filesystem::path& csv, const std::filesystem::path& txt, long first_packet,
                        int leading) {
  constexpr long kPacketCounterModulus = 65536;
  const auto rows = split_csv_rows(read_text(csv));
  std::string s =
      "// Start Time: Unknown\n// Update Rate: 100.0Hz\n// Filter Profile: human (46.1)\n// Option Flags: none\n"
      "// Firmware Version: 4.0.2\nPacketCounter\tAcc_X\tAcc_Y\tAcc_Z\tGyr_X\tGyr_Y\tGyr_Z\n";
  const auto packet = [&](long k) {
    return std::to_string(((first_packet + k) % kPacketCounterModulus + kPacketCounterModulus) %
                          kPacketCounterModulus);
  };
  for (long k = -leading; k < 0; ++k) s += packet(k) + "\t0\t0\t9.81\t1\t0\t0\n";
  for (std::size_t r = 1; r < rows.size(); ++r)
    s += packet(static_cast<long>(r) - 1) + "\t" + rows[r][4] + "\t" + rows[r][5] + "\t" + rows[r][6] + "\t" +
         rows[r][1] + "\t" + rows[r][2] + "\t" + rows[r][3] + "\n";
  std::ofstream(txt) << s;
}

}  // namespace imualign::testing
