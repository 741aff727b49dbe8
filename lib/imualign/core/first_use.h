#pragma once
// Duplicate names in linear time: the readers check a header's column names or a file's marker labels, which a
// file may hold by the hundred thousand, and comparing every pair was quadratic.
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>

namespace imualign {

/// The index at which each name was first seen.
class FirstUse {
 public:
  /// Records `name` at `index` and returns nothing, or, when `name` was seen before, the index of its first use
  /// (which stays the one recorded).
  std::optional<std::size_t> add(std::string_view name, std::size_t index) {
    const auto [it, inserted] = first_.try_emplace(std::string(name), index);
    if (inserted) return std::nullopt;
    return it->second;
  }

 private:
  std::unordered_map<std::string, std::size_t> first_;
};

}  // namespace imualign
