// libFuzzer entry for the IS2B readers: any byte string, saved as a trial file, ct.mat and align.mat, either reads or
// throws InputError; nothing else (no crash, no out-of-bounds read, no other exception) is allowed. libmatio needs a
// file, so the bytes go to a per-process temporary file.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "imualign/core/error.h"
#include "imualign/formats/is2b.h"

namespace {

const std::filesystem::path& fuzz_dir() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("imualign-fuzz-is2b-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

void write_bytes(const std::filesystem::path& path, const uint8_t* data, size_t size) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path trial = fuzz_dir() / "V_30_s_110.mat";
  const std::filesystem::path ct = fuzz_dir() / "ct.mat";
  const std::filesystem::path align = fuzz_dir() / "align.mat";
  for (const auto* p : {&trial, &ct, &align}) write_bytes(*p, data, size);
  try {
    (void)imualign::read_is2b_trial(trial);
  } catch (const imualign::InputError&) {
  }
  try {
    (void)imualign::read_is2b_ct(ct);
  } catch (const imualign::InputError&) {
  }
  try {
    (void)imualign::read_is2b_align(align);
  } catch (const imualign::InputError&) {
  }
  return 0;
}
