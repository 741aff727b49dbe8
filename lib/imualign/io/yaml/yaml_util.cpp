#include "imualign/io/yaml/yaml_util.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>
#include <set>

#include "imualign/core/text.h"
#include "imualign/io/tables/csv.h"

namespace imualign {
namespace {

std::string quoted_list(const std::vector<std::string>& items) {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? ", " : "") + items[i];
  return out;
}


std::string describe(const YAML::Node& node) {
  if (!node.IsDefined()) return "nothing";
  switch (node.Type()) {
    case YAML::NodeType::Null: return "nothing";
    case YAML::NodeType::Sequence: return "a list";
    case YAML::NodeType::Map: return "a mapping";
    case YAML::NodeType::Scalar: return "'" + node.Scalar() + "'";
    default: return "an undefined value";
  }
}

}  // namespace

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j)
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

long yaml_line(const YAML::Node& node) {
  if (!node.IsDefined()) return 0;
  const YAML::Mark mark = node.Mark();
  return mark.line >= 0 ? static_cast<long>(mark.line) + 1 : 0;
}

std::string yaml_path(std::string_view parent, std::string_view key) {
  return parent.empty() ? std::string(key) : fmt::format("{}.{}", parent, key);
}

YamlDocument YamlDocument::parse(const std::string& text, std::string file) {
  // yaml-cpp passes invalid UTF-8 through into scalars, from where it would reach output files.
  require_utf8(text, file);
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::ParserException& e) {
    throw InputError(std::move(file), e.mark.line >= 0 ? e.mark.line + 1 : 0, "invalid YAML: " + e.msg);
  }
  return YamlDocument(std::move(root), std::move(file));
}

YamlDocument YamlDocument::load(const std::filesystem::path& path, const std::string& display_name) {
  const std::string name = display_name.empty() ? path.string() : display_name;
  return parse(read_text_file(path, name), name);
}

void YamlDocument::fail(const YAML::Node& at, const std::string& message) const {
  throw InputError(file_, yaml_line(at), message);
}

void YamlDocument::require_map(const YAML::Node& node, std::string_view what, bool allow_null) const {
  if (node.IsDefined() && (node.IsMap() || (allow_null && node.IsNull()))) return;
  fail(node, fmt::format("{}: expected a mapping of keys to values, found {}", what.empty() ? "document" : what,
                         describe(node)));
}

void YamlDocument::check_keys(const YAML::Node& map, std::initializer_list<std::string_view> allowed,
                              std::string_view what) const {
  check_keys_in(map, std::vector<std::string_view>(allowed), what);
}

void YamlDocument::check_keys(const YAML::Node& map, const std::vector<std::string>& allowed,
                              std::string_view what) const {
  check_keys_in(map, std::vector<std::string_view>(allowed.begin(), allowed.end()), what);
}

void YamlDocument::check_keys_in(const YAML::Node& map, const std::vector<std::string_view>& allowed,
                                 std::string_view what) const {
  require_map(map, what, true);
  if (!map.IsMap()) return;
  std::set<std::string> seen;
  for (auto it = map.begin(); it != map.end(); ++it) {
    const YAML::Node key = it->first;
    if (!key.IsScalar()) fail(key, fmt::format("{}: keys must be plain names", what.empty() ? "document" : what));
    const std::string& name = key.Scalar();
    if (!seen.insert(name).second)
      fail(key, fmt::format("duplicate key '{}'{}", name, what.empty() ? "" : fmt::format(" in {}", what)));
    if (std::find(allowed.begin(), allowed.end(), name) != allowed.end()) continue;
    std::string suggestion;
    std::size_t best = std::numeric_limits<std::size_t>::max();
    std::vector<std::string> names;
    for (std::string_view a : allowed) {
      names.emplace_back(a);
      // Ties go to the candidate sharing the first letter (a typo rarely starts a word wrong).
      const std::size_t d = 2 * edit_distance(name, a) + (a.substr(0, 1) == std::string_view(name).substr(0, 1) ? 0 : 1);
      if (d < best) best = d, suggestion = a;
    }
    constexpr std::size_t kMaxSuggestionDistance = 3;  // typos, not different words
    fail(key, fmt::format("unknown key '{}'{}; {}allowed keys: {}", name,
                          what.empty() ? "" : fmt::format(" in {}", what),
                          best / 2 <= kMaxSuggestionDistance ? fmt::format("did you mean '{}'? ", suggestion) : "",
                          quoted_list(names)));
  }
}

