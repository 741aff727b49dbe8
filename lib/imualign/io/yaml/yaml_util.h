#pragma once
// Typed access to a YAML document that reports every problem as InputError(file, line of the node, message).
// `what` arguments are the dotted key path shown to the user, e.g. "pipeline.hinge.max_iterations".
#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <filesystem>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "imualign/core/error.h"

namespace imualign {

/// 1-based line of a node's mark, or 0 when the node has no position (not parsed from text).
long yaml_line(const YAML::Node& node);

/// One YAML document and the file name used in its error messages.
class YamlDocument {
 public:
  /// Parses text; invalid UTF-8 and syntax errors are reported at their line.
  static YamlDocument parse(const std::string& text, std::string file);
  /// Reads and parses a file; `display_name` names it in messages (default: the path).
  static YamlDocument load(const std::filesystem::path& path, const std::string& display_name = {});

  const std::string& file() const { return file_; }
  const YAML::Node& root() const { return root_; }

  /// Throws InputError at the node's line.
  [[noreturn]] void fail(const YAML::Node& at, const std::string& message) const;

  /// Requires a mapping (an empty document or `~` counts as an empty mapping when allow_null).
  void require_map(const YAML::Node& node, std::string_view what, bool allow_null = false) const;
  /// Requires a mapping whose keys are all in `allowed` and unique; names the first offending key.
  void check_keys(const YAML::Node& map, std::initializer_list<std::string_view> allowed, std::string_view what) const;
  void check_keys(const YAML::Node& map, const std::vector<std::string>& allowed, std::string_view what) const;
  /// The value of a required key; `what` names the mapping.
  YAML::Node required(const YAML::Node& map, std::string_view key, std::string_view what) const;
  /// The value of an optional key, or nullopt.
  std::optional<YAML::Node> optional(const YAML::Node& map, std::string_view key) const;

  std::string get_string(const YAML::Node& node, std::string_view what) const;
  double get_double(const YAML::Node& node, std::string_view what) const;  ///< finite
  int get_int(const YAML::Node& node, std::string_view what) const;
  bool get_bool(const YAML::Node& node, std::string_view what) const;
  /// A sequence of three finite numbers [x, y, z].
  Eigen::Vector3d get_vector3(const YAML::Node& node, std::string_view what) const;
  /// One of `allowed`; the message lists them.
  std::string get_choice(const YAML::Node& node, std::string_view what,
                         const std::vector<std::string>& allowed) const;

 private:
  YamlDocument(YAML::Node root, std::string file) : root_(std::move(root)), file_(std::move(file)) {}
  void check_keys_in(const YAML::Node& map, const std::vector<std::string_view>& allowed, std::string_view what) const;
  const YAML::Node& scalar(const YAML::Node& node, std::string_view what, std::string_view expected) const;

  YAML::Node root_;
  std::string file_;
};

/// "a.b" from a parent path and a key; just the key at the top.
std::string yaml_path(std::string_view parent, std::string_view key);

/// Levenshtein distance between two names, for "did you mean" suggestions on unknown keys.
std::size_t edit_distance(std::string_view a, std::string_view b);

}  // namespace imualign
