#include "imualign/report/results_tables.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <optional>

#include "imualign/core/error.h"
#include "imualign/core/text.h"
#include "imualign/io/tables/csv.h"

namespace imualign::report {
namespace {

/// A numeric cell of a results table: false when it is neither empty ("", "NA", "nan", "NaN": `value` nullopt) nor
/// a number.
bool parse_number_cell(std::string_view s, std::optional<double>& value) {
  value.reset();
  if (s.empty() || s == "NA" || s == "nan" || s == "NaN") return true;
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) return false;
  value = v;
  return true;
}

struct Columns {
  const TextTable& table;
  std::size_t row;
  const std::string& cell(const std::string& name, bool required) const {
    static const std::string kEmpty;
    const int c = table.column(name);
    if (c < 0) {
      if (required) throw InputError(table.file, 1, fmt::format("missing column '{}'", name));
      return kEmpty;
    }
    return table.rows[row][static_cast<std::size_t>(c)];
  }
  std::optional<double> number(const std::string& name, bool required) const {
    const std::string& s = cell(name, required);
    std::optional<double> v;
    if (!parse_number_cell(s, v))
      throw InputError(table.file, table.line(row), fmt::format("column '{}': expected a number, got '{}'", name, s));
    return v;
  }
  double number_or_nan(const std::string& name) const {
    return number(name, false).value_or(std::numeric_limits<double>::quiet_NaN());
  }
  bool flag(const std::string& name, bool fallback) const {
    const std::string& s = cell(name, false);
    if (s.empty()) return fallback;
    if (s == "1" || s == "true") return true;
    if (s == "0" || s == "false") return false;
    throw InputError(table.file, table.line(row),
                     fmt::format("column '{}': expected 0/1 or true/false, got '{}'", name, s));
  }
};

}  // namespace

int TextTable::column(const std::string& name) const {
  for (std::size_t i = 0; i < header.size(); ++i)
    if (header[i] == name) return static_cast<int>(i);
  return -1;
}

TextTable parse_text_csv(const std::string& text, const std::string& file) {
  TextTable table;
  table.file = file;
  std::size_t pos = text.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0;  // UTF-8 byte-order mark
  if (pos >= text.size()) throw InputError(file, 1, "empty file: expected a header line");
  require_utf8(std::string_view(text).substr(pos), file);
  long line = 1;
  table.header = read_csv_record(text, pos, line, file);
  while (pos < text.size()) {
    const long start_line = line;
    std::vector<std::string> cells = read_csv_record(text, pos, line, file);
    if (cells.size() == 1 && cells[0].empty()) {
      if (text.find_first_not_of(" \t\r\n", pos) == std::string::npos) break;  // blank lines at the end
      throw InputError(file, start_line, "blank line between rows");
    }
    if (cells.size() != table.header.size())
      throw InputError(file, start_line,
                       fmt::format("expected {} fields as in the header, found {}", table.header.size(), cells.size()));
    table.rows.push_back(std::move(cells));
    table.row_lines.push_back(start_line);
  }
  return table;
}

