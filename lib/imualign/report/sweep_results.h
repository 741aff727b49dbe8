#pragma once
// A sweep folder (sweep.csv + sweep.json, written by `imualign sweep`) read for the sweep report: the plan, and
// per unit (one phantom study) and per model x axis x component the median absolute error over the unit's
// windows. Units, not windows, are the observations of the sweep report: the windows of one phantom study share
// its specimen and noise and are not independent; the replicates of a cell are the sample.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "imualign/report/results_tables.h"

namespace imualign::report {

/// How a parameter varies over the cells: a grid axis (crossed levels), or random draws of a number (uniform)
/// or of a name (choice).
enum class SweepParameterKind { grid, random_numeric, random_choice };
std::string to_string(SweepParameterKind kind);  ///< "grid", "random_numeric", "random_choice"

/// A swept parameter: a grid axis with two or more levels, or a random axis. Single-level grid axes are fixed
/// settings (SweepResults::fixed).
struct SweepParameter {
  std::string key;
  SweepParameterKind kind = SweepParameterKind::grid;
  bool numeric = false;              ///< levels (or draws) are numbers
  std::vector<std::string> levels;   ///< grid / choice levels as written in sweep.csv, plan order
  std::vector<double> level_values;  ///< numeric levels (NaN for names)
  double lo = 0.0, hi = 0.0;         ///< range of a uniform draw
};

/// The value of a parameter in one cell: a level index (grid, choice) or a drawn number (random_numeric).
struct SweepCellValue {
  int level = -1;
  double value = 0.0;
};

/// One error series of the report: model x axis x component.
struct SweepSeries {
  std::string model, axis;
  Component component = Component::total;
};

/// One unit (one phantom study) as found in sweep.csv.
struct SweepUnitResult {
  std::size_t unit = 0;  ///< cell * replicates + replicate
  std::size_t cell = 0;
  int replicate = 0;
  std::uint64_t seed = 0;
  std::size_t rows = 0;                ///< sweep.csv rows (trial x window x model x axis)
  std::size_t trials = 0;              ///< distinct trials
  std::size_t unconverged = 0;         ///< rows whose model did not converge (included, as in the study report)
  std::vector<double> median_abs_deg;  ///< per series: median |error| over the unit's windows; NaN when none
};

struct SweepResults {
  std::filesystem::path dir;
  nlohmann::json plan;  ///< sweep.json as read
  std::string plan_hash, sweep_file, preset, seeding, status;
  std::uint64_t seed = 0;
  int replicates = 1;
  int random_count = 0;
  std::size_t cell_count = 0, unit_count = 0;
  int shard_index = 1, shard_count = 1;
  std::optional<double> elapsed_s;  ///< wall time of the sweep (sweep.json elapsed_s), when recorded
  std::vector<std::string> models;
  std::vector<std::pair<std::string, std::string>> fixed;  ///< single-level grid keys and their value
  std::vector<SweepParameter> parameters;                  ///< swept: grid (>= 2 levels) then random, plan order
  std::vector<std::vector<SweepCellValue>> cells;          ///< [cell][parameter]
  std::vector<SweepSeries> series;                         ///< model x axis order of model_axes, then components
  std::vector<SweepUnitResult> units;                      ///< ascending unit index
  std::size_t rows = 0;                                    ///< data rows of sweep.csv
  std::size_t unconverged_rows = 0;
};

/// True when `dir` holds sweep.json and sweep.csv.
bool is_sweep_folder(const std::filesystem::path& dir);
/// True when the header of the CSV file at `path` is a sweep table's (cell, replicate, seed before the windows.csv
/// columns); false for any other file, including one that cannot be read.
bool is_sweep_table(const std::filesystem::path& path);

/// Reads sweep.json and sweep.csv of a sweep folder. Throws InputError naming the file and line for a malformed
/// sweep.json (not JSON, missing or mistyped fields), a malformed sweep.csv (missing columns, wrong field counts,
/// bad numbers, a cell or replicate outside the plan, parameter values that differ from the cell's in sweep.json)
/// and for a table without any unit.
SweepResults read_sweep_results(const std::filesystem::path& dir);

/// The same from the texts of sweep.json and sweep.csv; the names are used in messages (and dir stays empty).
SweepResults parse_sweep_results(const std::string& json_text, const std::string& json_name, std::string_view csv_text,
                                 const std::string& csv_name);

}  // namespace imualign::report
