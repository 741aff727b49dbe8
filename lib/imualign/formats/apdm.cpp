#include "imualign/core/first_use.h"
#include "imualign/formats/apdm.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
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

/// Standard gravity (CGPM 1901), m/s^2 per g.

/// A time step of k median steps (k >= 2, within this fraction of a step of a whole number) is k - 1 dropped
/// samples; other steps longer than 1 + this fraction are counted in a warning.
constexpr double kApdmDroppedStepFraction = 0.25;
/// At most this many inserted NaN rows per row read (+ 32768): keeps a corrupt time column from inflating a small
/// file into gigabytes.
constexpr long kApdmMaxDroppedPerRow = 4;
constexpr long kApdmMaxDroppedRun = 32768;

using text::iequals;

/// A label for matching: ASCII lower case, runs of blanks and underscores as one space, trimmed ("Right  ankle",
/// "right_ankle" and "Right Ankle" are one label).
/// A device id in the forms APDM prints it: "5718" in a Format=7 header, "SI-005718" in Motion Studio and on the
/// sensor's case. The number without the "SI" prefix (and its '-', '_' or blank) and without leading zeros; "" when
/// `s` is not of that form, so labels never match by this rule.
std::string device_number(std::string_view s) {
  s = text::trim(s);
  if (s.size() >= 2 && (s[0] == 'S' || s[0] == 's') && (s[1] == 'I' || s[1] == 'i')) {
    s.remove_prefix(2);
    if (!s.empty() && (s[0] == '-' || s[0] == '_' || s[0] == ' ')) s.remove_prefix(1);
  }
  if (s.empty() || !std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; })) return "";
  while (s.size() > 1 && s[0] == '0') s.remove_prefix(1);
  return std::string(s);
}

std::string normalized_label(std::string_view s) {
  std::string out;
  bool gap = false;
  for (const char c : text::trim(s)) {
    if (text::is_blank(c) || c == '_') {
      gap = true;
      continue;
    }
    if (gap && !out.empty()) out += ' ';
    gap = false;
    out += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  }
  return out;
}

/// Splits "Accelerometer (m/s^2)" or "X [g]" into name and unit.
std::pair<std::string_view, std::string_view> name_and_unit(std::string_view cell) {
  cell = text::trim(cell);
  if (!cell.empty() && (cell.back() == ')' || cell.back() == ']')) {
    const char open = cell.back() == ')' ? '(' : '[';
    const std::size_t at = cell.rfind(open);
    if (at != std::string_view::npos)
      return {text::trim(cell.substr(0, at)), text::trim(cell.substr(at + 1, cell.size() - at - 2))};
  }
  return {cell, {}};
}

enum class Quantity { time, acc, gyr, mag, orientation, skipped };

struct Channel {
  int column = -1;
  Quantity quantity = Quantity::skipped;
  int axis = -1;       // 0..2 for x, y, z; 0..3 for s, x, y, z
  double scale = 1.0;  // to SI
  std::string unit;    // as written ("" = the default)
  long header_line = 0;
};

struct Sensor {
  std::string label, device;
  std::vector<Channel> channels;
  std::string display() const {
    return device.empty() || device == label ? label : fmt::format("{} ({})", label, device);
  }
};

struct Header {
  std::string form;
  text::Delimiter delimiter = text::Delimiter::comma;
  std::size_t columns = 0;
  int time_column = -1;
  double time_scale = 1e-6;
  bool time_unit_given = false;
  long first_line = 0, last_line = 0;
  std::vector<Sensor> sensors;
};

/// Quantity names that may end a single-row column name before its axis ("Right Ankle Accelerometer X").
constexpr std::array<const char*, 10> kQuantityNames{"Accelerometer", "Acceleration", "Gyroscope", "Angular Velocity",
                                                     "Magnetometer",  "Magnetic Field", "Orientation", "Quaternion",
                                                     "Barometer",     "Temperature"};

