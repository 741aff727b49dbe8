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
    text::Delimiter row_delimiter = delimiter;
    if (delimiter == text::Delimiter::tab && text::trim(line.text).find('\t') == std::string_view::npos) {
      row_delimiter = text::Delimiter::whitespace;
      // ... except a row whose only tabs end it: "0.01\t" under "time\tq" is a tab row with an empty last cell.
      if (unpadded(line.text).find('\t') != std::string_view::npos) {
        text::split_fields(unpadded(line.text), text::Delimiter::tab, fields, file, line.number);
        if (fields.size() >= ncols) row_delimiter = text::Delimiter::tab;
      }
    }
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
      // A gap is the whole cell ("NaN", "nan,nan,nan,nan"); a cell with some components missing ("1,,0,0", a row cut
      // after a comma) is no vector at all.
      std::size_t missing = 0;
      for (const auto p : parts) {
        cells.push_back(text::parse_number(p, file, line.number, labels[c], true));
        missing += std::isnan(cells.back()) ? 1 : 0;
      }
      if (missing != 0 && missing != parts.size())
        throw InputError(file, line.number,
                         fmt::format("column '{}': '{}' has {} of its {} {} components empty or NaN; expected all {} "
                                     "numbers, or a gap (an empty or NaN cell)",
                                     text::escaped(labels[c]), text::escaped(cell), missing, parts.size(),
                                     table.data_type, parts.size()));
    }
    if (times.size() >= 2 && !(times.back() > times[times.size() - 2]))
      throw InputError(file, line.number,
                       fmt::format("time does not increase: {:.17g} follows {:.17g} on line {}", times.back(),
                                   times[times.size() - 2], table.row_lines.back()));
    table.row_lines.push_back(line.number);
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
                     fmt::format("DataType is {}, not Quaternion: no orientation columns, so not IMU data (the table{}"
                                 " has columns {}{})",
                                 table.data_type, table.name.empty() ? "" : " '" + text::escaped(table.name) + "'",
                                 text::join_names(table.columns, 8),
                                 table.in_degrees ? "; inDegrees=yes: angles, e.g. joint angles" : ""));
  const int c = table.column(column);
  if (c < 0)
    throw InputError(
        table.source, table.labels_line,
        fmt::format("no column '{}' (columns: {})", text::escaped(column), text::join_names(table.columns)));
  const long rows = table.rows();
  if (rows == 0) throw InputError(table.source, table.labels_line, "no data rows after the column labels");
  const auto line_of = [&](long r) {
    return static_cast<std::size_t>(r) < table.row_lines.size() ? table.row_lines[static_cast<std::size_t>(r)] : 0L;
  };

  // The sample period for counting dropped samples: DataRate where it agrees with the median time step, else the
  // median step (dropped samples lengthen the span, not the median).
  std::optional<double> header_rate_hz;
  for (const auto& [key, value] : table.header)
    if (iequals(key, "DataRate")) header_rate_hz = text::try_parse_number(value).value;  // checked > 0 by parse_sto
  double period_s = header_rate_hz ? 1.0 / *header_rate_hz : 0.0;
  if (rows >= 2) {
    std::vector<double> steps(static_cast<std::size_t>(rows - 1));
    for (long r = 1; r < rows; ++r) steps[static_cast<std::size_t>(r - 1)] = table.time_s[r] - table.time_s[r - 1];
    const std::size_t mid = (steps.size() - 1) / 2;  // the lower median: of two steps, the shorter
    std::nth_element(steps.begin(), steps.begin() + static_cast<long>(mid), steps.end());
    const double median_step = steps[mid];
    if (!(period_s > 0.0) || std::abs(median_step - period_s) > kStoStepJitterPeriods * period_s)
      period_s = median_step;
  }

  ImuTable imu;
  imu.source = table.source;
  imu.format = "sto";
  imu.sensor = column;
  std::vector<double> time;
  time.reserve(static_cast<std::size_t>(rows));
  imu.global_from_sensor.reserve(static_cast<std::size_t>(rows));
  const Eigen::Quaterniond nan_quat(kNaN, kNaN, kNaN, kNaN);
  long zero = 0, empty = 0;
  for (long r = 0; r < rows; ++r) {
    if (r > 0) {
      // Rows on a uniform time base: a step of k periods is k - 1 dropped samples.
      const double periods = (table.time_s[r] - table.time_s[r - 1]) / period_s;
      const double whole = std::round(periods);
      if (!std::isfinite(periods) || whole < 1.0 || std::abs(periods - whole) > kStoStepJitterPeriods ||
          static_cast<double>(imu.dropped_samples) + (whole - 1.0) > static_cast<double>(kStoMaxInsertedPerRow * rows))
        throw InputError(table.source, line_of(r),
                         fmt::format("time steps from {:.17g} to {:.17g} s, {:.4g} sample periods of {:.6g} s: "
                                     "expected a whole number of periods (a uniformly sampled recording, gaps a few "
                                     "rows long)",
                                     table.time_s[r - 1], table.time_s[r], periods, period_s));
      for (long k = 1; k < static_cast<long>(whole); ++k) {
        time.push_back(kNaN);
        imu.global_from_sensor.push_back(nan_quat);
        ++imu.dropped_samples;
      }
    }
    const Eigen::Index k = static_cast<Eigen::Index>(c) * 4;
    const Eigen::Vector4d wxyz = table.values.row(r).segment<4>(k).transpose();
    Eigen::Quaterniond q = nan_quat;
    if (wxyz.hasNaN()) {
      ++empty;  // the reader keeps only whole-cell gaps
    } else if ((wxyz.array() == 0.0).all()) {
      ++zero;  // an all-zero quaternion is a writer's placeholder, not an orientation
    } else {
      const double n = wxyz.stableNorm();  // no overflow for components near 1e300
      if (!(std::abs(n - 1.0) <= kStoQuaternionNormTolerance))
        throw InputError(
            table.source, line_of(r),
            fmt::format("column '{}': quaternion ({:g}, {:g}, {:g}, {:g}) has norm {:.6g}; expected a "
                        "unit quaternion (w, x, y, z) within {} (not an orientation: another column or "
                        "quantity?)",
                        text::escaped(column), wxyz[0], wxyz[1], wxyz[2], wxyz[3], n, kStoQuaternionNormTolerance));
      q = Eigen::Quaterniond(wxyz[0] / n, wxyz[1] / n, wxyz[2] / n, wxyz[3] / n);
    }
    time.push_back(table.time_s[r]);
    imu.global_from_sensor.push_back(q);
  }
  imu.time_s = Eigen::Map<const Eigen::VectorXd>(time.data(), static_cast<Eigen::Index>(time.size()));
  // The rate over the whole span, dropped samples counted; DataRate where it agrees (as parse_sto).
  if (rows >= 2) {
    const double span_rate_hz = static_cast<double>(imu.samples() - 1) / (table.time_s[rows - 1] - table.time_s[0]);
    const bool header_agrees =
        header_rate_hz && std::abs(span_rate_hz - *header_rate_hz) <= kDataRateAgreementRelative * *header_rate_hz;
    imu.rate_hz = header_agrees ? *header_rate_hz : span_rate_hz;
    imu.rate_source = header_agrees ? "header" : "time column";
  } else {
    imu.rate_hz = table.rate_hz;
    imu.rate_source = table.rate_source;
  }
  imu.info.emplace_back("header", table.header_form);
  imu.info.emplace_back("DataType", table.data_type);
  for (const std::string& w : table.warnings)  // DataRate against a span that lacked the dropped samples: moot
    if (!(imu.rate_source == "header" && w.rfind("DataRate ", 0) == 0)) imu.warnings.push_back(w);
  if (zero > 0) imu.warnings.push_back(fmt::format("{} all-zero quaternions read as gaps", zero));
  if (empty > 0) imu.warnings.push_back(fmt::format("{} empty or NaN quaternion cells read as gaps", empty));
  if (imu.dropped_samples > 0)
    imu.warnings.push_back(
        fmt::format("{} samples missing from the time column inserted as gaps", imu.dropped_samples));
  return imu;
}

ImuTable read_sto_orientation(const std::filesystem::path& path, const std::string& column) {
  return sto_orientation(read_sto(path), column);
}

}  // namespace imualign
