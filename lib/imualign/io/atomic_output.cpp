#include "imualign/io/atomic_output.h"

#include <fmt/format.h>
#include <unistd.h>

#include <fstream>

#include "imualign/core/error.h"

namespace imualign {

AtomicOutputBatch::AtomicOutputBatch(std::filesystem::path folder) : folder_(std::move(folder)) {}

AtomicOutputBatch::~AtomicOutputBatch() {
  if (committed_) return;
  std::error_code ec;
  for (const auto& [tmp, final_path] : staged_) std::filesystem::remove(tmp, ec);
}

void AtomicOutputBatch::add(const std::string& relative_name, const std::string& content) {
  const std::filesystem::path final_path = folder_ / relative_name;
  std::error_code ec;
  std::filesystem::create_directories(final_path.parent_path(), ec);
  if (ec) throw RuntimeFailure(fmt::format("{}: cannot create folder: {}", final_path.parent_path().string(), ec.message()));
  const std::filesystem::path tmp =
      final_path.parent_path() / fmt::format(".{}.partial-{}", final_path.filename().string(), ::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw RuntimeFailure(fmt::format("{}: cannot open for writing", tmp.string()));
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) throw RuntimeFailure(fmt::format("{}: write failed", tmp.string()));
  }
  staged_.emplace_back(tmp, final_path);
}

void AtomicOutputBatch::commit() {
  for (const auto& [tmp, final_path] : staged_) {
    std::error_code ec;
    std::filesystem::rename(tmp, final_path, ec);
    if (ec) throw RuntimeFailure(fmt::format("{}: cannot rename into place: {}", final_path.string(), ec.message()));
  }
  committed_ = true;
}

}  // namespace imualign