std::optional<Quantity> quantity_of(std::string_view name) {
  if (iequals(name, "Accelerometer") || iequals(name, "Acceleration")) return Quantity::acc;
  if (iequals(name, "Gyroscope") || iequals(name, "Angular Velocity")) return Quantity::gyr;
  if (iequals(name, "Magnetometer") || iequals(name, "Magnetic Field")) return Quantity::mag;
  if (iequals(name, "Orientation") || iequals(name, "Quaternion")) return Quantity::orientation;
  if (iequals(name, "Time")) return Quantity::time;
  return std::nullopt;  // Barometer, Temperature, ...: not read
}

/// Unit factor to SI for a quantity; throws on a unit this reader does not know.
double unit_scale(Quantity q, std::string_view unit, const std::string& file, long line, std::string_view column) {
  const auto unknown = [&](const char* expected) -> double {
    throw InputError(file, line,
                     fmt::format("column '{}': unknown unit '{}' (expected {})", text::escaped(column),
                                 text::escaped(unit), expected));
  };
  if (unit.empty()) return q == Quantity::time ? 1e-6 : 1.0;
  switch (q) {
    case Quantity::acc:
      if (iequals(unit, "m/s^2") || unit == "m/s\xC2\xB2" || iequals(unit, "m/s/s") || iequals(unit, "m s^-2"))
        return 1.0;
      if (iequals(unit, "g")) return kStandardGravity_m_s2;
      return unknown("m/s^2 or g");
    case Quantity::gyr:
      if (iequals(unit, "rad/s")) return 1.0;
      if (iequals(unit, "deg/s") || unit == "\xC2\xB0/s" || iequals(unit, "dps")) return kDegToRad;
      return unknown("rad/s or deg/s");
    case Quantity::mag:
      if (unit == "\xC2\xB5T" || unit == "\xCE\xBCT" || iequals(unit, "uT") || iequals(unit, "microtesla") ||
          iequals(unit, "a.u.") || iequals(unit, "gauss"))
        return 1.0;  // stored as written; the unit goes to info
      return unknown("uT, gauss or a.u.");
    case Quantity::time:
      if (iequals(unit, "us") || unit == "\xC2\xB5s" || unit == "\xCE\xBCs" || iequals(unit, "microseconds"))
        return 1e-6;
      if (iequals(unit, "ms")) return 1e-3;
      if (iequals(unit, "s")) return 1.0;
      return unknown("us, ms or s");
    case Quantity::orientation:
    case Quantity::skipped:
      return 1.0;
  }
  return 1.0;
}

int axis_of(Quantity q, std::string_view axis) {
  if (q == Quantity::orientation) {
    if (iequals(axis, "S") || iequals(axis, "W")) return 0;
    if (iequals(axis, "X")) return 1;
    if (iequals(axis, "Y")) return 2;
    if (iequals(axis, "Z")) return 3;
    return -1;
  }
  if (iequals(axis, "X")) return 0;
  if (iequals(axis, "Y")) return 1;
  if (iequals(axis, "Z")) return 2;
  return -1;
}

std::vector<std::string> trimmed_fields(std::string_view line, text::Delimiter d, const std::string& file, long n) {
  std::vector<std::string_view> f;
  text::split_fields(line, d, f, file, n);
  std::vector<std::string> out;
  out.reserve(f.size());
  for (const auto s : f) out.emplace_back(text::trim(s));
  return out;
}

void add_channel(Sensor& sensor, Quantity q, std::string_view axis_name, std::string_view unit, int column,
                 const std::string& file, long line, std::string_view column_name) {
  Channel ch;
  ch.column = column;
  ch.quantity = q;
  ch.header_line = line;
  ch.axis = axis_of(q, axis_name);
  if (ch.axis < 0)
    throw InputError(
        file, line,
        fmt::format("column '{}': unknown axis '{}'", text::escaped(column_name), text::escaped(axis_name)));
  ch.unit = std::string(unit);
  ch.scale = unit_scale(q, unit, file, line, column_name);
  for (const Channel& other : sensor.channels)
    if (other.quantity == q && other.axis == ch.axis)
      throw InputError(
          file, line,
          fmt::format("duplicated column '{}' for sensor '{}' (columns {} and {})", text::escaped(column_name),
                      text::escaped(sensor.label), other.column + 1, column + 1));
  sensor.channels.push_back(ch);
}

