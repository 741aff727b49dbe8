// `imualign convert FILE OUT.csv [--format F] [--sensor NAME] [--allow-missing]`: any supported recording in the
// study format's own CSV (docs/study-format.md): markers as time_s,<name>_x,<name>_y,<name>_z,... in millimetres
// with empty fields for gaps; IMU data as time_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z in rad/s and m/s^2.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>

#include "commands/command.h"
#include "imualign/core/error.h"
#include "imualign/formats/registry.h"
#include "imualign/io/tables/atomic_output.h"
#include "imualign/io/tables/csv.h"

namespace imualign::cli {
namespace {

struct ConvertOptions {
  std::string file;
  std::string out;
  std::string format;
  std::string sensor;
  bool allow_missing = false;
  double rate_hz = 0.0;
};

void append_number(std::string& s, double v, const char* spec) {
  s += ',';
  if (std::isfinite(v)) s += fmt::format(fmt::runtime(spec), v);
}

std::string marker_csv(const MarkerTable& t) {
  std::string s = "time_s";
  // A label may hold a comma or a quote (TRC names are tab-separated, C3D's are free text): quoted per RFC 4180,
  // as the study CSV reader reads them.
  for (const std::string& label : t.labels)
    for (const char* axis : {"_x", "_y", "_z"}) s += "," + csv_field(label + axis);
  s += '\n';
  for (long f = 0; f < t.frames(); ++f) {
    s += fmt::format("{:.10g}", t.time_s[f]);
    for (const Series3& p : t.positions_m)
      for (int k = 0; k < 3; ++k) append_number(s, p(f, k) * 1e3, "{:.10g}");
    s += '\n';
  }
  return s;
}

std::string imu_csv(const ImuTable& t, bool allow_missing) {
  if (t.gyr_rad_s.rows() == 0 && !allow_missing)
    throw InputError(t.source, 0, "the file has no gyroscope channels (Gyr_* / Gyroscope); pass --allow-missing to write "
                                  "empty gyr_* columns");
  if (t.acc_m_s2.rows() == 0 && !allow_missing)
    throw InputError(t.source, 0, "the file has no accelerometer channels; pass --allow-missing to write empty acc_* columns");
  std::string s = "time_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n";
  for (long i = 0; i < t.samples(); ++i) {
    s += fmt::format("{:.10g}", t.time_s[i]);
    for (const Series3* m : {&t.gyr_rad_s, &t.acc_m_s2})
      for (int k = 0; k < 3; ++k) append_number(s, m->rows() ? (*m)(i, k) : NAN, "{:.9g}");
    s += '\n';
  }
  return s;
}

int convert(const ConvertOptions& o, const GlobalOptions& global) {
  RecordingRequest request;
  request.path = o.file;
  request.format = o.format;
  request.sensor = o.sensor;
  request.fallback_rate_hz = o.rate_hz;
  const std::string format = o.format.empty() ? detect_format(o.file, o.file) : o.format;
  request.format = format;
  const std::vector<std::string> marker_formats = formats_for(RecordingKind::markers);
  const bool markers = std::find(marker_formats.begin(), marker_formats.end(), format) != marker_formats.end();
  if (format == "csv") throw InputError(o.file, 0, "already in the study format's CSV; nothing to convert");
  std::string text;
  std::string what;
  if (markers) {
    const MarkerTable t = read_marker_recording(request);
    text = marker_csv(t);
    what = fmt::format("{} markers x {} frames", t.labels.size(), t.frames());
  } else {
    const ImuTable t = read_imu_recording(request);
    if (t.samples() > 1 && !(t.rate_hz > 0.0))
      throw InputError(o.file, 0, "the file gives no sample rate, so its time column cannot be written; pass --rate-hz");
    text = imu_csv(t, o.allow_missing);
    what = fmt::format("{} samples at {} Hz{}", t.samples(), t.rate_hz,
                       t.dropped_samples ? fmt::format(", {} dropped (empty fields)", t.dropped_samples) : "");
  }
  const std::filesystem::path out(o.out);
  AtomicOutputBatch batch(out.parent_path().empty() ? std::filesystem::path(".") : out.parent_path());
  batch.add(out.filename().string(), text);
  batch.commit();
  if (!global.quiet) std::printf("%s (%s): %s -> %s\n", o.file.c_str(), format.c_str(), what.c_str(), o.out.c_str());
  return kSuccess;
}

const CommandRegistration convert_registration{
    "convert", "Write any supported recording (C3D, TRC, Xsens, APDM, STO) in the study format's CSV",
    [](CLI::App& sub, const GlobalOptions& global) {
      auto o = std::make_shared<ConvertOptions>();
      sub.add_option("file", o->file, "The recording")->required();
      sub.add_option("out", o->out, "The CSV to write")->required();
      sub.add_option("--format", o->format, "c3d | trc | xsens | apdm | sto (default: from the extension)");
      sub.add_option("--sensor", o->sensor, "The sensor of a multi-sensor file (APDM label or id, STO column)");
      sub.add_option("--rate-hz", o->rate_hz, "Sample rate of an IMU file that gives none (Hz)")
          ->check(CLI::Range(0.0, 1e6));
      sub.add_flag("--allow-missing", o->allow_missing, "Write empty columns for channels the file does not have");
      return [o, &global] { return convert(*o, global); };
    }};

}  // namespace
}  // namespace imualign::cli
