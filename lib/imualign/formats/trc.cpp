#include "imualign/core/first_use.h"
#include "imualign/formats/trc.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/core/file_read.h"
#include "imualign/formats/text_lines.h"
#include "imualign/core/numeric_constants.h"

namespace imualign {
namespace {

/// Header DataRate against the rate of the Time column, (n - 1) / (t_last - t_first): times printed with 3 decimals
/// at 60 Hz (0.017 for 1/60) keep the span within 0.1 %; beyond 1 % the header is wrong and the data win.
constexpr double kHeaderRateAgreementRelative = 0.01;
/// Cells (frames x markers) allowed beyond 4 per input byte: rows shorter than the header allocate gaps for markers
/// the row does not spell out; this keeps a tiny file from claiming gigabytes of them.
constexpr double kMaxGapCellsBeyondText = 4e6;

using text::iequals;

/// A line's delimiter: tab when it has one; else comma in a comma-separated file (line 1 "PathFileType,4,..."), else
/// runs of blanks.
text::Delimiter line_delimiter(std::string_view line, bool comma_file) {
  if (line.find('\t') != std::string_view::npos) return text::Delimiter::tab;
  return comma_file ? text::Delimiter::comma : text::Delimiter::whitespace;
}

/// Metres per file unit, or nullopt for a unit this reader does not know.
std::optional<double> metres_per_file_unit(std::string_view unit) {
  if (iequals(unit, "mm") || iequals(unit, "millimeters") || iequals(unit, "millimetres")) return 1e-3;
  if (iequals(unit, "cm") || iequals(unit, "centimeters") || iequals(unit, "centimetres")) return 1e-2;
  if (iequals(unit, "m") || iequals(unit, "meters") || iequals(unit, "metres")) return 1.0;
  return std::nullopt;
}

/// The unit of the last printed decimal of a number ("0.017" -> 0.001, "1.5e-2" -> 0.1e-2), or 0 when it has no
/// decimal point (then read as exact).
double printed_resolution(std::string_view number) {
  const std::size_t dot = number.find('.');
  if (dot == std::string_view::npos) return 0.0;
  std::size_t end = dot + 1;
  while (end < number.size() && std::isdigit(static_cast<unsigned char>(number[end]))) ++end;
  int exponent = 0;
  if (end < number.size() && (number[end] == 'e' || number[end] == 'E')) {
    const auto parsed = text::try_parse_number(number.substr(end + 1));
    if (parsed.ok && std::abs(parsed.value) < 300) exponent = static_cast<int>(parsed.value);
  }
  return std::pow(10.0, exponent - static_cast<int>(end - dot - 1));
}

}  // namespace

MarkerTable parse_trc(std::string_view text, const std::string& display_name) {
  std::string utf8_storage;  // the text re-encoded when it is not UTF-8
  bool not_utf8 = false;
  text = text::utf8_text(text, utf8_storage, not_utf8, display_name);
  const std::string& file = display_name;
  MarkerTable table;
  table.source = file;
  if (not_utf8) table.warnings.push_back(text::kNotUtf8Warning);
  table.format = "trc";
  text::LineReader reader(text, file);
  text::Line line;
  std::vector<std::string_view> fields;
  const auto next_header_line = [&](const char* what) {
    if (!reader.next(line))
      throw InputError(file, reader.line_number() + 1, fmt::format("file ends before the {} line", what));
  };

  // Line 1: "PathFileType<TAB>4<TAB>(X/Y/Z)<TAB>path".
  next_header_line("PathFileType");
  // Spreadsheet tools and some scripts write the whole file comma-separated (empty cells as ",,").
  const std::string_view line1 = text::trim(line.text);
  const bool comma_file = line1.find('\t') == std::string_view::npos && line1.size() > 13 &&
                          iequals(line1.substr(0, 13), "PathFileType,");
  if (comma_file) table.info.emplace_back("delimiter", "comma");
  // In a tab- or blank-separated file a comma separates no fields: "12,5" is 12.5 (a comma-decimal locale's
  // spreadsheet saved it), as in the Xsens and APDM readers.
  const bool decimal_comma = !comma_file;
  text::split_fields(line.text, comma_file ? text::Delimiter::comma : text::Delimiter::whitespace, fields, file,
                     line.number);
  if (fields.empty() || !iequals(fields[0], "PathFileType"))
    throw InputError(file, line.number,
                     fmt::format("not a TRC file: expected 'PathFileType' first, found '{}'",
                                 text::escaped(fields.empty() ? std::string_view() : fields[0])));
  if (fields.size() >= 2) table.info.emplace_back("PathFileType", text::escaped(fields[1]));
  if (fields.size() >= 3) table.info.emplace_back("coordinates", text::escaped(fields[2]));

  // Lines 2-3: keys and values.
  next_header_line("header key");
  const long key_line = line.number;
  text::split_fields(line.text, line_delimiter(line.text, comma_file), fields, file, line.number);
  std::vector<std::string> keys;
  for (const auto f : fields) keys.emplace_back(text::trim(f));
  while (!keys.empty() && keys.back().empty()) keys.pop_back();
  next_header_line("header value");
  const long value_line = line.number;
  text::split_fields(line.text, line_delimiter(line.text, comma_file), fields, file, line.number);
  std::vector<std::string_view> values;
  for (const auto f : fields) values.push_back(text::trim(f));
  while (!values.empty() && values.back().empty()) values.pop_back();
  if (values.size() < keys.size())
    throw InputError(file, value_line,
                     fmt::format("{} header values for {} keys on line {}", values.size(), keys.size(), key_line));
  const auto value_of = [&](const char* key) -> std::string_view {
    for (std::size_t k = 0; k < keys.size(); ++k)
      if (iequals(keys[k], key)) return values[k];
    throw InputError(file, key_line,
                     fmt::format("header key '{}' missing (keys found: {})", key, text::join_names(keys)));
  };
  const auto positive_number = [&](const char* key) {
    const double v = text::parse_number(value_of(key), file, value_line, key, false, decimal_comma);
    if (!(v > 0.0))
      throw InputError(file, value_line, fmt::format("column '{}': expected a positive number, found {}", key, v));
    return v;
  };
  const auto count = [&](const char* key) {
    const double v = text::parse_number(value_of(key), file, value_line, key, false, decimal_comma);
    if (v < 0 || v != std::floor(v) || v > 1e12)
      throw InputError(file, value_line, fmt::format("column '{}': expected a whole count, found {}", key, v));
    return static_cast<long>(v);
  };
  const double header_rate_hz = positive_number("DataRate");
  const long header_frames = count("NumFrames");
  const long header_markers = count("NumMarkers");
  table.units = std::string(value_of("Units"));
  const std::optional<double> scale = metres_per_file_unit(table.units);
  if (!scale)
    throw InputError(file, value_line,
                     fmt::format("unknown length unit '{}' (expected mm, cm or m)", text::escaped(table.units)));
  for (std::size_t k = 0; k < keys.size(); ++k)
    if (iequals(keys[k], "CameraRate") || iequals(keys[k], "OrigDataRate") || iequals(keys[k], "OrigDataStartFrame") ||
        iequals(keys[k], "OrigNumFrames"))
      table.info.emplace_back(keys[k], text::escaped(values[k]));

  // Line 4: "Frame#<TAB>Time<TAB>name<TAB><TAB><TAB>name...": a name every third column.
  next_header_line("marker name");
  const long names_line = line.number;
  const text::Delimiter names_delimiter = line_delimiter(line.text, comma_file);
  text::split_fields(line.text, names_delimiter, fields, file, line.number);
  std::vector<std::string_view> cells;
  for (const auto f : fields) cells.push_back(text::trim(f));
  while (!cells.empty() && cells.back().empty()) cells.pop_back();
  if (cells.size() < 2 || !iequals(cells[0], "Frame#") || !iequals(cells[1], "Time"))
    throw InputError(file, names_line, "expected the marker-name line to start with 'Frame#' and 'Time'");
  // Some writers put one name per column with no empty cells between; with a name in every cell after Time there
  // is no third-column pattern to check, and the names are read consecutively.
  const bool consecutive_names =
      cells.size() > 3 && std::all_of(cells.begin() + 2, cells.end(), [](std::string_view c) { return !c.empty(); });
  if (consecutive_names) table.info.emplace_back("marker-name line", "one name per column");
  if (names_delimiter != text::Delimiter::whitespace && !consecutive_names) {
    for (std::size_t c = 2; c < cells.size(); ++c) {
      const bool name_column = (c - 2) % 3 == 0;
      if (name_column && cells[c].empty())
        throw InputError(file, names_line, fmt::format("marker {} has no name (column {})", (c - 2) / 3 + 1, c + 1));
      if (!name_column && !cells[c].empty())
        throw InputError(file, names_line,
                         fmt::format("marker name '{}' in column {}: names belong in every third column after Time",
                                     text::escaped(cells[c]), c + 1));
      if (name_column) table.labels.emplace_back(cells[c]);
    }
  } else {
    for (std::size_t c = 2; c < cells.size(); ++c) table.labels.emplace_back(cells[c]);
  }
  FirstUse first_use;
  for (std::size_t m = 0; m < table.labels.size(); ++m)
    if (first_use.add(table.labels[m], m))
      throw InputError(file, names_line, fmt::format("duplicated marker name '{}'", text::escaped(table.labels[m])));
  // NumMarkers above the names: rows may hold that many triplets (the data win); the unnamed ones are named
  // Marker<k> (k = their 1-based column triplet) and kept only when some row holds them.
  const std::size_t named = table.labels.size();
  const std::size_t markers =
      std::max(named, std::min(static_cast<std::size_t>(header_markers), text::kMaxColumns / 3));
  for (std::size_t m = named; m < markers; ++m) {
    std::string name = fmt::format("Marker{}", m + 1);
    while (first_use.add(name, m)) name += "_";
    table.labels.push_back(name);
  }

  // Line 5: "<TAB><TAB>X1<TAB>Y1<TAB>Z1...".
  next_header_line("X1/Y1/Z1");
  {
    std::string_view t = text::trim(line.text);
    while (comma_file && !t.empty() && (t.front() == ',' || text::is_blank(t.front()))) t.remove_prefix(1);
    if (!t.empty() && t.front() != 'X' && t.front() != 'x')
      throw InputError(file, line.number,
                       fmt::format("expected the X1 Y1 Z1 coordinate line, found '{}'", text::escaped(t)));
    // Without tabs the names are split at blanks, so a name that holds one ("R Knee") becomes two and every later
    // name lands on the wrong coordinates. Line 5 numbers the markers (X1 .. Zk): more names than that is refused.
    if (names_delimiter == text::Delimiter::whitespace) {
      text::split_fields(t, text::Delimiter::whitespace, fields, file, line.number);
      long coordinate_markers = 0;
      bool all_coordinates = !fields.empty();
      for (const auto f : fields) {
        const char axis = f.empty() ? '\0' : static_cast<char>(std::toupper(static_cast<unsigned char>(f[0])));
        const text::NumberParse k = f.size() > 1 ? text::try_parse_number(f.substr(1)) : text::NumberParse{};
        if ((axis != 'X' && axis != 'Y' && axis != 'Z') || !k.ok || !(k.value >= 1) || k.value != std::floor(k.value) ||
            k.value > 1e9) {
          all_coordinates = false;
          break;
        }
        coordinate_markers = std::max(coordinate_markers, static_cast<long>(k.value));
      }
      if (all_coordinates && static_cast<long>(named) > coordinate_markers)
        throw InputError(file, names_line,
                         fmt::format("{} marker names on this line but line {} numbers coordinates for {} markers "
                                     "(X1 .. Z{}): in a file without tabs, names are split at blanks, so a name "
                                     "holding a blank cannot be told apart (write the file tab-separated)",
                                     named, line.number, coordinate_markers, coordinate_markers));
    }
  }

  // Data rows.
  std::vector<std::vector<double>> xyz(named);  // per marker, 3 per frame; grows to `markers` as rows need
  std::vector<double> times;
  std::vector<long> gaps(named, 0);
  const double max_cells = 4.0 * static_cast<double>(text.size()) + kMaxGapCellsBeyondText;
  long previous_frame = 0, last_row_line = 0;
  bool last_row_short = false;
  bool frames_consecutive = true;
  bool frames_increasing = true;
  long implausible = 0, first_implausible_line = 0;
  // Samples written as exactly (0, 0, 0): how some exporters write a missing marker (C3D marks its invalid samples
  // the same way). A real marker sits at the lab origin to all printed digits of all three coordinates practically
  // never, so they are gaps, counted in a warning.
  long zero_samples = 0, first_zero_line = 0;
  std::vector<long> implausible_of;  // per marker, once one is found
  long skipped_frames = 0, first_skip_line = 0;
  std::string_view last_time_field;
  while (reader.next(line)) {
    if (text::is_blank_line(line.text)) continue;
    text::split_fields(line.text, line_delimiter(line.text, comma_file), fields, file, line.number);
    if (std::all_of(fields.begin(), fields.end(), [](std::string_view f) { return text::is_blank_line(f); }))
      continue;  // ",,,,": a blank line as a spreadsheet saves it
    if (fields.size() < 2)
      throw InputError(file, line.number, "data row without Time: expected Frame#, Time and coordinates");
    const double frame = text::parse_number(fields[0], file, line.number, "Frame#", false, decimal_comma);
    if (frame != std::floor(frame) || std::abs(frame) > 1e12)
      throw InputError(
          file, line.number,
          fmt::format("column 'Frame#': expected a whole number, found '{}'", text::escaped(text::trim(fields[0]))));
    const double t = text::parse_number(fields[1], file, line.number, "Time", false, decimal_comma);
    last_time_field = text::trim(fields[1]);
    std::size_t last = fields.size();
    while (last > 2 && text::is_blank_line(fields[last - 1])) --last;
    if (last > 2 + 3 * markers)
      throw InputError(file, line.number,
                       fmt::format("{} coordinate fields for {} markers ({} named on line {}, NumMarkers {})",
                                   last - 2, markers, named, names_line, header_markers));
    if (const std::size_t triplets = (last - 2 + 2) / 3; triplets > xyz.size()) {
      // Markers beyond the names (NumMarkers allows them): gaps in the rows before this one.
      for (std::size_t m = xyz.size(); m < triplets; ++m) {
        xyz.emplace_back(3 * times.size(), kNaN);
        gaps.push_back(static_cast<long>(times.size()));
      }
    }
    const std::size_t active = xyz.size();
    if (static_cast<double>(times.size() + 1) * static_cast<double>(active) > max_cells)
      throw InputError(file, line.number, "more frames x markers than a file of this size can hold");
    last_row_line = line.number;
    last_row_short = last < 2 + 3 * active;
    if (times.empty()) {
      table.first_frame = static_cast<long>(frame);
    } else if (static_cast<long>(frame) > previous_frame + 1 && frames_increasing) {
      // Frames not exported (Frame# jumps): one gap row per missing frame, so that row i stays frame
      // first_frame + i for the study's frame-to-sample pairing, not a silent shift; their times lie evenly
      // between the two rows'.
      const long missing = static_cast<long>(frame) - previous_frame - 1;
      if (static_cast<double>(times.size() + 1 + static_cast<std::size_t>(missing)) * static_cast<double>(active) >
          max_cells)
        throw InputError(file, line.number,
                         fmt::format("Frame# jumps from {} to {}: more frames missing than a file of this size can "
                                     "plausibly leave out",
                                     previous_frame, static_cast<long>(frame)));
      const double before = times.back();
      for (long k = 1; k <= missing; ++k) {
        times.push_back(before + (t - before) * static_cast<double>(k) / static_cast<double>(missing + 1));
        for (std::size_t m = 0; m < active; ++m) {
          for (int a = 0; a < 3; ++a) xyz[m].push_back(kNaN);
          ++gaps[m];
        }
      }
      if (skipped_frames == 0) first_skip_line = line.number;
      skipped_frames += missing;
    } else if (static_cast<long>(frame) != previous_frame + 1) {
      frames_consecutive = false;
    }
    if (!times.empty() && !(static_cast<long>(frame) > previous_frame)) frames_increasing = false;
    previous_frame = static_cast<long>(frame);
    times.push_back(t);
    for (std::size_t m = 0; m < active; ++m) {
      double p[3];
      bool gap = false;
      for (std::size_t a = 0; a < 3; ++a) {
        const std::size_t c = 2 + 3 * m + a;
        p[a] = c < last ? text::parse_number(fields[c], file, line.number, table.labels[m], true, decimal_comma) : kNaN;
        gap |= std::isnan(p[a]);
      }
      if (!gap && p[0] == 0.0 && p[1] == 0.0 && p[2] == 0.0) {
        gap = true;
        if (zero_samples++ == 0) first_zero_line = line.number;
      }
      if (!gap && !(std::abs(p[0] * *scale) <= kMaxPlausibleMarkerCoordinateM &&
                    std::abs(p[1] * *scale) <= kMaxPlausibleMarkerCoordinateM &&
                    std::abs(p[2] * *scale) <= kMaxPlausibleMarkerCoordinateM)) {
        gap = true;
        if (implausible++ == 0) first_implausible_line = line.number;
        if (implausible_of.size() < active) implausible_of.resize(active, 0);
        ++implausible_of[m];
      }
      auto& v = xyz[m];
      for (std::size_t a = 0; a < 3; ++a) v.push_back(gap ? kNaN : p[a] * *scale);
      if (gap) ++gaps[m];
    }
  }
  if (times.empty()) throw InputError(file, reader.line_number() + 1, "no data rows after the header");
  // A short last row is a row with missing trailing markers, unless the file stops in it: no line break at the end
  // while the header promises more frames.
  const bool ends_in_line_break = !text.empty() && (text.back() == '\n' || text.back() == '\r');
  if (!ends_in_line_break && static_cast<long>(times.size()) < header_frames && last_row_short)
    throw InputError(
        file, last_row_line,
        fmt::format("file ends inside a data row (NumFrames {} but {} rows): truncated?", header_frames, times.size()));

  const std::size_t kept = xyz.size();
  table.labels.resize(kept);
  if (static_cast<long>(kept) != header_markers || kept != named)
    table.warnings.push_back(fmt::format("header says NumMarkers {}, the marker-name line has {}{}; using {}",
                                         header_markers, named,
                                         kept > named ? fmt::format(", the data rows {}", kept) : std::string(),
                                         kept));
  const long frames = static_cast<long>(times.size());
  table.time_s = Eigen::Map<const Eigen::VectorXd>(times.data(), frames);
  table.positions_m.reserve(kept);
  for (std::size_t m = 0; m < kept; ++m)
    table.positions_m.push_back(Eigen::Map<const Series3>(xyz[m].data(), frames, 3));
  table.gap_frames = gaps;
  table.rate_hz = header_rate_hz;
  if (frames != header_frames)
    table.warnings.push_back(
        skipped_frames > 0
            ? fmt::format("header says NumFrames {}, the file has {} data rows over {} frames ({} not exported); "
                          "using {}",
                          header_frames, frames - skipped_frames, frames, skipped_frames, frames)
            : fmt::format("header says NumFrames {}, the file has {} data rows; using {}", header_frames, frames,
                          frames));
  if (frames >= 2) {
    const double span = times.back() - times.front();
    if (!(span > 0.0)) {
      table.warnings.push_back("Time column does not increase; DataRate from the header kept");
    } else {
      // Rows may skip frames (a frame not exported): when Frame# increases, the frames it spans give the rate.
      const double row_rate = static_cast<double>(frames - 1) / span;
      const double frame_rate =
          frames_increasing ? static_cast<double>(previous_frame - table.first_frame) / span : row_rate;
      // The span is known to the printed decimals of the last time (0.017 for 1/60 s): to half a unit of the last
      // decimal when the first time is exact (0, as writers start), which the header's span must match.
      const double time_resolution = 0.5 * printed_resolution(last_time_field);
      const auto agrees = [&](double r) {
        const double header_span = span * r / header_rate_hz;
        return std::abs(r - header_rate_hz) <= kHeaderRateAgreementRelative * header_rate_hz ||
               std::abs(header_span - span) <= time_resolution;
      };
      const double data_rate = frame_rate;
      if (!agrees(row_rate) && !agrees(frame_rate)) {
        table.warnings.push_back(
            fmt::format("header says DataRate {} Hz, the Time column gives {:.6g} Hz; using {:.6g}", header_rate_hz,
                        data_rate, data_rate));
        table.rate_hz = data_rate;
      }
    }
    for (std::size_t k = 1; k < times.size(); ++k)
      if (!(times[k] > times[k - 1])) {
        table.warnings.push_back(fmt::format("Time does not increase at data row {}", k + 1));
        break;
      }
  }
  if (!frames_consecutive) table.warnings.push_back("Frame# numbers are not consecutive");
  if (skipped_frames > 0)
    table.warnings.push_back(fmt::format("{} frames missing from Frame# (not exported) inserted as gaps; the first "
                                         "jump before line {}",
                                         skipped_frames, first_skip_line));
  if (implausible > 0) {
    implausible_of.resize(kept, 0);
    table.implausible_frames = implausible_of;
    table.first_implausible = fmt::format("line {}", first_implausible_line);
  }
  if (zero_samples > 0)
    table.warnings.push_back(fmt::format("{} samples at exactly (0, 0, 0) are read as gaps (how some exporters write a "
                                         "missing marker); the first on line {}",
                                         zero_samples, first_zero_line));
  if (implausible > 0)
    table.warnings.push_back(fmt::format("{} samples with a coordinate beyond {} m (implausible) are gaps; the first "
                                         "on line {}",
                                         implausible, kMaxPlausibleMarkerCoordinateM, first_implausible_line));
  return table;
}

MarkerTable read_trc(const std::filesystem::path& path) {
  const std::string name = path.string();
  const FileBytes text = read_file_bytes(path, name);
  return parse_trc(text.view(), name);
}

}  // namespace imualign
