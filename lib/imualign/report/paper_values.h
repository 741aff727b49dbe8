#pragma once
// The published numbers of Weygers et al. 2021 (config/paper-values.yaml), each with the sentence or figure
// it comes from, for the report's side-by-side columns and its "Paper findings" table.
#include <filesystem>
#include <map>
#include <optional>
#include <string>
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

/// Reads paper-values.yaml; throws InputError(file, line, ...) for a malformed entry.
PaperValues load_paper_values(const std::filesystem::path& path);

/// Where config/paper-values.yaml is looked for when no path is given: $IMUALIGN_CONFIG_DIR, then
/// <executable dir>/../config, <executable dir>/../share/imualign, then ./config. Returns nullopt if none exists.
std::optional<std::filesystem::path> find_paper_values();

}  // namespace imualign::report