Header read_header(text::LineReader& reader, const std::string& file) {
  Header h;
  text::Line line;
  if (!reader.next_nonblank(line)) throw InputError(file, 1, "empty file: expected an APDM CSV header");
  h.first_line = line.number;
  h.delimiter = text::detect_delimiter(line.text);
  const std::vector<std::string> row1 = trimmed_fields(line.text, h.delimiter, file, line.number);
  const long line1 = line.number;
  if (row1[0].size() >= 7 && iequals(std::string_view(row1[0]).substr(0, 7), "Format=")) {
    h.form = fmt::format("three-row header ({})", text::escaped(row1[0]));
    if (!reader.next(line)) throw InputError(file, line1 + 1, "file ends before the quantity row of the header");
    const long line2 = line.number;
    const std::vector<std::string> row2 = trimmed_fields(line.text, h.delimiter, file, line.number);
    if (!reader.next(line)) throw InputError(file, line2 + 1, "file ends before the axis row of the header");
    const long line3 = line.number;
    const std::vector<std::string> row3 = trimmed_fields(line.text, h.delimiter, file, line.number);
    h.last_line = line3;
    // A delimiter at the end of every line (as spreadsheet tools write) adds an empty column to all three rows: the
    // table ends at its last named cell.
    const auto named_width = [](const std::vector<std::string>& r) {
      std::size_t n = r.size();
      while (n > 0 && r[n - 1].empty()) --n;
      return n;
    };
    h.columns = std::max({named_width(row1), named_width(row2), named_width(row3)});
    const auto cell = [&](const std::vector<std::string>& r, std::size_t c) -> std::string_view {
      return c < r.size() ? std::string_view(r[c]) : std::string_view();
    };
    std::vector<std::string> seen;  // quantities of the current sensor block
    Sensor* current = nullptr;
    Quantity quantity = Quantity::skipped;  // of the current column (forward-filled from row 2)
    std::string quantity_name, quantity_unit;
    for (std::size_t c = 0; c < h.columns; ++c) {
      const auto [qname, qunit] = name_and_unit(cell(row2, c));
      if (!qname.empty()) {
        const auto q = quantity_of(qname);
        if (q == Quantity::time) {
          if (h.time_column >= 0) throw InputError(file, line2, "two Time columns");
          h.time_column = static_cast<int>(c);
          h.time_scale = unit_scale(Quantity::time, qunit, file, line2, "Time");
          h.time_unit_given = !qunit.empty();
          quantity = Quantity::skipped;
          continue;
        }
        bool repeat = false;
        for (const auto& s : seen) repeat |= iequals(s, qname);
        if (current == nullptr || repeat) {
          h.sensors.emplace_back();
          current = &h.sensors.back();
          seen.clear();
        }
        seen.emplace_back(qname);
        quantity = q ? *q : Quantity::skipped;
        quantity_name = std::string(qname);
        quantity_unit = std::string(qunit);
      }
      if (current != nullptr) {
        const std::string_view id = cell(row1, c);
        if (!id.empty()) {
          if (current->device.empty())
            current->device = std::string(id);
          else if (current->label.empty())
            current->label = std::string(id);
          else
            throw InputError(
                file, line1,
                fmt::format("column {}: a third name '{}' for one sensor (device {}, label {})", c + 1,
                            text::escaped(id), text::escaped(current->device), text::escaped(current->label)));
        }
      }
      if (quantity == Quantity::skipped || current == nullptr) continue;
      auto [axis, aunit] = name_and_unit(cell(row3, c));
      const std::string column_name = fmt::format("{}/{}", quantity_name, axis);
      add_channel(*current, quantity, axis, aunit.empty() ? std::string_view(quantity_unit) : aunit,
                  static_cast<int>(c), file, line3, column_name);
    }
    if (h.time_column < 0) throw InputError(file, line2, "no Time column in the quantity row");
    const auto digits = [](const std::string& x) {
      return !x.empty() && std::all_of(x.begin(), x.end(), [](char c) { return c >= '0' && c <= '9'; });
    };
    for (Sensor& s : h.sensors) {
      if (s.label.empty())
        s.label = s.device;  // one name only: it serves as both
      else if (digits(s.label) && !digits(s.device))
        std::swap(s.label, s.device);  // label written first
    }
  } else {
    h.form = "single-row header";
    h.last_line = line1;
    h.columns = row1.size();
    while (h.columns > 0 && row1[h.columns - 1].empty()) --h.columns;  // a delimiter at the end of the line
    FirstUse first_use;
    for (std::size_t c = 0; c < row1.size(); ++c) {
      const auto [name, unit] = name_and_unit(row1[c]);
      const bool seen = first_use.add(row1[c], c).has_value();
      if (name.empty()) continue;
      if (seen) throw InputError(file, line1, fmt::format("duplicated column name '{}'", text::escaped(row1[c])));
      if (iequals(name, "Time")) {
        if (h.time_column >= 0) throw InputError(file, line1, "two Time columns");
        h.time_column = static_cast<int>(c);
        h.time_scale = unit_scale(Quantity::time, unit, file, line1, "Time");
        h.time_unit_given = !unit.empty();
        continue;
      }
      std::string_view sensor_name, qname, axis;
      const std::size_t s2 = name.rfind('/');
      const std::size_t s1 = s2 == std::string_view::npos || s2 == 0 ? std::string_view::npos : name.rfind('/', s2 - 1);
      if (s1 != std::string_view::npos && s1 != 0) {  // "Lumbar/Accelerometer/X"
        sensor_name = text::trim(name.substr(0, s1));
        qname = text::trim(name.substr(s1 + 1, s2 - s1 - 1));
        axis = text::trim(name.substr(s2 + 1));
      } else {
        // "Accelerometer X (m/s^2)", "Right Ankle Gyroscope_Z", "Lumbar/Gyroscope X": [sensor] quantity axis.
        std::size_t end = name.size();
        while (end > 0 && !text::is_blank(name[end - 1]) && name[end - 1] != '_' && name[end - 1] != '/') --end;
        if (end == 0) continue;
        axis = name.substr(end);
        std::string_view rest = name.substr(0, end - 1);
        while (!rest.empty() && (text::is_blank(rest.back()) || rest.back() == '_')) rest.remove_suffix(1);
        for (const char* qn : kQuantityNames) {
          const std::string_view k(qn);
          if (rest.size() >= k.size() && iequals(rest.substr(rest.size() - k.size()), k) &&
              (rest.size() == k.size() || text::is_blank(rest[rest.size() - k.size() - 1]) ||
               rest[rest.size() - k.size() - 1] == '_' || rest[rest.size() - k.size() - 1] == '/')) {
            qname = rest.substr(rest.size() - k.size());
            std::string_view sn = rest.substr(0, rest.size() - k.size());
            while (!sn.empty() && (text::is_blank(sn.back()) || sn.back() == '_' || sn.back() == '/')) sn.remove_suffix(1);
            sensor_name = text::trim(sn);
            break;
          }
        }
        if (qname.empty()) continue;  // not a sensor channel
      }
      const auto q = quantity_of(qname);
      Sensor* sensor = nullptr;
      for (Sensor& s : h.sensors)
        if (s.label == sensor_name) sensor = &s;
      if (sensor == nullptr) {
        h.sensors.emplace_back();
        sensor = &h.sensors.back();
        sensor->label = std::string(sensor_name);
      }
      if (!q || *q == Quantity::time) continue;  // Barometer, Temperature, ...
      add_channel(*sensor, *q, axis, unit, static_cast<int>(c), file, line1, name);
    }
    if (h.time_column < 0)
      throw InputError(file, line1,
                       "no Time column: expected 'Format=7' or a header such as 'Time,Lumbar/Accelerometer/X,...'");
  }
  if (h.sensors.empty()) throw InputError(file, h.first_line, "no sensor columns in the header");
  return h;
}

