// libFuzzer harness for the APDM CSV reader: any input either parses or throws InputError. The first sensor named
// in the header is read, so that the data rows are parsed too.
#include <cstddef>
#include <cstdint>
#include <string_view>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/formats/apdm.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    (void)imualign::parse_apdm(text, "fuzz.csv");
  } catch (const imualign::InputError&) {
  }
  try {
    const std::vector<std::string> sensors = imualign::apdm_sensors(text, "fuzz.csv");
    if (!sensors.empty()) {
      imualign::ApdmOptions options;
      options.sensor = sensors.front().substr(0, sensors.front().find(" ("));
      (void)imualign::parse_apdm(text, "fuzz.csv", options);
    }
  } catch (const imualign::InputError&) {
  }
  return 0;
}
