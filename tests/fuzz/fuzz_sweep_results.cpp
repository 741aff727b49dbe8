// libFuzzer harness: parse_sweep_results (report/sweep_results.h), the reader of a sweep folder for the sweep
// report. The first byte chooses what the rest of the input replaces: even, sweep.csv (read against the committed
// tests/report/fixtures/sweep/sweep.json); odd, sweep.json (against the fixture's sweep.csv).
#include "fuzz_support.h"
#include "imualign/core/file_read.h"
#include "imualign/report/sweep_results.h"

namespace {

const std::string& fixture(const char* name) {
  static const std::string json =
      imualign::read_text_file(imualign::fuzz::source_dir() / "tests/report/fixtures/sweep/sweep.json", "sweep.json");
  static const std::string csv =
      imualign::read_text_file(imualign::fuzz::source_dir() / "tests/report/fixtures/sweep/sweep.csv", "sweep.csv");
  return std::string(name) == "sweep.json" ? json : csv;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const std::string_view rest = imualign::fuzz::as_text(data + 1, size - 1);
  imualign::fuzz::expect_only_input_errors([&] {
    if (data[0] % 2 == 0)
      (void)imualign::report::parse_sweep_results(fixture("sweep.json"), "sweep.json", rest, "sweep.csv");
    else
      (void)imualign::report::parse_sweep_results(std::string(rest), "sweep.json", fixture("sweep.csv"), "sweep.csv");
  });
  return 0;
}