std::vector<std::string> sensor_names(const Header& h) {
  std::vector<std::string> names;
  for (const Sensor& s : h.sensors) names.push_back(s.display());
  return names;
}

}  // namespace

std::vector<std::string> apdm_sensors(std::string_view text, const std::string& display_name) {
  std::string utf8_storage;
  bool not_utf8 = false;
  text = text::utf8_text(text, utf8_storage, not_utf8, display_name);
  text::LineReader reader(text, display_name);
  return sensor_names(read_header(reader, display_name));
}

ImuTable parse_apdm(std::string_view text, const std::string& display_name, const ApdmOptions& options) {
  std::string utf8_storage;  // the text re-encoded when it is not UTF-8
  bool not_utf8 = false;
  text = text::utf8_text(text, utf8_storage, not_utf8, display_name);
  const std::string& file = display_name;
  text::LineReader reader(text, file);
  const Header h = read_header(reader, file);

  // The sensor: exact label or device id, else case-insensitive, else with blanks and underscores folded, else by
  // device number ("SI-005718" for 5718); ambiguous or missing -> error listing all.
  std::vector<const Sensor*> matches;
  if (options.sensor.empty()) {
    if (h.sensors.size() == 1) matches.push_back(&h.sensors[0]);
  } else {
    for (const Sensor& s : h.sensors)
      if (s.label == options.sensor || s.device == options.sensor) matches.push_back(&s);
    if (matches.empty())
      for (const Sensor& s : h.sensors)
        if (iequals(s.label, options.sensor) || iequals(s.device, options.sensor)) matches.push_back(&s);
    if (matches.empty())
      for (const Sensor& s : h.sensors)
        if (normalized_label(s.label) == normalized_label(options.sensor) ||
            normalized_label(s.device) == normalized_label(options.sensor))
          matches.push_back(&s);
    if (matches.empty() && !device_number(options.sensor).empty())
      for (const Sensor& s : h.sensors)
        if (device_number(s.device) == device_number(options.sensor)) matches.push_back(&s);
  }
  if (matches.size() != 1) {
    const std::string listed = text::join_names(sensor_names(h));
    if (options.sensor.empty())
      throw InputError(
          file, h.first_line,
          fmt::format("{} sensors in the file; choose one by label or device id: {}", h.sensors.size(), listed));
    throw InputError(file, h.first_line,
                     fmt::format("sensor '{}' {} (sensors: {})", text::escaped(options.sensor),
                                 matches.empty() ? "not in the file" : "is ambiguous", listed));
  }
  const Sensor& sensor = *matches[0];

  // Complete groups only.
  std::array<std::array<int, 4>, 4> col{};  // [acc, gyr, mag, orientation][axis] -> column, -1 when absent
  std::array<std::array<double, 4>, 4> scale{};
  for (auto& a : col) a.fill(-1);
  for (auto& a : scale) a.fill(1.0);
  std::string mag_unit;
  const auto slot = [](Quantity q) {
    return q == Quantity::acc ? 0 : q == Quantity::gyr ? 1 : q == Quantity::mag ? 2 : 3;
  };
  for (const Channel& ch : sensor.channels) {
    col[static_cast<std::size_t>(slot(ch.quantity))][static_cast<std::size_t>(ch.axis)] = ch.column;
    scale[static_cast<std::size_t>(slot(ch.quantity))][static_cast<std::size_t>(ch.axis)] = ch.scale;
    if (ch.quantity == Quantity::mag && !ch.unit.empty()) mag_unit = ch.unit;
  }
  static constexpr std::array<const char*, 4> kGroup{"Accelerometer", "Gyroscope", "Magnetometer", "Orientation"};
  std::array<bool, 4> present{};
  for (std::size_t g = 0; g < 4; ++g) {
    const std::size_t n = g == 3 ? 4 : 3;
    std::size_t found = 0;
    for (std::size_t a = 0; a < n; ++a) found += col[g][a] >= 0 ? 1 : 0;
    if (found != 0 && found != n)
      throw InputError(
          file, h.last_line,
          fmt::format("sensor '{}': {} has {} of {} axes", text::escaped(sensor.label), kGroup[g], found, n));
    present[g] = found == n;
  }

  ImuTable table;
  table.source = file;
  if (not_utf8) table.warnings.push_back(text::kNotUtf8Warning);
  table.format = "apdm";
  table.sensor = sensor.label;
  table.info.emplace_back("header", h.form);
  table.info.emplace_back("delimiter", text::delimiter_name(h.delimiter));
  if (!sensor.device.empty()) table.info.emplace_back("device", text::escaped(sensor.device));
  table.info.emplace_back("sensors in file", text::join_names(sensor_names(h)));
  if (present[2]) table.info.emplace_back("mag unit", mag_unit.empty() ? "uT (APDM default)" : text::escaped(mag_unit));

  std::vector<double> time;
  std::vector<long> lines;  // the line of each row
  std::array<std::vector<double>, 4> data;
  text::Line line;
  std::vector<std::string_view> fields;
  const std::string time_name = "Time";
  // A semicolon-separated export comes from a comma-decimal locale: "9,81" is 9.81 (as in the Xsens reader); in a
  // tab- or blank-separated one a comma cannot separate fields either.
  const bool decimal_comma = h.delimiter != text::Delimiter::comma;
  while (reader.next(line)) {
    if (text::is_blank_line(line.text)) continue;
    text::split_fields(line.text, h.delimiter, fields, file, line.number);
    std::size_t last = fields.size();
    while (last > h.columns && text::is_blank_line(fields[last - 1])) --last;
    if (last != h.columns)
      throw InputError(file, line.number,
                       fmt::format("expected {} fields (as in the header), found {}", h.columns, last));
    time.push_back(
        text::parse_number(fields[static_cast<std::size_t>(h.time_column)], file, line.number, time_name, false,
                           decimal_comma));
    lines.push_back(line.number);
    for (std::size_t g = 0; g < 4; ++g) {
      if (!present[g]) continue;
      const std::size_t n = g == 3 ? 4 : 3;
      double v[4];
      bool gap = false;
      for (std::size_t a = 0; a < n; ++a) {
        const auto c = static_cast<std::size_t>(col[g][a]);
        const std::string column_name =
            fmt::format("{}/{}/{}", sensor.label, kGroup[g], (g == 3 ? "SXYZ" : "XYZ")[a]);
        v[a] = text::parse_number(fields[c], file, line.number, column_name, true, decimal_comma) * scale[g][a];
        gap |= std::isnan(v[a]);
      }
      if (g == 3 && !gap && !(v[0] == 0.0 && v[1] == 0.0 && v[2] == 0.0 && v[3] == 0.0)) {
        const double norm = Eigen::Vector4d(v[0], v[1], v[2], v[3]).stableNorm();
        if (!(std::abs(norm - 1.0) <= kQuaternionNormTolerance))
          throw InputError(file, line.number,
                           fmt::format("{}/Orientation ({:g}, {:g}, {:g}, {:g}) has norm {:.6g}; expected a unit "
                                       "quaternion (S = w first) within {} (not an orientation: another column or "
                                       "quantity?)",
                                       sensor.label, v[0], v[1], v[2], v[3], norm, kQuaternionNormTolerance));
      }
      for (std::size_t a = 0; a < n; ++a) data[g].push_back(gap ? kNaN : v[a]);
    }
  }
  if (time.empty()) throw InputError(file, reader.line_number() + 1, "no data rows after the header");
  const bool fractional_time =
      std::any_of(time.begin(), time.end(), [](double t) { return t != std::floor(t); });  // before gaps are added
  // Time must increase (rows out of order or repeated are refused, as in the study CSV); a step of k sampling
  // periods is k - 1 dropped samples, inserted as NaN rows so that later samples keep their time.
  for (std::size_t k = 1; k < time.size(); ++k)
    if (!(time[k] > time[k - 1]))
      throw InputError(file, lines[k],
                       fmt::format("Time does not increase: {:.17g} follows {:.17g} on line {}", time[k], time[k - 1],
                                   lines[k - 1]));
  if (time.size() >= 3) {
    std::vector<double> steps(time.size() - 1);
    for (std::size_t k = 1; k < time.size(); ++k) steps[k - 1] = time[k] - time[k - 1];
    // The lower median: of two steps, one a jump over a dropped sample, the shorter is the period.
    std::nth_element(steps.begin(), steps.begin() + static_cast<long>((steps.size() - 1) / 2), steps.end());
    const double period = steps[(steps.size() - 1) / 2];
    std::vector<long> before(time.size(), 0);
    long inserted = 0, odd = 0;
    for (std::size_t k = 1; k < time.size(); ++k) {
      const double ratio = (time[k] - time[k - 1]) / period;
      const double whole = std::round(ratio);
      if (whole >= 2.0 && std::abs(ratio - whole) <= kApdmDroppedStepFraction) {
        before[k] = static_cast<long>(whole) - 1;
        inserted += before[k];
        if (inserted > kApdmMaxDroppedPerRow * static_cast<long>(time.size()) + kApdmMaxDroppedRun)
          throw InputError(file, lines[k],
                           fmt::format("Time jumps by {} sampling periods: more samples missing than the file can "
                                       "plausibly have dropped",
                                       whole));
      } else if (ratio > 1.0 + kApdmDroppedStepFraction) {
        ++odd;
      }
    }
    if (odd > 0)
      table.warnings.push_back(
          fmt::format("{} Time steps are not a whole number of sampling periods (left as they are)", odd));
    if (inserted > 0) {
      std::vector<double> t2;
      std::array<std::vector<double>, 4> d2;
      for (std::size_t k = 0; k < time.size(); ++k) {
        for (long j = 0; j < before[k]; ++j) {
          const double w = static_cast<double>(j + 1) / static_cast<double>(before[k] + 1);
          t2.push_back(time[k - 1] + w * (time[k] - time[k - 1]));
          for (std::size_t g = 0; g < 4; ++g)
            if (present[g]) d2[g].insert(d2[g].end(), g == 3 ? 4 : 3, kNaN);
        }
        t2.push_back(time[k]);
        for (std::size_t g = 0; g < 4; ++g) {
          if (!present[g]) continue;
          const std::size_t w = g == 3 ? 4 : 3;
          d2[g].insert(d2[g].end(), data[g].begin() + static_cast<long>(k * w),
                       data[g].begin() + static_cast<long>((k + 1) * w));
        }
      }
      time = std::move(t2);
      data = std::move(d2);
      table.dropped_samples = inserted;
      table.warnings.push_back(
          fmt::format("{} dropped samples (Time steps of several periods) inserted as NaN samples", inserted));
    }
  }
  const long n = static_cast<long>(time.size());
  // APDM writes time as an integer microsecond counter; a Time column without a unit whose values have fractions
  // is in seconds (exports converted by other tools).
  double time_scale = h.time_scale;
  if (!h.time_unit_given && fractional_time) {
    time_scale = 1.0;
    table.info.emplace_back("time unit", "s (no unit given; values are not whole microseconds)");
  } else {
    table.info.emplace_back("time unit", h.time_unit_given ? "from the header" : "us (APDM default)");
  }
  table.time_s.resize(n);
  for (long k = 0; k < n; ++k) table.time_s[k] = (time[static_cast<std::size_t>(k)] - time[0]) * time_scale;
  table.info.emplace_back("start time (s)", fmt::format("{:.6f}", time[0] * time_scale));
  const auto series = [&](std::size_t g) {
    Series3 s(present[g] ? n : 0, 3);
    for (long k = 0; k < s.rows(); ++k)
      for (int a = 0; a < 3; ++a) s(k, a) = data[g][static_cast<std::size_t>(k * 3 + a)];
    return s;
  };
  table.acc_m_s2 = series(0);
  table.gyr_rad_s = series(1);
  table.mag = series(2);
  if (present[3]) {
    table.global_from_sensor.reserve(static_cast<std::size_t>(n));
    for (long k = 0; k < n; ++k) {
      const double* q = &data[3][static_cast<std::size_t>(k * 4)];
      Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
      const double norm = quat.norm();
      if (!std::isfinite(norm) || norm < 1e-6)
        quat = Eigen::Quaterniond(kNaN, kNaN, kNaN, kNaN);
      else
        quat.coeffs() /= norm;
      table.global_from_sensor.push_back(quat);
    }
  }
  if (n >= 2) {
    const double span = table.time_s[n - 1];
    if (span > 0.0) {
      table.rate_hz = static_cast<double>(n - 1) / span;
      table.rate_source = "time column";
    }
  }
  if (!present[0] && !present[1]) table.warnings.push_back("no Accelerometer or Gyroscope columns for this sensor");
  return table;
}

ImuTable read_apdm(const std::filesystem::path& path, const ApdmOptions& options) {
  const std::string name = path.string();
  const FileBytes text = read_file_bytes(path, name);
  return parse_apdm(text.view(), name, options);
}

}  // namespace imualign
