// libFuzzer harness for the TRC marker reader: any input either parses or throws InputError.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "imualign/core/error.h"
#include "imualign/formats/trc.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    (void)imualign::parse_trc(text, "fuzz.trc");
  } catch (const imualign::InputError&) {
  }
  return 0;
}
