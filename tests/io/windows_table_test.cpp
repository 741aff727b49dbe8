#include "imualign/io/tables/windows_table.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "imualign/core/error.h"

namespace imualign {
namespace {

using ::testing::HasSubstr;

const std::string kHeader =
    "trial,plane,excitation,rom_deg,window,start,model,axis,x,y,z,err_deg,err_transverse_deg,err_frontal_deg,"
    "err_sagittal_deg,sensor_x,sensor_y,sensor_z,cost,iterations,converged\n";

std::string row_with_window(const std::string& window) {
  return "T1,vertical,slow,60," + window + ",0,hinge_norm,femur_flexion,1,0,0,2.5,1.0,-2.0,,0,0,1,0.1,5,1\n";
}

// Found auditing parse_windows_table for tests/fuzz/fuzz_windows_table: an integral window number beyond int
// (1e300) was converted with static_cast<int>, undefined behaviour that gave INT_MIN on x86 instead of an error.
TEST(WindowsTableReader, WindowNumberOutOfIntRangeIsAnInputError) {
  EXPECT_EQ(parse_windows_table(kHeader + row_with_window("3"), "w.csv").rows.at(0).window, 3);
  for (const std::string window : {"1e300", "-1e300", "2147483648", "-1"}) {
    try {
      parse_windows_table(kHeader + row_with_window(window), "w.csv");
      ADD_FAILURE() << "no error for window " << window;
    } catch (const InputError& e) {
      EXPECT_EQ(e.line(), 2);
      EXPECT_THAT(e.message(), HasSubstr("column window")) << e.what();
    }
  }
}

}  // namespace
}  // namespace imualign