YAML::Node YamlDocument::required(const YAML::Node& map, std::string_view key, std::string_view what) const {
  if (map.IsDefined() && map.IsMap()) {
    const YAML::Node value = map[std::string(key)];
    if (value.IsDefined()) return value;
  }
  fail(map, fmt::format("missing key '{}'", yaml_path(what, key)));
}

std::optional<YAML::Node> YamlDocument::optional(const YAML::Node& map, std::string_view key) const {
  if (!map.IsDefined() || !map.IsMap()) return std::nullopt;
  const YAML::Node value = map[std::string(key)];
  if (!value.IsDefined()) return std::nullopt;
  return value;
}

const YAML::Node& YamlDocument::scalar(const YAML::Node& node, std::string_view what,
                                       std::string_view expected) const {
  if (!node.IsScalar()) fail(node, fmt::format("{}: expected {}, found {}", what, expected, describe(node)));
  return node;
}

std::string YamlDocument::get_string(const YAML::Node& node, std::string_view what) const {
  return scalar(node, what, "a text value").Scalar();
}

double YamlDocument::get_double(const YAML::Node& node, std::string_view what) const {
  const std::string& s = scalar(node, what, "a number").Scalar();
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (b < e && *b == '+') ++b;
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(b, e, value);
  if (ec != std::errc() || ptr != e || b == e) fail(node, fmt::format("{}: expected a number, found '{}'", what, s));
  if (!std::isfinite(value)) fail(node, fmt::format("{}: expected a finite number, found '{}'", what, s));
  return value;
}

int YamlDocument::get_int(const YAML::Node& node, std::string_view what) const {
  const std::string& s = scalar(node, what, "an integer").Scalar();
  const char* b = s.data();
  const char* e = s.data() + s.size();
  if (b < e && *b == '+') ++b;
  long long value = 0;
  const auto [ptr, ec] = std::from_chars(b, e, value);
  if (ec != std::errc() || ptr != e || b == e) fail(node, fmt::format("{}: expected an integer, found '{}'", what, s));
  if (value < std::numeric_limits<int>::min() || value > std::numeric_limits<int>::max())
    fail(node, fmt::format("{}: integer out of range: {}", what, s));
  return static_cast<int>(value);
}

bool YamlDocument::get_bool(const YAML::Node& node, std::string_view what) const {
  const std::string& s = scalar(node, what, "true or false").Scalar();
  if (s == "true" || s == "True" || s == "TRUE") return true;
  if (s == "false" || s == "False" || s == "FALSE") return false;
  fail(node, fmt::format("{}: expected true or false, found '{}'", what, s));
}

Eigen::Vector3d YamlDocument::get_vector3(const YAML::Node& node, std::string_view what) const {
  if (!node.IsSequence() || node.size() != 3)
    fail(node, fmt::format("{}: expected a list of three numbers [x, y, z], found {}{}", what, describe(node),
                           node.IsSequence() ? fmt::format(" of {} items", node.size()) : ""));
  Eigen::Vector3d v;
  for (int i = 0; i < 3; ++i) v[i] = get_double(node[static_cast<std::size_t>(i)], what);
  return v;
}

std::string YamlDocument::get_choice(const YAML::Node& node, std::string_view what,
                                     const std::vector<std::string>& allowed) const {
  const std::string s = scalar(node, what, "one of " + quoted_list(allowed)).Scalar();
  if (std::find(allowed.begin(), allowed.end(), s) == allowed.end())
    fail(node, fmt::format("{}: expected one of {}, found '{}'", what, quoted_list(allowed), s));
  return s;
}

}  // namespace imualign
