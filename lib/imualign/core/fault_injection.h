#pragma once
// Named points where a failure can be injected, so that tests can prove what a failure at that point leaves
// behind (docs/reliability.md). A point fails when the environment variable IMUALIGN_FAULT_INJECTION holds its
// name (a comma-separated list names several); it costs one getenv otherwise. This is a testing hook, not a feature: nothing sets it in normal use.
#include <string_view>

namespace imualign {

/// True when IMUALIGN_FAULT_INJECTION lists `point`.
bool fault_injected(std::string_view point);

/// Throws RuntimeFailure("injected failure at <point>") when fault_injected(point).
void fault_point(std::string_view point);

}  // namespace imualign
