// libFuzzer harness: parse_windows_table (io/tables/windows_table.h), the reader of results/windows.csv.
#include "fuzz_support.h"
#include "imualign/io/tables/windows_table.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  imualign::fuzz::expect_only_input_errors(
      [&] { (void)imualign::parse_windows_table(imualign::fuzz::as_text(data, size), "windows.csv"); });
  return 0;
}
