#include "imualign/io/tables/windows_table.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/core/text.h"
#include "imualign/io/tables/csv.h"

namespace imualign {
namespace {

// clang-format off
constexpr std::array<std::string_view, 21> kColumns = {
    "trial", "plane", "excitation", "rom_deg", "window", "start", "model", "axis", "x", "y", "z", "err_deg",
    "err_transverse_deg", "err_frontal_deg", "err_sagittal_deg", "sensor_x", "sensor_y", "sensor_z", "cost",
    "iterations", "converged"};
// clang-format on
const std::vector<std::string> kModels = {"hinge_norm", "hinge_rotation", "two_axes", "two_axes_pca", "knee_2dof"};
const std::vector<std::string> kAxes = {"femur_flexion", "tibia_rotation"};

double parse_cell_number(const std::string& s, bool allow_empty, const std::string& column, const std::string& file,
                    long line) {
  if (s.empty() || s == "NaN" || s == "nan" || s == "NA") {
    if (allow_empty) return std::numeric_limits<double>::quiet_NaN();
    throw InputError(file, line, fmt::format("column {}: a number is required, found '{}'", column, s));
  }
  double v = 0.0;
  const char* begin = s.data();
  const char* end = s.data() + s.size();
  if (*begin == '+') ++begin;
  const auto [ptr, ec] = std::from_chars(begin, end, v);
  if (ec != std::errc() || ptr != end || !std::isfinite(v))
    throw InputError(file, line, fmt::format("column {}: '{}' is not a finite number", column, s));
  return v;
}

}  // namespace

stats::WindowsTable parse_windows_table(std::string_view text, const std::string& file) {
  if (text.size() >= 3 && text.substr(0, 3) == "\xEF\xBB\xBF") text.remove_prefix(3);
  require_utf8(text, file);
  stats::WindowsTable table;
  table.source = file;
  if (text.empty()) throw InputError(file, 0, "empty file (no header)");
  std::size_t pos = 0;
  long next_line = 1;
  const std::vector<std::string> header = read_csv_record(text, pos, next_line, file);
  const std::size_t header_size = header.size();
  std::vector<int> index;  // header position of each required column
  for (std::string_view name : kColumns) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw InputError(file, 1, fmt::format("missing column '{}' in the header", name));
    index.push_back(static_cast<int>(it - header.begin()));
  }
  while (pos < text.size()) {
    const long line_no = next_line;
    const std::vector<std::string> cells = read_csv_record(text, pos, next_line, file);
    if (cells.size() == 1 && cells[0].empty()) continue;  // a blank line
    if (cells.size() != header_size)
      throw InputError(file, line_no, fmt::format("{} fields, the header has {}", cells.size(), header_size));
    auto cell = [&](int column) -> const std::string& { return cells[index[column]]; };
    auto number = [&](int column, bool allow_empty) {
      return parse_cell_number(cell(column), allow_empty, std::string(kColumns[column]), file, line_no);
    };
    stats::WindowsRow row;
    row.line = line_no;
    row.trial = cell(0);
    row.plane = cell(1);
    row.excitation = cell(2);
    row.rom_deg = number(3, false);
    const double window = number(4, false);
    if (window != std::floor(window)) throw InputError(file, line_no, "column window: not an integer");
    if (window < 0 || window > std::numeric_limits<int>::max())
      throw InputError(file, line_no, fmt::format("column window: {} is not a window number (0 to {})", window,
                                                  std::numeric_limits<int>::max()));
    row.window = static_cast<int>(window);
    row.model = cell(6);
    if (std::find(kModels.begin(), kModels.end(), row.model) == kModels.end())
      throw InputError(
          file, line_no,
          fmt::format("column model: unknown model '{}' (expected {})", row.model, fmt::join(kModels, ", ")));
    row.axis = cell(7);
    if (std::find(kAxes.begin(), kAxes.end(), row.axis) == kAxes.end())
      throw InputError(
          file, line_no,
          fmt::format("column axis: unknown axis '{}' (expected femur_flexion or tibia_rotation)", row.axis));
    if (row.trial.empty() || row.plane.empty() || row.excitation.empty())
      throw InputError(file, line_no, "trial, plane and excitation must not be empty");
    // err_deg may be empty for a window the model could not estimate; the statistics count it as missing.
    row.err_deg = number(11, true);
    row.err_transverse_deg = number(12, true);
    row.err_frontal_deg = number(13, true);
    row.err_sagittal_deg = number(14, true);
    const std::string& converged = cell(20);
    if (converged == "1" || converged == "true" || converged == "TRUE" || converged == "True") {
      row.converged = true;
    } else if (converged == "0" || converged == "false" || converged == "FALSE" || converged == "False") {
      row.converged = false;
    } else {
      throw InputError(file, line_no,
                       fmt::format("column converged: expected 0/1 or true/false, found '{}'", converged));
    }
    table.rows.push_back(std::move(row));
  }
  return table;
}

stats::WindowsTable read_windows_table(const std::filesystem::path& path, const std::string& display_name) {
  const std::string name = display_name.empty() ? path.string() : display_name;
  return parse_windows_table(read_text_file(path, name), name);
}

}  // namespace imualign
