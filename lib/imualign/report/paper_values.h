#pragma once
// The published numbers of Weygers et al. 2021 (config/paper-values.yaml), each with the sentence or figure
// it comes from, for the report's side-by-side columns and its "Paper findings" table.
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace imualign::report {

struct PaperCell {
  double mean_deg = 0;  ///< absolute error, mean over windows, degrees
  double sd_deg = 0;
  std::string source;  ///< e.g. "Sec. 3 P1S1; Fig. 4"
};

struct PaperComparison {
  std::string p;  ///< as printed by the paper, e.g. "< 0.001"
  std::string source;
};

struct PaperFinding {
  std::string sentence;
  std::string paper;  ///< the paper's numbers for the finding
  std::string source;
};

struct PaperValues {
  std::string source;  ///< the file the values came from, as named in messages (kBuiltinPaperValues when built in)
  std::string citation;
  std::map<std::string, PaperCell> cells;              ///< by cell_key()
  std::map<std::string, PaperComparison> comparisons;  ///< by cell_key() without factor
  std::map<std::string, PaperFinding> findings;        ///< by finding id
  std::vector<std::string> figure_only;

  const PaperCell* cell(const std::string& key) const;
  const PaperComparison* comparison(const std::string& key) const;
};

/// "model/axis/component" or "model/axis/component/factor/level".
std::string cell_key(const std::string& model, const std::string& axis, const std::string& component,
                     const std::string& factor = {}, const std::string& level = {});

/// Parses the text of a paper-values.yaml; `file` names it in messages. Throws InputError(file, line, ...).
PaperValues parse_paper_values(std::string_view yaml_text, const std::string& file);

/// Reads a paper-values.yaml file; throws InputError(file, line, ...) for a malformed entry.
PaperValues load_paper_values(const std::filesystem::path& path);

/// How the built-in values are named in messages and in the report.
inline constexpr const char* kBuiltinPaperValues = "built-in config/paper-values.yaml";

/// config/paper-values.yaml as compiled into the binary at build time.
std::string_view embedded_paper_values_yaml();
PaperValues builtin_paper_values();

/// The values a report uses: `override_path` when given, else $IMUALIGN_CONFIG_DIR/paper-values.yaml when that
/// file exists, else the built-in values. Nothing depends on the working directory or the binary's location.
PaperValues resolve_paper_values(const std::filesystem::path& override_path = {});

}  // namespace imualign::report
