#pragma once
// The result tables the report reads from a results folder (written by `imualign run` / `imualign stats`),
// read by column name so that added columns and reordering do not break the report.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace imualign::report {

/// A CSV file read as text cells, RFC 4180: quoted fields ("a,b", "" for a quote, line breaks) are supported.
struct TextTable {
  std::string file;  ///< name used in error messages
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;  ///< every row has header.size() cells
  std::vector<long> row_lines;                 ///< 1-based first line of each row, as parsed

  /// Index of a column by name, or -1.
  int column(const std::string& name) const;
  /// 1-based first line of a data row (quoted line breaks counted); row + 2 for a table not parsed from text.
  long line(std::size_t row) const { return row < row_lines.size() ? row_lines[row] : static_cast<long>(row) + 2; }
  /// 1-based line of a data row when no field holds a line break (header is line 1).
  static long line_of_row(std::size_t row) { return static_cast<long>(row) + 2; }
};

/// Parses CSV text; throws InputError(file, line, ...) for a row whose cell count differs from the header.
TextTable parse_text_csv(const std::string& text, const std::string& file);
/// Reads and parses a file; throws InputError when it cannot be read.
TextTable read_text_csv(const std::filesystem::path& path, const std::string& display_name);

/// The columns of angles.csv that the report draws, for one trial: its rows in file order (a trial's rows are
/// consecutive; a trial id that comes back after another trial starts a new entry). NaN for an empty cell.
struct KneeAngleCurves {
  std::string trial;
  std::vector<double> time_s, flexion_deg, optical_flexion_deg;
};

/// Parses angles.csv (RFC 4180 as parse_text_csv, other columns skipped) into its trials' curves. Throws
/// InputError(file, line) for a missing column trial, time_s, flexion_deg or optical_flexion_deg, a row whose field
/// count differs from the header, or a cell of those columns that is neither empty ("NA", "nan") nor a number.
/// A results folder of 18 trials holds 54,000 rows here, so this reads them without a string per cell (a
/// TextTable of them was half of `imualign report`'s time).
std::vector<KneeAngleCurves> parse_knee_angle_curves(std::string_view text, const std::string& file);

/// The error components of windows.csv: total angle and signed plane errors (degrees).
enum class Component { total, transverse, frontal, sagittal };
std::string to_string(Component c);
std::optional<Component> parse_component(const std::string& s);

/// One row of windows.csv (issue 3).
struct WindowRow {
  std::string trial, plane, excitation;
  std::string rom_deg;  ///< normalised spelling of the RoM level, e.g. "60"
  int window = 0;
  std::string model, axis;
  double x = 0, y = 0, z = 0;  ///< estimated axis in the bone's anatomical frame
  std::optional<double> err_deg, err_transverse_deg, err_frontal_deg, err_sagittal_deg;
  bool converged = true;
  std::string trust;                   ///< ok, weak_excitation, ...; empty in a windows.csv without the column
  std::optional<double> axis_sd_deg;   ///< empty when the column is absent
  long line = 0;  ///< line in windows.csv

  /// Signed error of a component (total is non-negative), or nullopt where it does not apply.
  std::optional<double> error(Component c) const;
  /// The level of a protocol factor: plane, excitation or rom_deg; throws InputError for another name.
  const std::string& level(const std::string& factor) const;
};

/// One row of stats.csv (issue 4); NaN for empty numeric cells.
struct StatRow {
  std::string test, model, axis, component, factor, group_a, group_b;
  double n_a = 0, n_b = 0, statistic = 0, df = 0, p = 0, p_adjusted = 0, effect = 0;
  std::string method;
  bool significant = false;
  long line = 0;
};

/// Everything the report reads. Only windows.csv is required.
struct ResultsFolder {
  std::filesystem::path dir;
  std::vector<WindowRow> windows;
  std::optional<std::vector<StatRow>> stats;  ///< stats.csv
  std::optional<TextTable> descriptives;      ///< descriptives.csv
  std::optional<TextTable> alignment;         ///< alignment.csv
  std::optional<nlohmann::json> run;          ///< run.json
  std::optional<TextTable> consensus;         ///< consensus.csv (marker-free studies)
  /// run.json says `truth: false`: a marker-free study, whose rows have axes but no errors.
  bool no_truth() const { return run && run->contains("truth") && (*run)["truth"].is_boolean() && !(*run)["truth"].get<bool>(); }
  std::optional<std::vector<KneeAngleCurves>> angles;  ///< angles.csv (the knee-angle stage)
};

/// Spelling of a RoM level shared by windows.csv and stats.csv ("60", "110"; "60.0" -> "60").
std::string normalise_rom(const std::string& s);

std::vector<WindowRow> read_windows(const std::filesystem::path& path, const std::string& display_name);
std::vector<StatRow> read_stats(const std::filesystem::path& path, const std::string& display_name);
/// Whether read_results_folder reads angles.csv, or leaves `angles` empty for the caller to read later with
/// read_knee_angle_curves (the report, so that `imualign run` can still be writing it while the other figures
/// are drawn).
enum class AnglesFile { read, later };

/// Reads a results folder; throws InputError naming the file when windows.csv is missing or any table is broken.
ResultsFolder read_results_folder(const std::filesystem::path& dir, AnglesFile angles = AnglesFile::read);

/// The curves of `dir`/angles.csv (parse_knee_angle_curves), or nothing when the folder has no angles.csv.
std::optional<std::vector<KneeAngleCurves>> read_knee_angle_curves(const std::filesystem::path& dir);

}  // namespace imualign::report
