#include "imualign/report/paper_values.h"

#include <fmt/format.h>
#include <yaml-cpp/yaml.h>

#include <cstdlib>
#include <system_error>

#include "imualign/core/error.h"
#include "imualign/core/file_read.h"
#include "imualign/core/text.h"
#include "imualign/report/results_tables.h"

namespace imualign::report {
namespace {

std::string text(const YAML::Node& node, const char* key, const std::string& file, bool required = true) {
  const YAML::Node v = node[key];
  if (!v) {
    if (!required) return {};
    throw InputError(file, node.Mark().line + 1, fmt::format("missing key '{}'", key));
  }
  return v.as<std::string>();
}

double number(const YAML::Node& node, const char* key, const std::string& file) {
  const YAML::Node v = node[key];
  if (!v) throw InputError(file, node.Mark().line + 1, fmt::format("missing key '{}'", key));
  try {
    return v.as<double>();
  } catch (const YAML::Exception&) {
    throw InputError(file, v.Mark().line + 1, fmt::format("'{}' must be a number", key));
  }
}

std::string key_of(const YAML::Node& node, const std::string& file) {
  std::string level = text(node, "level", file, false);
  const std::string factor = text(node, "factor", file, false);
  if (factor == "rom_deg") level = normalise_rom(level);
  return cell_key(text(node, "model", file), text(node, "axis", file), text(node, "component", file), factor, level);
}

}  // namespace

const PaperCell* PaperValues::cell(const std::string& key) const {
  const auto it = cells.find(key);
  return it == cells.end() ? nullptr : &it->second;
}

const PaperComparison* PaperValues::comparison(const std::string& key) const {
  const auto it = comparisons.find(key);
  return it == comparisons.end() ? nullptr : &it->second;
}

std::string cell_key(const std::string& model, const std::string& axis, const std::string& component,
                     const std::string& factor, const std::string& level) {
  std::string key = model + "/" + axis + "/" + component;
  if (!factor.empty()) key += "/" + factor + "/" + level;
  return key;
}

PaperValues parse_paper_values(std::string_view yaml_text, const std::string& file) {
  require_utf8(yaml_text, file);
  YAML::Node root;
  try {
    root = YAML::Load(std::string(yaml_text));
  } catch (const YAML::Exception& e) {
    throw InputError(file, e.mark.line + 1, e.msg);
  }
  PaperValues values;
  values.source = file;
  try {
    values.citation = text(root, "citation", file);
    for (const YAML::Node& c : root["cells"]) {
      const std::string key = key_of(c, file);
      if (!values.cells
               .emplace(key, PaperCell{number(c, "mean_deg", file), number(c, "sd_deg", file), text(c, "source", file)})
               .second)
        throw InputError(file, c.Mark().line + 1, fmt::format("duplicate cell {}", key));
    }
    for (const YAML::Node& c : root["comparisons"])
      values.comparisons[key_of(c, file)] = PaperComparison{text(c, "p", file), text(c, "source", file)};
    for (const YAML::Node& f : root["findings"])
      values.findings[text(f, "id", file)] =
          PaperFinding{text(f, "sentence", file), text(f, "paper", file), text(f, "source", file)};
    for (const YAML::Node& s : root["figure_only"]) values.figure_only.push_back(s.as<std::string>());
  } catch (const YAML::Exception& e) {
    throw InputError(file, e.mark.line + 1, e.msg);
  }
  return values;
}

PaperValues load_paper_values(const std::filesystem::path& path) {
  const std::string file = path.string();
  return parse_paper_values(read_text_file(path, file), file);
}

PaperValues builtin_paper_values() { return parse_paper_values(embedded_paper_values_yaml(), kBuiltinPaperValues); }

PaperValues resolve_paper_values(const std::filesystem::path& override_path) {
  if (!override_path.empty()) return load_paper_values(override_path);
  if (const char* dir = std::getenv("IMUALIGN_CONFIG_DIR"); dir != nullptr && *dir != '\0') {
    const std::filesystem::path p = std::filesystem::path(dir) / "paper-values.yaml";
    std::error_code ec;
    if (std::filesystem::exists(p, ec)) return load_paper_values(p);
  }
  return builtin_paper_values();
}

}  // namespace imualign::report
