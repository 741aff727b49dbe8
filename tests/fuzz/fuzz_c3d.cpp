// libFuzzer entry for the C3D reader: any byte string either parses or throws InputError; nothing else
// (no crash, no out-of-bounds read, no other exception) is allowed.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "imualign/core/error.h"
#include "imualign/formats/c3d.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    (void)imualign::parse_c3d(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.c3d");
  } catch (const imualign::InputError&) {
  }
  return 0;
}
