// libFuzzer harness for the STO/MOT reader and its quaternion columns: any input either parses or throws InputError.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "imualign/core/error.h"
#include "imualign/formats/sto.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const imualign::StoTable table = imualign::parse_sto(text, "fuzz.sto");
    if (!table.columns.empty()) (void)imualign::sto_orientation(table, table.columns.front());
  } catch (const imualign::InputError&) {
  }
  return 0;
}
