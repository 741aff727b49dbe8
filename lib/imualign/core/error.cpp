#include "imualign/core/error.h"

#include <fmt/format.h>

namespace imualign {

InputError::InputError(const std::string& message) : std::runtime_error(message), message_(message) {}

InputError::InputError(std::string file, long line, const std::string& message)
    : std::runtime_error(line > 0 ? fmt::format("{}:{}: {}", file, line, message) : fmt::format("{}: {}", file, message)),
      file_(std::move(file)),
      line_(line),
      message_(message) {}

void require(bool condition, const std::string& message) {
  if (!condition) throw InputError(message);
}

void require(bool condition, const char* message) {
  if (!condition) throw InputError(message);
}

}  // namespace imualign