namespace {

constexpr std::string_view kBlanks = " \t";

std::string_view trim_blanks(std::string_view v) {
  const std::size_t b = v.find_first_not_of(kBlanks);
  if (b == std::string_view::npos) return {};
  return v.substr(b, v.find_last_not_of(kBlanks) - b + 1);
}

/// The fields of one record starting at text[pos], as views: a record without a double quote is split in place
/// (every row imualign writes); one with a quote goes through read_csv_record, whose cells `owned` then keeps.
void next_record(std::string_view text, std::size_t& pos, long& line, const std::string& file,
                 std::vector<std::string_view>& fields, std::vector<std::string>& owned) {
  fields.clear();
  std::size_t end = text.find('\n', pos);
  if (end == std::string_view::npos) end = text.size();
  std::string_view record = text.substr(pos, end - pos);
  if (record.find('"') != std::string_view::npos) {
    owned = read_csv_record(text, pos, line, file);
    for (const std::string& cell : owned) fields.push_back(cell);
    return;
  }
  if (!record.empty() && record.back() == '\r') record.remove_suffix(1);
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = record.find(',', start);
    fields.push_back(trim_blanks(record.substr(start, comma == std::string_view::npos ? record.npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  pos = end < text.size() ? end + 1 : end;
  ++line;
}

double angle_cell(std::string_view cell, const char* column, const std::string& file, long line) {
  std::optional<double> v;
  if (!parse_number_cell(cell, v))
    throw InputError(file, line,
                     fmt::format("column '{}': expected a number or an empty cell, got '{}'", column, cell));
  return v.value_or(std::numeric_limits<double>::quiet_NaN());
}

}  // namespace

std::vector<KneeAngleCurves> parse_knee_angle_curves(std::string_view text, const std::string& file) {
  std::size_t pos = text.rfind("\xEF\xBB\xBF", 0) == 0 ? 3 : 0;  // UTF-8 byte-order mark
  if (pos >= text.size()) throw InputError(file, 1, "empty file: expected a header line");
  require_utf8(text.substr(pos), file);
  long line = 1;
  const std::vector<std::string> header = read_csv_record(text, pos, line, file);
  auto column = [&](const char* name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end())
      throw InputError(file, 1, "angles.csv needs the columns trial, time_s, flexion_deg, optical_flexion_deg");
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t c_trial = column("trial"), c_time = column("time_s"), c_imu = column("flexion_deg"),
                    c_opt = column("optical_flexion_deg");
  std::vector<KneeAngleCurves> trials;
  std::vector<std::string_view> fields;
  std::vector<std::string> owned;
  while (pos < text.size()) {
    const long start_line = line;
    next_record(text, pos, line, file, fields, owned);
    if (fields.size() == 1 && fields[0].empty()) {
      if (text.find_first_not_of(" \t\r\n", pos) == std::string_view::npos) break;  // blank lines at the end
      throw InputError(file, start_line, "blank line between rows");
    }
    if (fields.size() != header.size())
      throw InputError(file, start_line,
                       fmt::format("expected {} fields as in the header, found {}", header.size(), fields.size()));
    const std::string_view id = fields[c_trial];
    if (trials.empty() || trials.back().trial != id) trials.push_back({std::string(id), {}, {}, {}});
    KneeAngleCurves& t = trials.back();
    t.time_s.push_back(angle_cell(fields[c_time], "time_s", file, start_line));
    t.flexion_deg.push_back(angle_cell(fields[c_imu], "flexion_deg", file, start_line));
    t.optical_flexion_deg.push_back(angle_cell(fields[c_opt], "optical_flexion_deg", file, start_line));
  }
  return trials;
}

TextTable read_text_csv(const std::filesystem::path& path, const std::string& display_name) {
  return parse_text_csv(read_text_file(path, display_name), display_name);
}

std::string to_string(Component c) {
  switch (c) {
    case Component::total:
      return "total";
    case Component::transverse:
      return "transverse";
    case Component::frontal:
      return "frontal";
    case Component::sagittal:
      return "sagittal";
  }
  return "?";
}

std::optional<Component> parse_component(const std::string& s) {
  for (Component c : {Component::total, Component::transverse, Component::frontal, Component::sagittal})
    if (to_string(c) == s) return c;
  return std::nullopt;
}

std::optional<double> WindowRow::error(Component c) const {
  switch (c) {
    case Component::total:
      return err_deg;
    case Component::transverse:
      return err_transverse_deg;
    case Component::frontal:
      return err_frontal_deg;
    case Component::sagittal:
      return err_sagittal_deg;
  }
  return std::nullopt;
}

const std::string& WindowRow::level(const std::string& factor) const {
  if (factor == "plane") return plane;
  if (factor == "excitation") return excitation;
  if (factor == "rom_deg") return rom_deg;
  throw InputError(fmt::format("unknown protocol factor '{}' (expected plane, excitation or rom_deg)", factor));
}

std::string normalise_rom(const std::string& s) {
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) return s;
  return fmt::format("{:g}", v);
}

std::vector<WindowRow> read_windows(const std::filesystem::path& path, const std::string& display_name) {
  const TextTable table = read_text_csv(path, display_name);
  std::vector<WindowRow> rows;
  rows.reserve(table.rows.size());
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const Columns c{table, r};
    WindowRow w;
    w.line = table.line(r);
    w.trial = c.cell("trial", true);
    w.plane = c.cell("plane", true);
    w.excitation = c.cell("excitation", true);
    w.rom_deg = normalise_rom(c.cell("rom_deg", true));
    w.window = static_cast<int>(c.number("window", true).value_or(0));
    w.model = c.cell("model", true);
    w.axis = c.cell("axis", true);
    w.x = c.number_or_nan("x");
    w.y = c.number_or_nan("y");
    w.z = c.number_or_nan("z");
    w.err_deg = c.number("err_deg", true);
    w.err_transverse_deg = c.number("err_transverse_deg", true);
    w.err_frontal_deg = c.number("err_frontal_deg", true);
    w.err_sagittal_deg = c.number("err_sagittal_deg", true);
    w.converged = c.flag("converged", true);
    w.trust = c.cell("trust", false);
    w.axis_sd_deg = c.number("axis_sd_deg", false);
    if (w.model.empty() || w.axis.empty()) throw InputError(table.file, w.line, "empty 'model' or 'axis' field");
    rows.push_back(std::move(w));
  }
  return rows;
}

std::vector<StatRow> read_stats(const std::filesystem::path& path, const std::string& display_name) {
  const TextTable table = read_text_csv(path, display_name);
  std::vector<StatRow> rows;
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const Columns c{table, r};
    StatRow s;
    s.line = table.line(r);
    s.test = c.cell("test", true);
    s.model = c.cell("model", false);
    s.axis = c.cell("axis", false);
    s.component = c.cell("component", false);
    s.factor = c.cell("factor", false);
    s.group_a = c.cell("group_a", false);
    s.group_b = c.cell("group_b", false);
    if (s.factor == "rom_deg") {
      s.group_a = normalise_rom(s.group_a);
      s.group_b = normalise_rom(s.group_b);
    }
    s.n_a = c.number_or_nan("n_a");
    s.n_b = c.number_or_nan("n_b");
    s.statistic = c.number_or_nan("statistic");
    // F tests write "df1;df2" in the df column: the report shows the first.
    const std::string df = c.cell("df", false);
    s.df = df.empty() ? std::numeric_limits<double>::quiet_NaN() : std::atof(df.substr(0, df.find(';')).c_str());
    s.p = c.number_or_nan("p");
    s.p_adjusted = c.number_or_nan("p_adjusted");
    s.effect = c.number_or_nan("effect");
    s.method = c.cell("method", false);
    s.significant = c.flag("significant", false);
    rows.push_back(std::move(s));
  }
  return rows;
}

