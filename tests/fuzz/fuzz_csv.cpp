// libFuzzer harness: parse_csv (io/tables/csv.h) on any text, every column read as number_or_gap.
#include <cmath>

#include "fuzz_support.h"
#include "imualign/io/tables/csv.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto all_numbers = [](const std::vector<std::string>& header) {
    return std::vector<imualign::CsvColumn>(header.size(), imualign::CsvColumn::number_or_gap);
  };
  imualign::fuzz::expect_only_input_errors([&] {
    const imualign::CsvTable table = imualign::parse_csv(imualign::fuzz::as_text(data, size), "fuzz.csv", all_numbers);
    // Every cell the table claims to hold must be readable (ASan checks the bounds).
    if (table.values.size() != table.rows * table.cols()) std::abort();
    for (std::size_t r = 0; r < table.rows; ++r)
      for (std::size_t c = 0; c < table.cols(); ++c)
        if (std::isinf(table.at(r, c))) std::abort();
  });
  return 0;
}
