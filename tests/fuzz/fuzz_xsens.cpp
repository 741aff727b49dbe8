// libFuzzer harness for the Xsens MT Manager text reader: any input either parses or throws InputError.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "imualign/core/error.h"
#include "imualign/formats/xsens.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    imualign::XsensOptions options;
    options.fallback_rate_hz = 100.0;
    (void)imualign::parse_xsens(text, "fuzz_00B4227C.txt", options);
  } catch (const imualign::InputError&) {
  }
  return 0;
}
