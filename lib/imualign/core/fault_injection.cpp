#include "imualign/core/fault_injection.h"

#include <cstdlib>
#include <string>

#include "imualign/core/error.h"

namespace imualign {

bool fault_injected(std::string_view point) {
  const char* env = std::getenv("IMUALIGN_FAULT_INJECTION");
  return env != nullptr && std::string_view(env) == point;
}

void fault_point(std::string_view point) {
  if (fault_injected(point)) throw RuntimeFailure("injected failure at " + std::string(point));
}

}  // namespace imualign
