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
constexpr double kSampleTimeFineModulus = 4294967296.0;
/// Mat[i][j] entries are printed with 6 decimals; a rotation matrix read back deviates from orthonormal by ~1e-6.
/// Beyond 1e-2 the nine numbers are not a rotation (a wrong column, a corrupt row) and the row is refused.
constexpr double kMatOrthonormalTolerance = 1e-2;
/// Update Rate against the SampleTimeFine rate: the 10 kHz clock resolves 100 Hz steps to 1 %, so beyond that the
/// two disagree (a header copied from another file, or a resampled export) and a warning says so.
constexpr double kUpdateRateAgreementRelative = 0.01;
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
  options.validate();
  const std::string& file = display_name;
  ImuTable table;
  table.source = file;
  table.format = "xsens";

  text::LineReader reader(text, file);
  text::Line line;

  // Header block: "// Key: value" lines (the 2019+ form indents keys under "// Block name:" lines).
  std::optional<double> header_rate_hz;
  std::string device_id, coordinate_system;
  bool block_form = false, any_comment = false;
  bool have_header_line = false;
  while (reader.next(line)) {
    const std::string_view t = text::trim(line.text);
    if (t.empty()) continue;
    if (t.substr(0, 2) != "//") {
      have_header_line = true;
      break;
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
      std::string_view v = value;
      if (v.size() >= 2 && iequals(v.substr(v.size() - 2), "Hz")) v = text::trim(v.substr(0, v.size() - 2));
      std::string rate_text(v.substr(0, 32));
      if (rate_text.find('.') == std::string::npos && rate_text.find(',') != std::string::npos)
        rate_text[rate_text.find(',')] = '.';  // "100,0Hz" from a comma-decimal locale
      const text::NumberParse r =
          rate_text.size() == v.size() ? text::try_parse_number(rate_text) : text::NumberParse{};
      if (!r.ok || !(r.value > 0.0))
        throw InputError(
            file, line.number,
            fmt::format("Update Rate: expected a positive rate such as '100.0Hz', found '{}'", text::escaped(value)));
      header_rate_hz = r.value;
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
  table.info.emplace_back("header", !any_comment ? "none" : block_form ? "MT Manager 2019+" : "MT Manager (old)");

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
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::string& n = names[c];
    if (n.empty()) throw InputError(file, header_line, fmt::format("column {} has an empty name", c + 1));
    if (const std::optional<std::size_t> k = first_use.add(n, c))
      throw InputError(
          file, header_line,
          fmt::format("duplicated column name '{}' (columns {} and {})", text::escaped(n), *k + 1, c + 1));
    const int ci = static_cast<int>(c);
    static constexpr std::array<const char*, 3> kXyz{"X", "Y", "Z"};
    for (int a = 0; a < 3; ++a) {
      if (iequals(n, std::string("Acc_") + kXyz[a])) col.acc[a] = ci;
      if (iequals(n, std::string("Gyr_") + kXyz[a])) col.gyr[a] = ci;
      if (iequals(n, std::string("Mag_") + kXyz[a])) col.mag[a] = ci;
    }
    for (int a = 0; a < 4; ++a)
      if (iequals(n, fmt::format("Quat_q{}", a))) col.quat[a] = ci;
    if (iequals(n, "PacketCounter")) col.packet_counter = ci;
    if (iequals(n, "SampleTimeFine")) col.sample_time_fine = ci;
    if (iequals(n, "Roll")) col.euler[0] = ci;
    if (iequals(n, "Pitch")) col.euler[1] = ci;
    if (iequals(n, "Yaw")) col.euler[2] = ci;
    if (const auto ij = mat_index(n)) col.mat[ij->first][ij->second] = ci;
  }
  const auto require_complete = [&](bool any, bool all, const char* group) {
    if (any && !all)
      throw InputError(file, header_line, fmt::format("incomplete column group {}: some columns are missing", group));
  };
  require_complete(any_set(col.acc), all_set(col.acc), "Acc_X/Y/Z");
  require_complete(any_set(col.gyr), all_set(col.gyr), "Gyr_X/Y/Z");
  require_complete(any_set(col.mag), all_set(col.mag), "Mag_X/Y/Z");
  require_complete(any_set(col.quat), all_set(col.quat), "Quat_q0..q3");
  require_complete(any_set(col.euler), all_set(col.euler), "Roll/Pitch/Yaw");
  const bool any_mat = any_set(col.mat[0]) || any_set(col.mat[1]) || any_set(col.mat[2]);
  const bool all_mat = all_set(col.mat[0]) && all_set(col.mat[1]) && all_set(col.mat[2]);
  require_complete(any_mat, all_mat, "Mat[1][1]..Mat[3][3]");
  const bool has_acc = all_set(col.acc), has_gyr = all_set(col.gyr), has_mag = all_set(col.mag);
  enum class Orientation { none, quat, mat, euler };
  const Orientation orientation = all_set(col.quat)    ? Orientation::quat
                                  : all_mat            ? Orientation::mat
                                  : all_set(col.euler) ? Orientation::euler
                                                       : Orientation::none;
  table.info.emplace_back("orientation", orientation == Orientation::quat    ? "Quat_q0..q3"
                                         : orientation == Orientation::mat   ? "Mat[i][j]"
                                         : orientation == Orientation::euler ? "Roll/Pitch/Yaw (deg)"
                                                                             : "none");
  if (!has_acc && !has_gyr) table.warnings.push_back("no Acc_* or Gyr_* columns");

  // Data rows.
  std::vector<std::array<double, 3>> acc, gyr, mag;
  std::vector<Eigen::Quaterniond> orient;
  std::vector<std::pair<long, double>> sample_time_fine;  // (sample index, ticks)
  long samples = 0, rows_read = 0, first_packet = -1, last_packet = -1, duplicates = 0;
  long mat_projected = 0, bad_quat = 0, quat_mat_disagree = 0;
  const auto push_gap_row = [&] {
    if (has_acc) acc.push_back({kNaN, kNaN, kNaN});
    if (has_gyr) gyr.push_back({kNaN, kNaN, kNaN});
    if (has_mag) mag.push_back({kNaN, kNaN, kNaN});
    if (orientation != Orientation::none) orient.push_back(kNaNQuat);
    ++samples;
  };
  const std::size_t ncols = names.size();
  // A semicolon-separated export comes from a comma-decimal locale: "9,81" is 9.81.
  const bool decimal_comma = delimiter == text::Delimiter::semicolon;
  while (reader.next(line)) {
    if (text::is_blank_line(line.text)) continue;
    if (text::trim(line.text).substr(0, 2) == "//") continue;  // a comment after the header
    text::split_fields(line.text, delimiter, fields, file, line.number);
    if (delimiter == text::Delimiter::whitespace && fields.size() < ncols) {
      // A space-separated export with empty fields: one space per separator, so runs of spaces are empty fields.
      text::split_fields(text::trim(line.text), text::Delimiter::space, fields, file, line.number);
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
    const auto num = [&](int c, bool gap_allowed) {
      return text::parse_number(fields[static_cast<std::size_t>(c)], file, line.number,
                                names[static_cast<std::size_t>(c)], gap_allowed, decimal_comma);
    };
    ++rows_read;
    if (col.packet_counter >= 0) {
      const double v = num(col.packet_counter, false);
      if (v < 0 || v >= kPacketCounterModulus || v != std::floor(v))
        throw InputError(file, line.number,
                         fmt::format("column 'PacketCounter': expected an integer 0..65535, found '{}'",
                                     text::escaped(text::trim(fields[static_cast<std::size_t>(col.packet_counter)]))));
      const long packet = static_cast<long>(v);
      if (last_packet >= 0) {
        const long step =
            ((packet - last_packet) % kPacketCounterModulus + kPacketCounterModulus) % kPacketCounterModulus;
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
      }
    }
    const auto vec3 = [&](const std::array<int, 3>& c) {
      std::array<double, 3> v{num(c[0], true), num(c[1], true), num(c[2], true)};
      if (std::isnan(v[0]) || std::isnan(v[1]) || std::isnan(v[2])) v = {kNaN, kNaN, kNaN};
      return v;
    };
    if (has_acc) acc.push_back(vec3(col.acc));
    if (has_gyr) gyr.push_back(vec3(col.gyr));
    if (has_mag) mag.push_back(vec3(col.mag));
    if (orientation == Orientation::quat) {
      Eigen::Quaterniond q(num(col.quat[0], true), num(col.quat[1], true), num(col.quat[2], true),
                           num(col.quat[3], true));
      const double n = q.norm();
      if (!std::isfinite(n))
        q = kNaNQuat;
      else if (n < 1e-6) {  // an all-zero quaternion is a device placeholder, not an orientation
        q = kNaNQuat;
        ++bad_quat;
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
  if (sample_time_fine.size() >= 2) {
    std::vector<double> steps;
    for (std::size_t k = 1; k < sample_time_fine.size(); ++k) {
      double ticks = sample_time_fine[k].second - sample_time_fine[k - 1].second;
      if (ticks < 0) ticks += kSampleTimeFineModulus;
      const long ds = sample_time_fine[k].first - sample_time_fine[k - 1].first;
      if (ds > 0 && ticks > 0) steps.push_back(ticks / static_cast<double>(ds));
    }
    if (!steps.empty()) {
      std::nth_element(steps.begin(), steps.begin() + static_cast<long>(steps.size() / 2), steps.end());
      stf_rate_hz = kSampleTimeFineHz / steps[steps.size() / 2];
    }
  }
  if (header_rate_hz) {
    table.rate_hz = *header_rate_hz;
    table.rate_source = "header";
    if (stf_rate_hz && std::abs(*stf_rate_hz - *header_rate_hz) > kUpdateRateAgreementRelative * *header_rate_hz)
      table.warnings.push_back(fmt::format("Update Rate {} Hz but SampleTimeFine steps give {:.6g} Hz; header kept",
                                           *header_rate_hz, *stf_rate_hz));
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
  table.acc_m_s2 = to_series(acc);
  table.gyr_rad_s = to_series(gyr);
  table.mag = to_series(mag);
  table.global_from_sensor = std::move(orient);

  // Sensor id: the header's DeviceId, else the file name suffix.
  const std::string id_from_name = id_from_file_name(display_name);
  table.sensor = !device_id.empty() ? device_id : id_from_name;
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
    table.first_sample_counter = first_packet;
    table.sample_counter_modulus = kPacketCounterModulus;
    table.sample_counter_name = "PacketCounter";
    table.info.emplace_back("first packet", std::to_string(first_packet));
    table.info.emplace_back("last packet", std::to_string(last_packet));
  }
  if (table.dropped_samples > 0)
    table.warnings.push_back(
        fmt::format("{} dropped packets (PacketCounter gaps) inserted as NaN samples", table.dropped_samples));
  if (duplicates > 0) table.warnings.push_back(fmt::format("{} repeated packets skipped", duplicates));
  if (bad_quat > 0) table.warnings.push_back(fmt::format("{} all-zero quaternions read as gaps", bad_quat));
  if (mat_projected > 0)
    table.warnings.push_back(
        fmt::format("{} Mat rows not orthonormal to 1e-4, projected to a rotation", mat_projected));
  if (quat_mat_disagree > 0)
    table.warnings.push_back(
        fmt::format("{} rows where Quat_q0..q3 and Mat[i][j] disagree by more than {} deg; "
                    "Quat used",
                    quat_mat_disagree, kQuatMatAgreementDeg));
  if (col.packet_counter < 0) table.warnings.push_back("no PacketCounter column: dropped packets cannot be detected");
  if (rows_read == 0) table.warnings.push_back("no data rows");
  return table;
}

ImuTable read_xsens(const std::filesystem::path& path, const XsensOptions& options) {
  const std::string name = path.string();
  const FileBytes text = read_file_bytes(path, name);
  return parse_xsens(text.view(), name, options);
}

}  // namespace imualign
