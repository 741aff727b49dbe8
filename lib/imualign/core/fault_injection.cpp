#include "imualign/core/fault_injection.h"

#include <cstdlib>
#include <string>

#include "imualign/core/error.h"

namespace imualign {

bool fault_injected(std::string_view point) {
  const char* env = std::getenv("IMUALIGN_FAULT_INJECTION");
  if (env == nullptr) return false;
  std::string_view list(env);
  while (!list.empty()) {
    const std::size_t comma = list.find(',');
    if (list.substr(0, comma) == point) return true;
    if (comma == std::string_view::npos) break;
    list.remove_prefix(comma + 1);
  }
  return false;
}

void fault_point(std::string_view point) {
  if (fault_injected(point)) throw RuntimeFailure("injected failure at " + std::string(point));
}

}  // namespace imualign
