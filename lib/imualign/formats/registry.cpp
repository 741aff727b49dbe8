#include "imualign/formats/registry.h"

#include <fmt/format.h>

#include <algorithm>
#include <functional>

#include "imualign/core/error.h"
#include "imualign/core/file_read.h"
#include "imualign/formats/apdm.h"
#include "imualign/formats/c3d.h"
#include "imualign/formats/text_lines.h"
#include "imualign/formats/sto.h"
#include "imualign/formats/trc.h"
#include "imualign/formats/xsens.h"
#include "imualign/core/text.h"

namespace imualign {
namespace {

struct Entry {
  const char* name;
  std::vector<const char*> extensions;
  std::function<MarkerTable(const RecordingRequest&, const std::string&)> markers;  // empty: holds no markers
  std::function<ImuTable(const RecordingRequest&, const std::string&)> imu;         // empty: holds no IMU data
};

const std::vector<Entry>& registry() {
  static const std::vector<Entry> entries = {
      {"c3d",
       {".c3d"},
       [](const RecordingRequest& r, const std::string& name) { return read_c3d(r.path, {}, name); },
       {}},
      {"trc", {".trc"}, [](const RecordingRequest& r, const std::string& name) {
         return parse_trc(read_file_bytes(r.path, name).view(), name);
       }, {}},
      {"xsens",
       {".txt"},
       {},
       [](const RecordingRequest& r, const std::string& name) {
         XsensOptions o;
         o.fallback_rate_hz = r.fallback_rate_hz;
         return parse_xsens(read_file_bytes(r.path, name).view(), name, o);
       }},
      {"apdm",
       {},
       {},
       [](const RecordingRequest& r, const std::string& name) {
         ApdmOptions o;
         o.sensor = r.sensor;
         return parse_apdm(read_file_bytes(r.path, name).view(), name, o);
       }},
      {"sto",
       {".sto", ".mot"},
       {},
       [](const RecordingRequest& r, const std::string& name) {
         const StoTable table = parse_sto(read_file_bytes(r.path, name).view(), name);
         // A table that is not of quaternions is refused as such before any column is asked for.
         if (table.components != 4) return sto_orientation(table, r.sensor);
         if (r.sensor.empty() && table.columns.size() != 1) {
           std::string present;
           for (const std::string& c : table.columns) present += (present.empty() ? "" : ", ") + c;
           throw InputError(name, table.labels_line,
                            fmt::format("the table has {} columns; name one as the sensor: {}", table.columns.size(),
                                        present));
         }
         return sto_orientation(table, r.sensor.empty() ? table.columns.front() : r.sensor);
       }},
      {"csv", {".csv"}, {}, {}},  // the study format's own CSV: read by io/study_reader, listed here for detection
  };
  return entries;
}

const Entry& entry(const std::string& format, const std::string& name) {
  for (const Entry& e : registry())
    if (format == e.name) return e;
  std::string known;
  for (const Entry& e : registry()) known += (known.empty() ? "" : ", ") + std::string(e.name);
  throw InputError(name, 0, fmt::format("unknown format '{}' (known: {})", format, known));
}

std::string display(const RecordingRequest& r) { return r.display_name.empty() ? r.path.string() : r.display_name; }

}  // namespace

std::vector<std::string> formats_for(RecordingKind kind) {
  std::vector<std::string> names;
  for (const Entry& e : registry())
    if (kind == RecordingKind::markers ? bool(e.markers) : bool(e.imu)) names.emplace_back(e.name);
  return names;
}

std::string detect_format(const std::filesystem::path& path, const std::string& display_name) {
  const std::string ext = ascii_lower(path.extension().string());
  if (ext == ".csv") {
    // An APDM export announces itself in its first line; anything else is the study format's CSV.
    // The first 64 KiB hold the first line of any APDM export (its sensor labels); the file is read whole later.
    std::string text = read_text_head(path, display_name, std::size_t{1} << 16);
    if (const text::Utf16 order = text::utf16_byte_order(text); order != text::Utf16::none) {
      // UTF-16: its first line (cut at the first line feed code unit, so that the head never ends inside a
      // character) as UTF-8.
      std::size_t end = 0;
      while (end + 1 < text.size() && !(order == text::Utf16::little_endian ? text[end] == '\n' && text[end + 1] == 0
                                                                              : text[end] == 0 && text[end + 1] == '\n'))
        end += 2;
      text = text::utf16_to_utf8(std::string_view(text).substr(0, end), order, display_name);
    }
    std::string_view first(text);
    if (first.substr(0, 3) == "\xEF\xBB\xBF") first.remove_prefix(3);
    first = first.substr(0, first.find('\n'));
    // Every APDM layout names its quantities in the first line ("Lumbar/Accelerometer/X", "Accelerometer X (g)");
    // the study CSV's header is time_s,gyr_x,...
    if (first.substr(0, 7) == "Format=" || first.find("Accelerometer") != std::string_view::npos ||
        first.find("Gyroscope") != std::string_view::npos)
      return "apdm";
    // An Xsens DOT export starts with "sep=," (or, without its preamble, with PacketCounter,SampleTimeFine,...).
    // An MT Manager export saved as .csv starts with its "// General information:" or "// Start Time:" header.
    if (first.substr(0, 4) == "sep=" || first.substr(0, 13) == "PacketCounter" || first.substr(0, 2) == "//")
      return "xsens";
    return "csv";
  }
  for (const Entry& e : registry())
    for (const char* x : e.extensions)
      if (ext == x) return e.name;
  throw InputError(display_name, 0,
                   fmt::format("cannot tell the format from the extension '{}': give it as {{file: ..., format: c3d|trc|"
                               "xsens|apdm|sto|csv}}",
                               path.extension().string()));
}

MarkerTable read_marker_recording(const RecordingRequest& request) {
  const std::string name = display(request);
  const std::string format = request.format.empty() ? detect_format(request.path, name) : request.format;
  const Entry& e = entry(format, name);
  if (!e.markers)
    throw InputError(name, 0,
                     format == "csv"
                         ? std::string("a study CSV is read by the study reader, not as a lab recording (marker "
                                       "formats: c3d, trc)")
                         : fmt::format("a {} file holds no marker trajectories (marker formats: c3d, trc)", format));
  return e.markers(request, name);
}

ImuTable read_imu_recording(const RecordingRequest& request) {
  const std::string name = display(request);
  const std::string format = request.format.empty() ? detect_format(request.path, name) : request.format;
  const Entry& e = entry(format, name);
  if (!e.imu)
    throw InputError(name, 0,
                     format == "csv"
                         ? std::string("a study CSV is read by the study reader, not as a lab recording (IMU formats: "
                                       "xsens, apdm, sto)")
                         : fmt::format("a {} file holds no IMU data (IMU formats: xsens, apdm, sto)", format));
  return e.imu(request, name);
}

}  // namespace imualign
