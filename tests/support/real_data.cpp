#include "support/real_data.h"

#include <cstdlib>

namespace imualign::testing {

std::optional<std::filesystem::path> real_data_dir() {
  std::filesystem::path dir;
  if (const char* env = std::getenv("IMUALIGN_REAL_DATA"); env != nullptr && *env != '\0') dir = env;
  else dir = std::filesystem::path(IMUALIGN_SOURCE_DIR) / ".." / "shared" / "real-data";
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) return std::nullopt;
  return std::filesystem::weakly_canonical(dir, ec);
}

std::optional<std::filesystem::path> real_data_file(const std::string& relative) {
  const auto dir = real_data_dir();
  if (!dir) return std::nullopt;
  std::filesystem::path p = *dir / relative;
  std::error_code ec;
  if (!std::filesystem::exists(p, ec)) return std::nullopt;
  return p;
}

}  // namespace imualign::testing
