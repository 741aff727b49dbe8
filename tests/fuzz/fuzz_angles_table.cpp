// libFuzzer harness: parse_knee_angle_curves (report/results_tables.h), the report's reader of results/angles.csv.
#include "fuzz_support.h"
#include "imualign/report/results_tables.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  imualign::fuzz::expect_only_input_errors(
      [&] { (void)imualign::report::parse_knee_angle_curves(imualign::fuzz::as_text(data, size), "angles.csv"); });
  return 0;
}
