#include "imualign/core/first_use.h"
#include "imualign/formats/sto.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <optional>

#include "imualign/core/error.h"
#include "imualign/core/file_read.h"
#include "imualign/formats/text_lines.h"
#include "imualign/core/numeric_constants.h"

namespace imualign {
namespace {

/// DataRate against (rows - 1) / time span: printed times keep this within 0.1 %; beyond 1 % the header is wrong.
constexpr double kDataRateAgreementRelative = 0.01;
/// `range a b` against the first and last time, relative to the span: a SIMM header prints them with ~6 digits.
constexpr double kRangeAgreementRelative = 1e-4;

using text::iequals;

std::optional<long> whole_number(std::string_view s) {
  const text::NumberParse r = text::try_parse_number(text::trim(s));
  if (!r.ok || std::isnan(r.value) || r.value < 0 || r.value != std::floor(r.value) || r.value > 1e12)
    return std::nullopt;
  return static_cast<long>(r.value);
}

}  // namespace

int StoTable::column(std::string_view label) const {
  for (std::size_t i = 0; i < columns.size(); ++i)
    if (columns[i] == label) return static_cast<int>(i);
  return -1;
}

StoTable parse_sto(std::string_view text, const std::string& display_name) {
  std::string utf8_storage;  // the text re-encoded when it is not UTF-8
  bool not_utf8 = false;
  text = text::utf8_text(text, utf8_storage, not_utf8, display_name);
  const std::string& file = display_name;
  StoTable table;
  table.source = file;
  if (not_utf8) table.warnings.push_back(text::kNotUtf8Warning);
  text::LineReader reader(text, file);
  text::Line line;

  // Header up to `endheader`.
  std::optional<long> n_rows, n_columns, version;
  std::optional<double> data_rate;
  std::optional<std::pair<double, double>> range;
  long n_rows_line = 0, n_columns_line = 0;
  bool simm = false, ended = false, first = true, data_type_given = false;
  while (reader.next(line)) {
    const std::string_view t = text::trim(line.text);
    if (iequals(t, "endheader")) {
      ended = true;
      break;
    }
    if (t.empty()) {
      first = false;
      continue;
    }
    const std::size_t eq = t.find('=');
    std::string_view key, value;
    if (eq != std::string_view::npos) {
      key = text::trim(t.substr(0, eq));
      value = text::trim(t.substr(eq + 1));
    } else {
      std::size_t sp = 0;
      while (sp < t.size() && !text::is_blank(t[sp])) ++sp;
      key = t.substr(0, sp);
      value = text::trim(t.substr(sp));
      if (first && !iequals(key, "name") && !iequals(key, "datacolumns") && !iequals(key, "datarows") &&
          !iequals(key, "range")) {
        table.name = std::string(t);  // "Results", "Coordinates", ...
        first = false;
        continue;
      }
    }
    first = false;
    table.header.emplace_back(std::string(key), std::string(value));
    const auto count = [&](const char* what) {
      const auto n = whole_number(value);
      if (!n)
        throw InputError(file, line.number,
                         fmt::format("{}: expected a whole number, found '{}'", what, text::escaped(value)));
      return *n;
    };
    if (iequals(key, "name")) {
      table.name = std::string(value);
    } else if (iequals(key, "version")) {
      version = count("version");
    } else if (iequals(key, "nRows") || iequals(key, "datarows")) {
      n_rows = count(std::string(key).c_str());
      n_rows_line = line.number;
      simm |= iequals(key, "datarows");
    } else if (iequals(key, "nColumns") || iequals(key, "datacolumns")) {
      n_columns = count(std::string(key).c_str());
      n_columns_line = line.number;
      simm |= iequals(key, "datacolumns");
    } else if (iequals(key, "inDegrees")) {
      if (iequals(value, "yes"))
        table.in_degrees = true;
      else if (iequals(value, "no"))
        table.in_degrees = false;
      else
        throw InputError(file, line.number,
                         fmt::format("inDegrees: expected yes or no, found '{}'", text::escaped(value)));
    } else if (iequals(key, "DataRate")) {
      const text::NumberParse r = text::try_parse_number(value);
      if (!r.ok || !(r.value > 0.0))
        throw InputError(file, line.number,
                         fmt::format("DataRate: expected a positive number, found '{}'", text::escaped(value)));
      data_rate = r.value;
    } else if (iequals(key, "DataType")) {
      if (iequals(value, "double"))
        table.components = 1;
      else if (iequals(value, "Vec3"))
        table.components = 3;
      else if (iequals(value, "Quaternion"))
        table.components = 4;
      else
        throw InputError(file, line.number,
                         fmt::format("DataType '{}' not supported (double, Vec3, Quaternion)", text::escaped(value)));
      table.data_type = std::string(value);
      data_type_given = true;
    } else if (iequals(key, "range")) {
      std::vector<std::string_view> parts;
      text::split_fields(value, text::Delimiter::whitespace, parts, file, line.number);
      const text::NumberParse a = parts.size() == 2 ? text::try_parse_number(parts[0]) : text::NumberParse{};
      const text::NumberParse b = parts.size() == 2 ? text::try_parse_number(parts[1]) : text::NumberParse{};
      if (!a.ok || !b.ok || std::isnan(a.value) || std::isnan(b.value))
        throw InputError(file, line.number,
                         fmt::format("range: expected two numbers, found '{}'", text::escaped(value)));
      range = std::pair{a.value, b.value};
    }
  }
  if (!ended)
    throw InputError(file, reader.line_number() + 1, "file ends before 'endheader' (not an OpenSim STO/MOT table)");
  table.header_form = version ? fmt::format("version {}", *version) : simm ? "SIMM" : "unversioned";

  // Column labels.
  if (!reader.next_nonblank(line))
    throw InputError(file, reader.line_number() + 1, "file ends before the column labels after 'endheader'");
  table.labels_line = line.number;
  // Leading blanks (tabs included) are padding: time is never empty, so "\ttime\t..." starts with time.
  const auto unpadded = [](std::string_view l) {
    while (!l.empty() && text::is_blank(l.front())) l.remove_prefix(1);
    return l;
  };
  const text::Delimiter delimiter = unpadded(line.text).find('\t') != std::string_view::npos
                                        ? text::Delimiter::tab
                                        : text::Delimiter::whitespace;
  std::vector<std::string_view> fields;
  text::split_fields(unpadded(line.text), delimiter, fields, file, line.number);
  std::vector<std::string> labels;
  for (const auto f : fields) labels.emplace_back(text::trim(f));
  while (!labels.empty() && labels.back().empty()) labels.pop_back();
  if (labels.empty() || !iequals(labels[0], "time"))
    throw InputError(file, line.number,
                     fmt::format("expected the first column label to be 'time', found '{}'",
                                 text::escaped(labels.empty() ? std::string() : labels[0])));
  FirstUse first_use;
  (void)first_use.add(labels[0], 0);
  for (std::size_t c = 1; c < labels.size(); ++c) {
    if (labels[c].empty()) throw InputError(file, line.number, fmt::format("column {} has an empty label", c + 1));
    if (first_use.add(labels[c], c))
      throw InputError(file, line.number, fmt::format("duplicated column label '{}'", text::escaped(labels[c])));
  }
  table.columns.assign(labels.begin() + 1, labels.end());
  const std::size_t ncols = labels.size();
  std::size_t width = (ncols - 1) * static_cast<std::size_t>(table.components);

  // Rows.
  std::vector<double> times, cells;
  std::vector<std::string_view> parts;
  while (reader.next(line)) {
    if (text::is_blank_line(line.text)) continue;
    // Tab-separated labels over blank-separated rows (writers that align the numbers with spaces): a row without a
    // tab is split at runs of blanks.
    const text::Delimiter row_delimiter = delimiter == text::Delimiter::tab &&
                                                  text::trim(line.text).find('\t') == std::string_view::npos
                                              ? text::Delimiter::whitespace
                                              : delimiter;
    text::split_fields(unpadded(line.text), row_delimiter, fields, file, line.number);
    std::size_t last = fields.size();
    while (last > ncols && text::is_blank_line(fields[last - 1])) --last;
    if (last != ncols)
      throw InputError(file, line.number,
                       fmt::format("expected {} fields (as in the column labels at line {}), found {}", ncols,
                                   table.labels_line, last));
    if (times.empty() && !data_type_given && ncols > 1) {
      // No DataType line: cells "a,b,c" or "w,x,y,z" in the first row say Vec3 or Quaternion (OpenSim 4 writes
      // DataType, but tables passed through other tools lose it).
      // The first cell that holds numbers (a gap cell, empty or NaN, says nothing).
      std::string_view cell;
      for (std::size_t c = 1; c < ncols && cell.empty(); ++c) {
        const std::string_view f = text::trim(fields[c]);
        if (!f.empty() && !iequals(f, "nan")) cell = f;
      }
      const auto commas = std::count(cell.begin(), cell.end(), ',');
      if (commas == 2 || commas == 3) {
        table.components = static_cast<int>(commas) + 1;
        table.data_type = commas == 2 ? "Vec3" : "Quaternion";
        width = (ncols - 1) * static_cast<std::size_t>(table.components);
        table.warnings.push_back(
            fmt::format("no DataType in the header: {} inferred from line {}", table.data_type, line.number));
      }
    }
    times.push_back(text::parse_number(fields[0], file, line.number, "time", false));
    for (std::size_t c = 1; c < ncols; ++c) {
      if (table.components == 1) {
        cells.push_back(text::parse_number(fields[c], file, line.number, labels[c], true));
        continue;
      }
      const std::string_view cell = text::trim(fields[c]);
      if (cell.empty() || iequals(cell, "nan")) {
        for (int k = 0; k < table.components; ++k) cells.push_back(kNaN);
        continue;
      }
      text::split_fields(cell, text::Delimiter::comma, parts, file, line.number);
      if (parts.size() != static_cast<std::size_t>(table.components))
        throw InputError(file, line.number,
                         fmt::format("column '{}': expected {} comma-separated numbers ({}), found {}",
                                     text::escaped(labels[c]), table.components, table.data_type, parts.size()));
      for (const auto p : parts) cells.push_back(text::parse_number(p, file, line.number, labels[c], true));
    }
  }
  const long rows = static_cast<long>(times.size());
  table.time_s = Eigen::Map<const Eigen::VectorXd>(times.data(), rows);
  table.values.resize(rows, static_cast<Eigen::Index>(width));
  for (long r = 0; r < rows; ++r)
    for (std::size_t c = 0; c < width; ++c)
      table.values(r, static_cast<Eigen::Index>(c)) = cells[static_cast<std::size_t>(r) * width + c];

  // Header counts against the data: the data win.
  if (n_rows && *n_rows != rows)
    table.warnings.push_back(
        fmt::format("line {}: header says {} rows, the table has {}; using {}", n_rows_line, *n_rows, rows, rows));
  if (n_columns && *n_columns != static_cast<long>(ncols))
    table.warnings.push_back(fmt::format("line {}: header says {} columns, the table has {} (with time); using {}",
                                         n_columns_line, *n_columns, ncols, ncols));
  for (long r = 1; r < rows; ++r)
    if (!(times[static_cast<std::size_t>(r)] > times[static_cast<std::size_t>(r) - 1])) {
      table.warnings.push_back(fmt::format("time does not increase at data row {}", r + 1));
      break;
    }
  const std::optional<double> span_rate =
      rows >= 2 && times.back() > times.front()
          ? std::optional<double>(static_cast<double>(rows - 1) / (times.back() - times.front()))
          : std::nullopt;
  if (data_rate) {
    table.rate_hz = *data_rate;
    table.rate_source = "header";
    if (span_rate && std::abs(*span_rate - *data_rate) > kDataRateAgreementRelative * *data_rate) {
      table.warnings.push_back(fmt::format("DataRate {} Hz disagrees with the time column ({:.6g} Hz); using {:.6g}",
                                           *data_rate, *span_rate, *span_rate));
      table.rate_hz = *span_rate;
      table.rate_source = "time column";
    }
  } else if (span_rate) {
    table.rate_hz = *span_rate;
    table.rate_source = "time column";
  }
  if (range && rows >= 1) {
    const double scale = std::max({1.0, std::abs(range->first), std::abs(range->second)});
    if (std::abs(range->first - times.front()) > kRangeAgreementRelative * scale ||
        std::abs(range->second - times.back()) > kRangeAgreementRelative * scale)
      table.warnings.push_back(fmt::format("header range {} {} disagrees with the time column ({} to {})", range->first,
                                           range->second, times.front(), times.back()));
  }
  if (rows == 0) table.warnings.push_back("no data rows");
  return table;
}

StoTable read_sto(const std::filesystem::path& path) {
  const std::string name = path.string();
  const FileBytes text = read_file_bytes(path, name);
  return parse_sto(text.view(), name);
}

ImuTable sto_orientation(const StoTable& table, const std::string& column) {
  if (table.components != 4)
    throw InputError(table.source, table.labels_line,
                     fmt::format("DataType is {}, not Quaternion: no orientation columns", table.data_type));
  const int c = table.column(column);
  if (c < 0)
    throw InputError(
        table.source, table.labels_line,
        fmt::format("no column '{}' (columns: {})", text::escaped(column), text::join_names(table.columns)));
  ImuTable imu;
  imu.source = table.source;
  imu.format = "sto";
  imu.sensor = column;
  imu.rate_hz = table.rate_hz;
  imu.rate_source = table.rate_source;
  imu.time_s = table.time_s;
  imu.global_from_sensor.reserve(static_cast<std::size_t>(table.rows()));
  long zero = 0;
  for (long r = 0; r < table.rows(); ++r) {
    const Eigen::Index k = static_cast<Eigen::Index>(c) * 4;
    Eigen::Quaterniond q(table.values(r, k), table.values(r, k + 1), table.values(r, k + 2), table.values(r, k + 3));
    const double n = q.norm();
    if (!std::isfinite(n) || n < 1e-6) {
      if (std::isfinite(n)) ++zero;
      q = Eigen::Quaterniond(kNaN, kNaN, kNaN, kNaN);
    } else {
      q.coeffs() /= n;
    }
    imu.global_from_sensor.push_back(q);
  }
  imu.info.emplace_back("header", table.header_form);
  imu.info.emplace_back("DataType", table.data_type);
  imu.warnings = table.warnings;
  if (zero > 0) imu.warnings.push_back(fmt::format("{} all-zero quaternions read as gaps", zero));
  return imu;
}

ImuTable read_sto_orientation(const std::filesystem::path& path, const std::string& column) {
  return sto_orientation(read_sto(path), column);
}

}  // namespace imualign