std::optional<std::vector<KneeAngleCurves>> read_knee_angle_curves(const std::filesystem::path& dir) {
  const auto p = dir / "angles.csv";
  if (!std::filesystem::is_regular_file(p)) return std::nullopt;
  return parse_knee_angle_curves(read_text_file(p, p.string()), p.string());
}

ResultsFolder read_results_folder(const std::filesystem::path& dir, AnglesFile angles) {
  ResultsFolder folder;
  folder.dir = dir;
  const auto windows = dir / "windows.csv";
  if (!std::filesystem::is_regular_file(windows))
    throw InputError(windows.string(), 0,
                     "no windows.csv in the results folder: run `imualign run study.yaml` first, or name the folder "
                     "that holds windows.csv");
  folder.windows = read_windows(windows, windows.string());
  if (folder.windows.empty()) throw InputError(windows.string(), 2, "windows.csv has no data rows");
  if (const auto p = dir / "stats.csv"; std::filesystem::is_regular_file(p)) folder.stats = read_stats(p, p.string());
  if (const auto p = dir / "descriptives.csv"; std::filesystem::is_regular_file(p))
    folder.descriptives = read_text_csv(p, p.string());
  if (const auto p = dir / "alignment.csv"; std::filesystem::is_regular_file(p))
    folder.alignment = read_text_csv(p, p.string());
  if (angles == AnglesFile::read) folder.angles = read_knee_angle_curves(dir);
  if (const auto p = dir / "consensus.csv"; std::filesystem::is_regular_file(p))
    folder.consensus = read_text_csv(p, p.string());
  if (const auto p = dir / "run.json"; std::filesystem::is_regular_file(p)) {
    try {
      folder.run = nlohmann::json::parse(read_text_file(p, p.string()));
    } catch (const nlohmann::json::exception& e) {
      throw InputError(p.string(), 0, fmt::format("not valid JSON: {}", e.what()));
    }
  }
  return folder;
}

}  // namespace imualign::report
