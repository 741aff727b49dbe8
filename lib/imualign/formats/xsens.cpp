#include "imualign/core/first_use.h"
#include "imualign/core/small_decompositions.h"
#include "imualign/formats/xsens.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/core/file_read.h"
#include "imualign/formats/text_lines.h"
#include "imualign/core/numeric_constants.h"

namespace imualign {
namespace {

/// PacketCounter is a 16-bit counter (MT Manager manual, "PacketCounter"): it wraps from 65535 to 0.
constexpr long kPacketCounterModulus = 65536;
/// A forward step of more than half the counter range is read as the counter going back (a reordered or spliced
/// file), not as 30,000+ dropped packets: a wrap cannot be told apart from a jump back beyond that.
constexpr long kMaxDroppedRun = kPacketCounterModulus / 2;
/// At most this many inserted NaN rows per row read: keeps a corrupt counter from inflating a small file into
/// gigabytes.
constexpr long kMaxDroppedPerReceived = 4;
/// SampleTimeFine counts 10 kHz ticks in a 32-bit counter (MT Low Level Communication Protocol, "SampleTimeFine").
constexpr double kSampleTimeFineHz = 10000.0;
/// Xsens DOT exports count SampleTimeFine in microseconds (Xsens DOT user manual, "SampleTimeFine"; 8333 us steps
/// at 120 Hz in real DOT files), not in 10 kHz ticks.
constexpr double kDotSampleTimeFineHz = 1e6;
/// At most this many non-comment lines before the column header (an Xsens DOT export has ~10 "Key:,value" lines).
constexpr int kMaxPreambleLines = 50;
/// Without PacketCounter, a SampleTimeFine step of k median steps (k >= 2, within this fraction of a step of a
/// whole number) is k - 1 dropped samples; a step that is not near a whole number of samples is a warning only.
constexpr double kDroppedStepFraction = 0.25;
constexpr double kSampleTimeFineModulus = 4294967296.0;
/// Mat[i][j] entries are printed with 6 decimals; a rotation matrix read back deviates from orthonormal by ~1e-6.
/// Beyond 1e-2 the nine numbers are not a rotation (a wrong column, a corrupt row) and the row is refused.
constexpr double kMatOrthonormalTolerance = 1e-2;
/// Update Rate against the SampleTimeFine rate: the 10 kHz clock resolves 100 Hz steps to 1 %, so beyond that the
/// two disagree (a header copied from another file, or a resampled export): the SampleTimeFine rate is used, with a
/// warning.
constexpr double kUpdateRateAgreementRelative = 0.01;
/// A SampleTimeFine rate outside 1 Hz .. 10 kHz is no IMU output rate (Xsens devices output 1-2000 Hz): the clock is in
/// another unit (DOT microseconds in a file converted to the MT layout), so it never overrides Update Rate.
constexpr double kMinPlausibleRate_hz = 1.0;
constexpr double kMaxPlausibleRate_hz = 10000.0;
/// Where a file has both Quat and Mat columns they are two prints of one orientation; 6-decimal rounding keeps them
/// within ~1e-4 deg, so 0.1 deg of disagreement means the columns are not what their names say.
constexpr double kQuatMatAgreementDeg = 0.1;

struct Columns {
  int packet_counter = -1;
  int sample_time_fine = -1;
  std::array<int, 3> acc{-1, -1, -1};
  std::array<int, 3> gyr{-1, -1, -1};
  std::array<int, 3> mag{-1, -1, -1};
  std::array<int, 4> quat{-1, -1, -1, -1};
  std::array<std::array<int, 3>, 3> mat{{{-1, -1, -1}, {-1, -1, -1}, {-1, -1, -1}}};
  std::array<int, 3> euler{-1, -1, -1};  // Roll, Pitch, Yaw
  std::array<int, 4> dq{-1, -1, -1, -1};  // dq_W, dq_X, dq_Y, dq_Z: orientation increment over one output period
  std::array<int, 3> dv{-1, -1, -1};      // dv[1..3]: velocity increment (specific force integral), m/s
};

using text::iequals;

/// "Mat[i][j]" with i, j in 1..3 -> (i-1, j-1).
std::optional<std::pair<int, int>> mat_index(std::string_view name) {
  if (name.size() != 9 || !iequals(name.substr(0, 4), "Mat[") || name[5] != ']' || name[6] != '[' || name[8] != ']')
    return std::nullopt;
  const int i = name[4] - '1', j = name[7] - '1';
  if (i < 0 || i > 2 || j < 0 || j > 2) return std::nullopt;
  return std::pair{i, j};
}

template <std::size_t N>
bool all_set(const std::array<int, N>& a) {
  return std::all_of(a.begin(), a.end(), [](int c) { return c >= 0; });
}
template <std::size_t N>
bool any_set(const std::array<int, N>& a) {
  return std::any_of(a.begin(), a.end(), [](int c) { return c >= 0; });
}

/// The eight-hex-digit device id at the end of the file name ("..._00B4227C.txt"), or "".
std::string id_from_file_name(const std::string& display_name) {
  const std::string stem = std::filesystem::path(display_name).stem().string();
  const std::size_t us = stem.rfind('_');
  if (us == std::string::npos || stem.size() - us - 1 != 8) return "";
  const std::string id = stem.substr(us + 1);
  for (const char c : id)
    if (!std::isxdigit(static_cast<unsigned char>(c))) return "";
  return id;
}

/// Splits "Acc_X (m/s^2)" or "Gyr_X [deg/s]" into name and unit.
std::pair<std::string_view, std::string_view> xsens_name_and_unit(std::string_view cell) {
  cell = text::trim(cell);
  if (!cell.empty() && (cell.back() == ')' || cell.back() == ']')) {
    const char open = cell.back() == ')' ? '(' : '[';
    const std::size_t at = cell.rfind(open);
    // "Mat[1][1]" and "dv[1]" keep their brackets: a [unit] follows a blank; a (unit) may follow the name directly.
    if (at != std::string_view::npos && at > 0 && (open == '(' || text::is_blank(cell[at - 1])))
      return {text::trim(cell.substr(0, at)), text::trim(cell.substr(at + 1, cell.size() - at - 2))};
  }
  return {cell, {}};
}

/// A column name MT Manager or Xsens DOT writes (so that the line holding it is the column header).
bool is_xsens_column(std::string_view name) {
  static constexpr std::array<const char*, 25> kPrefixes{
      "PacketCounter", "SampleTime", "Acc_",    "Gyr_",   "Mag_",    "Quat_", "Mat[",   "Roll",
      "Pitch",         "Yaw",        "Euler_",  "FreeAcc_", "dq_",   "dv[",   "Status", "Temperature",
      "UTC_",          "Year",       "Pressure", "Latitude", "Vel_", "RateOfTurn", "Counter", "OriInc_",
      "VelInc_"};
  for (const char* p : kPrefixes) {
    const std::string_view prefix(p);
    if (name.size() >= prefix.size() && iequals(name.substr(0, prefix.size()), prefix)) return true;
  }
  return false;
}

enum class XsensUnit { acc, gyr, angle, other };

/// Factor to SI (m/s^2, rad/s) or to degrees (Euler angles) for a unit written in a unit row or a column name;
/// throws on a unit this reader does not know. "" keeps the format's default (`fallback`).
double xsens_unit_scale(XsensUnit kind, std::string_view unit, double fallback, const std::string& file, long line,
                  std::string_view column) {
  unit = text::trim(unit);
  if (unit.empty() || kind == XsensUnit::other) return fallback;
  const auto unknown = [&](const char* expected) -> double {
    throw InputError(file, line,
                     fmt::format("column '{}': unknown unit '{}' (expected {})", text::escaped(column),
                                 text::escaped(unit), expected));
  };
  switch (kind) {
    case XsensUnit::acc:
      if (iequals(unit, "m/s^2") || iequals(unit, "m/s2") || unit == "m/s\xC2\xB2" || iequals(unit, "m/s/s"))
        return 1.0;
      if (iequals(unit, "g")) return kStandardGravity_m_s2;
      return unknown("m/s^2 or g");
    case XsensUnit::gyr:
      if (iequals(unit, "rad/s")) return 1.0;
      if (iequals(unit, "deg/s") || iequals(unit, "dps") || unit == "\xC2\xB0/s") return kDegToRad;
      return unknown("rad/s or deg/s");
    case XsensUnit::angle:
      if (iequals(unit, "deg") || iequals(unit, "degrees") || unit == "\xC2\xB0") return 1.0;
      if (iequals(unit, "rad")) return 1.0 / kDegToRad;
      return unknown("deg or rad");
    case XsensUnit::other:
      break;
  }
  return fallback;
}

/// R = Rz(yaw) Ry(pitch) Rx(roll), angles in degrees (Xsens Euler output, MT Manager manual).
Eigen::Quaterniond from_roll_pitch_yaw_deg(double roll, double pitch, double yaw) {
  return Eigen::AngleAxisd(yaw * kDegToRad, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(pitch * kDegToRad, Eigen::Vector3d::UnitY()) *
         Eigen::AngleAxisd(roll * kDegToRad, Eigen::Vector3d::UnitX());
}

const Eigen::Quaterniond kNaNQuat(kNaN, kNaN, kNaN, kNaN);

}  // namespace

void XsensOptions::validate() const {
  require(std::isfinite(fallback_rate_hz) && fallback_rate_hz >= 0.0,
          fmt::format("XsensOptions::fallback_rate_hz must be finite and >= 0, got {}", fallback_rate_hz));
}

ImuTable parse_xsens(std::string_view text, const std::string& display_name, const XsensOptions& options) {
  std::string utf8_storage;  // the text re-encoded when it is not UTF-8
  bool not_utf8 = false;
  text = text::utf8_text(text, utf8_storage, not_utf8, display_name);
  options.validate();
  const std::string& file = display_name;
  ImuTable table;
  table.source = file;
  if (not_utf8) table.warnings.push_back(text::kNotUtf8Warning);
  table.format = "xsens";

  text::LineReader reader(text, file);
  text::Line line;

  // Header block: "// Key: value" lines (the 2019+ form indents keys under "// Block name:" lines).
  std::optional<double> header_rate_hz;
  std::string device_id, coordinate_system;
  bool block_form = false, any_comment = false;
  bool have_header_line = false;
  // Xsens DOT exports (.csv) put "sep=,", "DeviceTag:,name", "OutputRate:,60Hz", ... lines before the column header.
  bool dot = false;
  std::string dot_tag;
  int preamble_lines = 0;
  std::vector<std::string_view> pre_fields;
  const auto parse_rate = [&](std::string_view value, long line_number) {
    std::string_view v = value;
    if (v.size() >= 2 && iequals(v.substr(v.size() - 2), "Hz")) v = text::trim(v.substr(0, v.size() - 2));
    std::string rate_text(v.substr(0, 32));
    if (rate_text.find('.') == std::string::npos && rate_text.find(',') != std::string::npos)
      rate_text[rate_text.find(',')] = '.';  // "100,0Hz" from a comma-decimal locale
    const text::NumberParse r = rate_text.size() == v.size() ? text::try_parse_number(rate_text) : text::NumberParse{};
    if (!r.ok || !(r.value > 0.0))
      throw InputError(
          file, line_number,
          fmt::format("Update Rate: expected a positive rate such as '100.0Hz', found '{}'", text::escaped(value)));
    return r.value;
  };
  while (reader.next(line)) {
    const std::string_view t = text::trim(line.text);
    if (t.empty()) continue;
    if (t.substr(0, 2) != "//") {
      // The column header is the first line naming an Xsens column; lines before it are a DOT preamble.
      text::split_fields(t, text::detect_delimiter(t), pre_fields, file, line.number);
      bool known = false, numbers = true, any = false;
      for (const auto f : pre_fields) {
        const std::string_view name = xsens_name_and_unit(f).first;
        known |= is_xsens_column(name);
        const text::NumberParse r = text::try_parse_number(text::trim(f));
        numbers &= text::trim(f).empty() || (r.ok && !std::isnan(r.value));
        any |= !text::trim(f).empty();
      }
      if (!any) continue;  // ",,,,": a blank line as a spreadsheet saves it
      if (known || numbers) {  // numbers: data without a header, refused below
        have_header_line = true;
        break;
      }
      if (++preamble_lines > kMaxPreambleLines)
        throw InputError(file, line.number,
                         fmt::format("no column header line within the first {} lines (expected a line such as "
                                     "'PacketCounter<TAB>Acc_X...')",
                                     kMaxPreambleLines));
      if (iequals(t.substr(0, std::min<std::size_t>(4, t.size())), "sep=")) {
        dot = true;
        continue;
      }
      const std::string_view key = text::trim(pre_fields[0]);
      const std::string_view value = pre_fields.size() > 1 ? text::trim(pre_fields[1]) : std::string_view();
      if (key.empty() || key.back() != ':') continue;  // "(c) Xsens Technologies B. V. 2005-2021"
      const std::string_view k = text::trim(key.substr(0, key.size() - 1));
      if (iequals(k, "DeviceTag")) {
        dot = true;
        dot_tag = std::string(value);
      } else if (iequals(k, "OutputRate")) {
        dot = true;
        header_rate_hz = parse_rate(value, line.number);
      } else if (iequals(k, "FirmwareVersion")) {
        table.info.emplace_back("firmware", text::escaped(value, 80));
      } else if (iequals(k, "AppVersion")) {
        dot = true;
        table.info.emplace_back("app version", text::escaped(value, 80));
      } else if (iequals(k, "FilterProfile")) {
        table.info.emplace_back("filter profile", text::escaped(value, 80));
      } else if (iequals(k, "Measurement Mode")) {
        dot = true;
        table.info.emplace_back("measurement mode", text::escaped(value, 80));
      }
      continue;
    }
    any_comment = true;
    const std::string_view body = text::trim(t.substr(2));
    const std::size_t colon = body.find(':');
    if (colon == std::string_view::npos) continue;
    const std::string_view key = text::trim(body.substr(0, colon));
    const std::string_view value = text::trim(body.substr(colon + 1));
    if (value.empty() &&
        (iequals(key, "General information") || iequals(key, "Device information") || iequals(key, "Device settings")))
      block_form = true;
    if (iequals(key, "Update Rate") || iequals(key, "Sample Rate") || iequals(key, "Output Rate") ||
        iequals(key, "Sampling Rate")) {
      header_rate_hz = parse_rate(value, line.number);
    } else if (iequals(key, "DeviceId")) {
      device_id = std::string(value);
    } else if (iequals(key, "Coordinate system")) {
      coordinate_system = std::string(value);
    } else if (iequals(key, "MT Manager version")) {
      table.info.emplace_back("MT Manager version", text::escaped(value, 80));
    } else if (iequals(key, "Firmware Version")) {
      table.info.emplace_back("firmware", text::escaped(value, 80));
    } else if (iequals(key, "Filter Profile")) {
      table.info.emplace_back("filter profile", text::escaped(value, 80));
    } else if (iequals(key, "ProductCode")) {
      table.info.emplace_back("product code", text::escaped(value, 80));
    }
  }
  if (!have_header_line)
    throw InputError(file, reader.line_number() == 0 ? 1 : reader.line_number(),
                     "no column header line (expected a line such as 'PacketCounter<TAB>Acc_X...')");
  table.info.emplace_back("header", dot           ? "Xsens DOT"
                                    : !any_comment ? "none"
                                    : block_form   ? "MT Manager 2019+"
                                                   : "MT Manager (old)");

  // Column header.
  const long header_line = line.number;
  const text::Delimiter delimiter = text::detect_delimiter(line.text);
  table.info.emplace_back("delimiter", text::delimiter_name(delimiter));
  std::vector<std::string_view> fields;
  text::split_fields(line.text, delimiter, fields, file, header_line);
  std::vector<std::string> names;
  names.reserve(fields.size());
  for (const auto f : fields) names.emplace_back(text::trim(f));
  while (!names.empty() && names.back().empty()) names.pop_back();  // a trailing delimiter
  if (!names.empty() && std::all_of(names.begin(), names.end(), [](const std::string& n) {
        const text::NumberParse r = text::try_parse_number(n);
        return r.ok && !std::isnan(r.value);
      }))
    throw InputError(file, header_line, "expected a column header line (PacketCounter, Acc_X, ...), found numbers");
  Columns col;
  FirstUse first_use;
  std::vector<XsensUnit> kinds(names.size(), XsensUnit::other);
  std::vector<std::string> units(names.size());
  for (std::size_t c = 0; c < names.size(); ++c) {
    if (names[c].empty()) throw InputError(file, header_line, fmt::format("column {} has an empty name", c + 1));
    const auto [base, unit] = xsens_name_and_unit(names[c]);
    const std::string n(base);
    units[c] = std::string(unit);
    if (const std::optional<std::size_t> k = first_use.add(n, c))
      throw InputError(
          file, header_line,
          fmt::format("duplicated column name '{}' (columns {} and {})", text::escaped(n), *k + 1, c + 1));
    const int ci = static_cast<int>(c);
    static constexpr std::array<const char*, 3> kXyz{"X", "Y", "Z"};
    static constexpr std::array<const char*, 4> kWxyz{"W", "X", "Y", "Z"};
    for (int a = 0; a < 3; ++a) {
      if (iequals(n, std::string("Acc_") + kXyz[a])) col.acc[a] = ci, kinds[c] = XsensUnit::acc;
      if (iequals(n, std::string("Gyr_") + kXyz[a])) col.gyr[a] = ci, kinds[c] = XsensUnit::gyr;
      if (iequals(n, std::string("Mag_") + kXyz[a])) col.mag[a] = ci;
      if (iequals(n, std::string("Euler_") + kXyz[a])) col.euler[a] = ci, kinds[c] = XsensUnit::angle, dot = true;
    }
    for (int a = 0; a < 4; ++a) {
      if (iequals(n, fmt::format("Quat_q{}", a))) col.quat[a] = ci;
      if (iequals(n, std::string("Quat_") + kWxyz[a])) col.quat[a] = ci, dot = true;  // Xsens DOT names
    }
    // The MTw/Awinda manual's export names are OriInc_w..z / VelInc_X..Z and Counter (16-bit) for the same data.
    for (int a = 0; a < 4; ++a)
      if (iequals(n, std::string("dq_") + kWxyz[a]) || iequals(n, fmt::format("dq_q{}", a)) ||
          iequals(n, std::string("OriInc_") + kWxyz[a]) || iequals(n, fmt::format("OriInc_q{}", a)))
        col.dq[a] = ci;
    for (int a = 0; a < 3; ++a)
      if (iequals(n, fmt::format("dv[{}]", a + 1)) || iequals(n, std::string("dv_") + kXyz[a]) ||
          iequals(n, std::string("VelInc_") + kXyz[a]))
        col.dv[a] = ci;
    if (iequals(n, "PacketCounter") || iequals(n, "Counter")) col.packet_counter = ci;
    if (iequals(n, "SampleTimeFine")) col.sample_time_fine = ci;
    if (iequals(n, "Roll")) col.euler[0] = ci, kinds[c] = XsensUnit::angle;
    if (iequals(n, "Pitch")) col.euler[1] = ci, kinds[c] = XsensUnit::angle;
    if (iequals(n, "Yaw")) col.euler[2] = ci, kinds[c] = XsensUnit::angle;
    if (const auto ij = mat_index(n)) col.mat[ij->first][ij->second] = ci;
  }
  for (auto& [k, v] : table.info)
    if (dot && k == "header") v = "Xsens DOT";
  // Units: MT Manager writes SI units (m/s^2, rad/s, deg); Xsens DOT writes angular rate in deg/s (Xsens DOT user
  // manual, "Output data"). A unit in a column name or in a unit row below the header overrides the default.
  std::vector<double> scale(names.size(), 1.0);
  const auto set_scales = [&](long unit_line) {
    for (std::size_t c = 0; c < names.size(); ++c) {
      const double fallback = kinds[c] == XsensUnit::gyr && dot ? kDegToRad : 1.0;
      scale[c] = xsens_unit_scale(kinds[c], units[c], fallback, file, unit_line, names[c]);
    }
  };
  set_scales(header_line);
  const auto require_complete = [&](bool any, bool all, const char* group) {
    if (any && !all)
      throw InputError(file, header_line, fmt::format("incomplete column group {}: some columns are missing", group));
  };
  require_complete(any_set(col.acc), all_set(col.acc), "Acc_X/Y/Z");
  require_complete(any_set(col.gyr), all_set(col.gyr), "Gyr_X/Y/Z");
  require_complete(any_set(col.mag), all_set(col.mag), "Mag_X/Y/Z");
  require_complete(any_set(col.quat), all_set(col.quat), "Quat_q0..q3 (Quat_W..Z)");
  require_complete(any_set(col.euler), all_set(col.euler), "Roll/Pitch/Yaw (Euler_X/Y/Z)");
  const bool any_mat = any_set(col.mat[0]) || any_set(col.mat[1]) || any_set(col.mat[2]);
  const bool all_mat = all_set(col.mat[0]) && all_set(col.mat[1]) && all_set(col.mat[2]);
  require_complete(any_mat, all_mat, "Mat[1][1]..Mat[3][3]");
  require_complete(any_set(col.dq), all_set(col.dq), "dq_W..dq_Z");
  require_complete(any_set(col.dv), all_set(col.dv), "dv[1]..dv[3]");
  const bool has_acc = all_set(col.acc), has_gyr = all_set(col.gyr), has_mag = all_set(col.mag);
  // Strapdown increments stand in for a missing Gyr/Acc (Xsens DOT's default and high-fidelity modes export only
  // them): converted once the rate is known.
  const bool use_dq = !has_gyr && all_set(col.dq), use_dv = !has_acc && all_set(col.dv);
  enum class Orientation { none, quat, mat, euler };
  const Orientation orientation = all_set(col.quat)    ? Orientation::quat
                                  : all_mat            ? Orientation::mat
                                  : all_set(col.euler) ? Orientation::euler
                                                       : Orientation::none;
  table.info.emplace_back("orientation", orientation == Orientation::quat    ? "Quat_q0..q3"
                                         : orientation == Orientation::mat   ? "Mat[i][j]"
                                         : orientation == Orientation::euler ? "Roll/Pitch/Yaw (deg)"
                                                                             : "none");
  if (!has_acc && !has_gyr && !use_dq && !use_dv) table.warnings.push_back("no Acc_* or Gyr_* columns");

  // Data rows.
  std::vector<std::array<double, 3>> acc, gyr, mag, dv;
  std::vector<Eigen::Quaterniond> dq;
  std::vector<Eigen::Quaterniond> orient;
  std::vector<std::pair<long, double>> sample_time_fine;  // (sample index, ticks)
  std::vector<long> stf_line;                             // the line of each sample_time_fine entry
  long samples = 0, rows_read = 0, first_packet = -1, last_packet = -1, duplicates = 0;
  long mat_projected = 0, bad_quat = 0, quat_mat_disagree = 0;
  const auto push_gap_row = [&] {
    if (has_acc) acc.push_back({kNaN, kNaN, kNaN});
    if (has_gyr) gyr.push_back({kNaN, kNaN, kNaN});
    if (has_mag) mag.push_back({kNaN, kNaN, kNaN});
    if (use_dv) dv.push_back({kNaN, kNaN, kNaN});
    if (use_dq) dq.push_back(kNaNQuat);
    if (orientation != Orientation::none) orient.push_back(kNaNQuat);
    ++samples;
  };
  const std::size_t ncols = names.size();
  bool units_row_seen = false;
  long short_rows = 0;
  // Columns up to the last one this reader reads: a row must have them all.
  std::size_t read_columns = 0;
  {
    std::vector<int> used{col.packet_counter, col.sample_time_fine};
    for (const auto* g : {&col.acc, &col.gyr, &col.mag, &col.euler, &col.dv}) used.insert(used.end(), g->begin(), g->end());
    for (const auto* g : {&col.quat, &col.dq}) used.insert(used.end(), g->begin(), g->end());
    for (const auto& r : col.mat) used.insert(used.end(), r.begin(), r.end());
    for (const int c : used) read_columns = std::max(read_columns, static_cast<std::size_t>(c + 1));
  }
  long counter_modulus = kPacketCounterModulus;
  int empty_counter_col = -1;  // a PacketCounter column empty or NaN from the first data row on
  long first_row_line = 0;
  long zero_acc = 0;
  // A semicolon-separated export comes from a comma-decimal locale: "9,81" is 9.81. In a tab- or blank-separated
  // export a comma cannot separate fields either, so there too it is a decimal comma.
  const bool decimal_comma = delimiter != text::Delimiter::comma;
  while (reader.next(line)) {
    if (text::is_blank_line(line.text)) continue;
    if (text::trim(line.text).substr(0, 2) == "//") continue;  // a comment after the header
    text::split_fields(line.text, delimiter, fields, file, line.number);
    if (delimiter == text::Delimiter::whitespace && fields.size() < ncols) {
      // A space-separated export with empty fields: one space per separator, so runs of spaces are empty fields.
      text::split_fields(text::trim(line.text), text::Delimiter::space, fields, file, line.number);
    }
    if (fields.size() < ncols && fields.size() >= read_columns) {
      // Only unread columns are missing (an exporter that leaves out trailing empty fields): they are empty.
      fields.resize(ncols, std::string_view());
      ++short_rows;
    }
    if (fields.size() < ncols)
      throw InputError(file, line.number,
                       fmt::format("expected {} {}-separated fields (as in the header at line {}), found {}", ncols,
                                   text::delimiter_name(delimiter), header_line, fields.size()));
    for (std::size_t c = ncols; c < fields.size(); ++c)
      if (!text::is_blank_line(fields[c]))
        throw InputError(file, line.number,
                         fmt::format("expected {} fields (as in the header at line {}), found {}", ncols, header_line,
                                     fields.size()));
    if (rows_read == 0 && !units_row_seen) {
      // A unit row under the header ("", "m/s2", "rad/s", ...): no field is a number.
      bool any_text = false, any_number = false;
      for (std::size_t c = 0; c < ncols; ++c) {
        const std::string_view f = text::trim(fields[c]);
        if (f.empty()) continue;
        const text::NumberParse r = text::try_parse_number(f);
        (r.ok || r.out_of_range || r.infinite ? any_number : any_text) = true;
      }
      if (any_text && !any_number) {
        units_row_seen = true;
        for (std::size_t c = 0; c < ncols; ++c)
          if (units[c].empty()) units[c] = std::string(xsens_name_and_unit(fields[c]).first);
        set_scales(line.number);
        table.info.emplace_back("unit row", fmt::format("line {}", line.number));
        continue;
      }
    }
    const auto num = [&](int c, bool gap_allowed) {
      const auto cu = static_cast<std::size_t>(c);
      return scale[cu] * text::parse_number(fields[cu], file, line.number, names[cu], gap_allowed, decimal_comma);
    };
    ++rows_read;
    if (empty_counter_col >= 0) {
      // The column was empty or NaN in the first row (an MT Manager 2019+ export writes NaN for outputs the device did
      // not send): it must stay so, or the file is damaged.
      const std::string_view f = text::trim(fields[static_cast<std::size_t>(empty_counter_col)]);
      if (!f.empty() && !iequals(f, "nan"))
        throw InputError(file, line.number,
                         fmt::format("column 'PacketCounter': '{}' where the first data row (line {}) had none",
                                     text::escaped(f), first_row_line));
    }
    if (rows_read == 1) first_row_line = line.number;
    if (rows_read == 1 && col.packet_counter >= 0) {
      const std::string_view f = text::trim(fields[static_cast<std::size_t>(col.packet_counter)]);
      if (f.empty() || iequals(f, "nan")) {
        empty_counter_col = col.packet_counter;
        col.packet_counter = -1;
        table.warnings.push_back("PacketCounter is empty or NaN: read as absent (gaps from SampleTimeFine, if any)");
      }
    }
    if (col.packet_counter >= 0) {
      const double v = num(col.packet_counter, false);
      // Xsens DOT counts packets in 32 bits (its counters pass 65535 in long recordings); MT Manager in 16.
      if (dot && v >= static_cast<double>(kPacketCounterModulus) && v < kSampleTimeFineModulus && v == std::floor(v))
        counter_modulus = static_cast<long>(kSampleTimeFineModulus);
      if (v < 0 || v >= static_cast<double>(counter_modulus) || v != std::floor(v))
        throw InputError(file, line.number,
                         fmt::format("column 'PacketCounter': expected an integer 0..65535, found '{}'",
                                     text::escaped(text::trim(fields[static_cast<std::size_t>(col.packet_counter)]))));
      const long packet = static_cast<long>(v);
      if (last_packet >= 0) {
        const long step =
            ((packet - last_packet) % counter_modulus + counter_modulus) % counter_modulus;
        if (step == 0) {
          ++duplicates;
          continue;  // the same packet twice: keep the first
        }
        if (step > kMaxDroppedRun)
          throw InputError(
              file, line.number,
              fmt::format("PacketCounter goes back from {} to {} (rows out of order?)", last_packet, packet));
        if (table.dropped_samples + step - 1 > kMaxDroppedPerReceived * rows_read + kMaxDroppedRun)
          throw InputError(file, line.number,
                           fmt::format("PacketCounter jumps from {} to {}: more packets missing than the file can "
                                       "plausibly have dropped",
                                       last_packet, packet));
        for (long k = 1; k < step; ++k) push_gap_row();
        table.dropped_samples += step - 1;
      } else {
        first_packet = packet;
      }
      last_packet = packet;
    }
    if (col.sample_time_fine >= 0) {
      const double v = num(col.sample_time_fine, true);
      if (!std::isnan(v)) {
        if (v < 0 || v >= kSampleTimeFineModulus || v != std::floor(v))
          throw InputError(
              file, line.number,
              fmt::format("column 'SampleTimeFine': expected an integer 0..2^32-1, found '{}'",
                          text::escaped(text::trim(fields[static_cast<std::size_t>(col.sample_time_fine)]))));
        sample_time_fine.emplace_back(samples, v);
        stf_line.push_back(line.number);
      }
    }
    const auto vec3 = [&](const std::array<int, 3>& c) {
      std::array<double, 3> v{num(c[0], true), num(c[1], true), num(c[2], true)};
      if (std::isnan(v[0]) || std::isnan(v[1]) || std::isnan(v[2])) v = {kNaN, kNaN, kNaN};
      return v;
    };
    std::array<double, 3> a = has_acc ? vec3(col.acc) : std::array<double, 3>{};
    std::array<double, 3> g = has_gyr ? vec3(col.gyr) : std::array<double, 3>{};
    if (has_acc && a[0] == 0.0 && a[1] == 0.0 && a[2] == 0.0) {
      // Exactly (0, 0, 0) m/s^2 is no measurement (gravity never vanishes at rest; a printed specific force keeps its
      // noise digits): a placeholder, as the first row of Xsens DOT exports. With a zero gyroscope it marks both.
      a = {kNaN, kNaN, kNaN};
      if (has_gyr && g[0] == 0.0 && g[1] == 0.0 && g[2] == 0.0) g = {kNaN, kNaN, kNaN};
      ++zero_acc;
    }
    if (has_acc) acc.push_back(a);
    if (has_gyr) gyr.push_back(g);
    if (has_mag) mag.push_back(vec3(col.mag));
    if (use_dv) dv.push_back(vec3(col.dv));
    if (use_dq) {
      const Eigen::Quaterniond q(num(col.dq[0], true), num(col.dq[1], true), num(col.dq[2], true),
                                 num(col.dq[3], true));
      dq.push_back(q.coeffs().allFinite() && q.norm() > 1e-6 ? q.normalized() : kNaNQuat);
    }
    if (orientation == Orientation::quat) {
      Eigen::Quaterniond q(num(col.quat[0], true), num(col.quat[1], true), num(col.quat[2], true),
                           num(col.quat[3], true));
      const bool any_nan = q.coeffs().hasNaN();
      const double n = any_nan ? kNaN : q.coeffs().stableNorm();  // no overflow for components near 1e300
      if (any_nan)
        q = kNaNQuat;  // an empty or NaN field: a gap
      else if (q.coeffs().isZero(0.0)) {  // an all-zero quaternion is a device placeholder, not an orientation
        q = kNaNQuat;
        ++bad_quat;
      } else if (!(std::abs(n - 1.0) <= kQuaternionNormTolerance)) {
        throw InputError(file, line.number,
                         fmt::format("Quat_q0..q3 ({:g}, {:g}, {:g}, {:g}) has norm {:.6g}; expected a unit "
                                     "quaternion (q0 = w first) within {} (not an orientation: another column or "
                                     "quantity?)",
                                     q.w(), q.x(), q.y(), q.z(), n, kQuaternionNormTolerance));
      } else {
        q.coeffs() /= n;  // normalised, sign kept
      }
      if (all_mat && std::isfinite(q.w())) {
        Eigen::Matrix3d r;
        for (int i = 0; i < 3; ++i)
          for (int j = 0; j < 3; ++j) r(i, j) = num(col.mat[i][j], true);
        if (r.allFinite() && (r - q.toRotationMatrix()).cwiseAbs().maxCoeff() > kQuatMatAgreementDeg * kDegToRad)
          ++quat_mat_disagree;
      }
      orient.push_back(q);
    } else if (orientation == Orientation::mat) {
      Eigen::Matrix3d r;
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) r(i, j) = num(col.mat[i][j], true);
      if (!r.allFinite()) {
        orient.push_back(kNaNQuat);
      } else {
        const double off = (r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
        if (off > kMatOrthonormalTolerance || r.determinant() < 0.0)
          throw InputError(file, line.number,
                           fmt::format("Mat[1][1]..Mat[3][3] is not a rotation matrix (|R'R - I| = {:.3g}, det = "
                                       "{:.3g})",
                                       off, r.determinant()));
        // Nearest rotation (orthogonal Procrustes) so that the quaternion is exact for the printed matrix.
        const Svd3 svd = svd3(r);
        const Eigen::Matrix3d rr = svd.u * svd.v.transpose();
        if (off > 1e-4) ++mat_projected;
        orient.push_back(Eigen::Quaterniond(rr).normalized());
      }
    } else if (orientation == Orientation::euler) {
      const double roll = num(col.euler[0], true), pitch = num(col.euler[1], true), yaw = num(col.euler[2], true);
      orient.push_back(std::isnan(roll) || std::isnan(pitch) || std::isnan(yaw)
                           ? kNaNQuat
                           : from_roll_pitch_yaw_deg(roll, pitch, yaw));
    }
    ++samples;
  }

  // Rate.
  std::optional<double> stf_rate_hz;
  double median_step = 0.0;  // SampleTimeFine ticks per sample
  if (sample_time_fine.size() >= 2) {
    std::vector<double> steps;
    for (std::size_t k = 1; k < sample_time_fine.size(); ++k) {
      double ticks = sample_time_fine[k].second - sample_time_fine[k - 1].second;
      if (ticks < 0) ticks += kSampleTimeFineModulus;
      const long ds = sample_time_fine[k].first - sample_time_fine[k - 1].first;
      if (ds > 0 && ticks > 0) steps.push_back(ticks / static_cast<double>(ds));
    }
    if (!steps.empty()) {
      // The lower median: of two steps, one a jump over a dropped sample, the shorter is the period.
      std::nth_element(steps.begin(), steps.begin() + static_cast<long>((steps.size() - 1) / 2), steps.end());
      median_step = steps[(steps.size() - 1) / 2];
      // The mean of the steps within one tick of the median (the rounding of a whole-tick clock): whole-microsecond
      // DOT steps (16667, 16666, 16667 us at 60 Hz) average to the true period, where the median alone is 2e-5 off.
      double sum = 0.0;
      long n = 0;
      for (const double step : steps)
        if (std::abs(step - median_step) <= 1.0) sum += step, ++n;
      stf_rate_hz = (dot ? kDotSampleTimeFineHz : kSampleTimeFineHz) / (sum / static_cast<double>(n));
    }
  }
  if (col.packet_counter < 0 && median_step > 0.0) {
    // No PacketCounter: a SampleTimeFine step of k samples is k - 1 dropped samples, inserted as NaN rows.
    std::vector<long> before(static_cast<std::size_t>(samples) + 1, 0);  // rows inserted before sample k
    long inserted = 0, odd = 0;
    for (std::size_t k = 1; k < sample_time_fine.size(); ++k) {
      if (sample_time_fine[k].first - sample_time_fine[k - 1].first != 1) continue;
      double ticks = sample_time_fine[k].second - sample_time_fine[k - 1].second;
      if (ticks < 0) ticks += kSampleTimeFineModulus;
      const double ratio = ticks / median_step;
      const double whole = std::round(ratio);
      if (whole >= 2.0 && std::abs(ratio - whole) <= kDroppedStepFraction) {
        const long n = static_cast<long>(whole) - 1;
        if (inserted + n > kMaxDroppedPerReceived * rows_read + kMaxDroppedRun)
          throw InputError(file, stf_line[k],
                           fmt::format("SampleTimeFine jumps by {} steps: more samples missing than the file can "
                                       "plausibly have dropped",
                                       whole));
        before[static_cast<std::size_t>(sample_time_fine[k].first)] = n;
        inserted += n;
      } else if (ratio > 1.0 + kDroppedStepFraction) {
        ++odd;
      }
    }
    if (odd > 0)
      table.warnings.push_back(
          fmt::format("{} SampleTimeFine steps are not a whole number of samples (no PacketCounter to tell)", odd));
    if (inserted > 0) {
      const auto spread = [&](auto& v, const auto& gap) {
        if (v.empty()) return;
        std::remove_reference_t<decltype(v)> out;
        out.reserve(v.size() + static_cast<std::size_t>(inserted));
        for (std::size_t k = 0; k < v.size(); ++k) {
          for (long g = 0; g < before[k]; ++g) out.push_back(gap);
          out.push_back(v[k]);
        }
        v = std::move(out);
      };
      const std::array<double, 3> gap3{kNaN, kNaN, kNaN};
      spread(acc, gap3);
      spread(gyr, gap3);
      spread(mag, gap3);
      spread(orient, kNaNQuat);
      spread(dv, gap3);
      spread(dq, kNaNQuat);
      samples += inserted;
      table.dropped_samples += inserted;
    }
  }
  if (header_rate_hz) {
    table.rate_hz = *header_rate_hz;
    table.rate_source = "header";
    if (stf_rate_hz && std::abs(*stf_rate_hz - *header_rate_hz) > kUpdateRateAgreementRelative * *header_rate_hz) {
      // The data win (as DataRate against an STO time column): the sensor clock says how far apart the samples are,
      // unless its rate is no IMU's (SampleTimeFine in another unit, as DOT data converted to the MT layout).
      if (*stf_rate_hz >= kMinPlausibleRate_hz && *stf_rate_hz <= kMaxPlausibleRate_hz) {
        table.warnings.push_back(fmt::format("Update Rate {} Hz but SampleTimeFine steps give {:.6g} Hz; using {:.6g} Hz",
                                             *header_rate_hz, *stf_rate_hz, *stf_rate_hz));
        table.rate_hz = *stf_rate_hz;
        table.rate_source = "SampleTimeFine";
      } else {
        table.warnings.push_back(fmt::format("Update Rate {} Hz but SampleTimeFine steps give {:.6g} Hz, no IMU rate "
                                             "(another clock unit?); header kept",
                                             *header_rate_hz, *stf_rate_hz));
      }
    }
  } else if (stf_rate_hz) {
    table.rate_hz = *stf_rate_hz;
    table.rate_source = "SampleTimeFine";
  }
  if (table.rate_source.empty() && options.fallback_rate_hz > 0.0) {
    table.rate_hz = options.fallback_rate_hz;
    table.rate_source = "option";
    table.warnings.push_back(
        fmt::format("no Update Rate header and no SampleTimeFine: using the fallback rate {} Hz", table.rate_hz));
  }
  if (table.rate_source.empty())
    table.warnings.push_back("no Update Rate header, no SampleTimeFine and no fallback rate: rate unknown (0)");

  table.time_s.resize(samples);
  for (long k = 0; k < samples; ++k)
    table.time_s[k] = table.rate_hz > 0.0 ? static_cast<double>(k) / table.rate_hz : kNaN;
  const auto to_series = [](const std::vector<std::array<double, 3>>& v) {
    Series3 s(static_cast<Eigen::Index>(v.size()), 3);
    for (std::size_t k = 0; k < v.size(); ++k)
      for (int a = 0; a < 3; ++a) s(static_cast<Eigen::Index>(k), a) = v[k][static_cast<std::size_t>(a)];
    return s;
  };
  if ((use_dq || use_dv) && !(table.rate_hz > 0.0)) {
    table.warnings.push_back("dq/dv increments but no rate: no gyroscope/accelerometer derived from them");
  } else {
    // omega = 2 log(dq) / T (dq over one output period T = 1 / rate, w >= 0 hemisphere); acc = dv / T.
    if (use_dq) {
      gyr.clear();
      for (Eigen::Quaterniond q : dq) {
        if (!std::isfinite(q.w())) {
          gyr.push_back({kNaN, kNaN, kNaN});
          continue;
        }
        if (q.w() < 0.0) q.coeffs() = -q.coeffs();
        const Eigen::Vector3d v = q.vec();
        const double sin_half = v.norm();
        const double factor = sin_half > 0.0 ? 2.0 * std::atan2(sin_half, q.w()) / sin_half * table.rate_hz : 0.0;
        gyr.push_back({factor * v.x(), factor * v.y(), factor * v.z()});
      }
      table.info.emplace_back("gyroscope", "from dq_* increments (2 log(dq) x rate)");
    }
    if (use_dv) {
      acc.clear();
      for (const auto& d : dv) {
        if (d[0] == 0.0 && d[1] == 0.0 && d[2] == 0.0) {  // a placeholder, as an Acc of exactly (0, 0, 0)
          acc.push_back({kNaN, kNaN, kNaN});
          ++zero_acc;
          continue;
        }
        acc.push_back({d[0] * table.rate_hz, d[1] * table.rate_hz, d[2] * table.rate_hz});
      }
      table.info.emplace_back("accelerometer", "from dv[*] increments (dv x rate)");
    }
  }
  table.acc_m_s2 = to_series(acc);
  table.gyr_rad_s = to_series(gyr);
  table.mag = to_series(mag);
  table.global_from_sensor = std::move(orient);

  // Sensor id: the header's DeviceId, else the file name suffix.
  const std::string id_from_name = id_from_file_name(display_name);
  table.sensor = !device_id.empty() ? device_id : !dot_tag.empty() ? dot_tag : id_from_name;
  if (!device_id.empty() && !id_from_name.empty() && !iequals(device_id, id_from_name))
    table.warnings.push_back(fmt::format("DeviceId {} in the header differs from {} in the file name; using {}",
                                         text::escaped(device_id), id_from_name, text::escaped(device_id)));
  if (!coordinate_system.empty()) {
    table.info.emplace_back("coordinate system", text::escaped(coordinate_system));
    if (!iequals(coordinate_system, "ENU"))
      table.warnings.push_back(fmt::format("global frame is {}, not ENU (z up)", text::escaped(coordinate_system)));
  }
  if (has_mag) table.info.emplace_back("mag unit", "normalised (a.u.)");
  if (first_packet >= 0) {
    // MT Manager's PacketCounter is one counter for every sensor of a recording (the Awinda station's, or a
    // synchronised session's), so two exports pair by it (formats/imu_pairing.h). A DOT sensor counts its own
    // packets (DOT recordings synchronise SampleTimeFine instead): no shared counter.
    if (!dot) {
      table.first_sample_counter = first_packet;
      table.sample_counter_modulus = counter_modulus;
      table.sample_counter_name = "PacketCounter";
    }
    table.info.emplace_back("first packet", std::to_string(first_packet));
    table.info.emplace_back("last packet", std::to_string(last_packet));
  }
  if (table.dropped_samples > 0)
    table.warnings.push_back(
        fmt::format("{} dropped {} ({} gaps) inserted as NaN samples", table.dropped_samples,
                    col.packet_counter >= 0 ? "packets" : "samples",
                    col.packet_counter >= 0 ? "PacketCounter" : "SampleTimeFine"));
  if (duplicates > 0) table.warnings.push_back(fmt::format("{} repeated packets skipped", duplicates));
  if (bad_quat > 0) table.warnings.push_back(fmt::format("{} all-zero quaternions read as gaps", bad_quat));
  if (short_rows > 0)
    table.warnings.push_back(fmt::format("{} rows end before the header's last columns (columns this reader does not "
                                         "read); read as empty",
                                         short_rows));
  if (zero_acc > 0)
    table.warnings.push_back(fmt::format("{} samples with Acc exactly (0, 0, 0) read as gaps (placeholders)", zero_acc));
  if (mat_projected > 0)
    table.warnings.push_back(
        fmt::format("{} Mat rows not orthonormal to 1e-4, projected to a rotation", mat_projected));
  if (quat_mat_disagree > 0)
    table.warnings.push_back(
        fmt::format("{} rows where Quat_q0..q3 and Mat[i][j] disagree by more than {} deg; "
                    "Quat used",
                    quat_mat_disagree, kQuatMatAgreementDeg));
  if (col.packet_counter < 0 && col.sample_time_fine < 0)
    table.warnings.push_back("no PacketCounter or SampleTimeFine column: dropped packets cannot be detected");
  if (rows_read == 0) table.warnings.push_back("no data rows");
  return table;
}

ImuTable read_xsens(const std::filesystem::path& path, const XsensOptions& options) {
  const std::string name = path.string();
  const FileBytes text = read_file_bytes(path, name);
  return parse_xsens(text.view(), name, options);
}

}  // namespace imualign
