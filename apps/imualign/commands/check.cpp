// `imualign check STUDY.yaml`: validates a study folder and prints its inventory; runs no model, writes nothing.
#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>

#include "commands/command.h"
#include "imualign/core/error.h"
#include "imualign/core/text.h"
#include "imualign/core/file_read.h"
#include "imualign/formats/apdm.h"
#include "imualign/formats/registry.h"
#include "imualign/formats/sto.h"
#include "imualign/io/study/plausibility.h"
#include "imualign/io/study/study_reader.h"
#include "imualign/pipeline/window_selection.h"

namespace imualign::cli {
namespace {

struct CheckOptions {
  std::string study;
  std::string format;
  std::string sensor;
};

void print_facts(const std::vector<std::pair<std::string, std::string>>& info,
                 const std::vector<std::string>& warnings) {
  for (const auto& [key, value] : info) fmt::print("  {:<22} {}\n", key, value);
  for (const std::string& w : warnings) fmt::print("  warning: {}\n", w);
}

/// `imualign check FILE`: the inventory of one recording in any supported format.
int check_file(const CheckOptions& o) {
  RecordingRequest request;
  request.path = o.study;
  request.sensor = o.sensor;
  request.format = o.format.empty() ? detect_format(o.study, o.study) : o.format;
  if (request.format == "csv")
    throw InputError(o.study, 0, "a study-format CSV is checked within its study: imualign check study.yaml");
  const std::vector<std::string> marker_formats = formats_for(RecordingKind::markers);
  if (std::find(marker_formats.begin(), marker_formats.end(), request.format) != marker_formats.end()) {
    const MarkerTable t = read_marker_recording(request);
    fmt::print("{}: {} markers\n", o.study, request.format);
    fmt::print("  {:<22} {} Hz\n  {:<22} {} (first frame {}, {:.3f} s from {:.3f} s)\n  {:<22} {} (read as m)\n",
               "rate", t.rate_hz, "frames", t.frames(), t.first_frame,
               t.frames() > 0 ? t.time_s[t.frames() - 1] - t.time_s[0] : 0.0, t.frames() > 0 ? t.time_s[0] : 0.0,
               "units", t.units);
    print_facts(t.info, t.warnings);
    fmt::print("  {} labels; gaps per label (frames):\n", t.labels.size());
    for (std::size_t i = 0; i < t.labels.size(); ++i)
      fmt::print("    {:<20} {}\n", t.labels[i], i < t.gap_frames.size() ? t.gap_frames[i] : 0);
    return kSuccess;
  }
  if (request.format == "sto" && o.sensor.empty()) {
    // A table, not one sensor: what it holds, and which columns a study can name as a sensor.
    const StoTable t = parse_sto(read_file_bytes(request.path, o.study).view(), o.study);
    fmt::print("{}: sto table ({} header{})\n", o.study, t.header_form, t.name.empty() ? "" : ", name " + t.name);
    fmt::print("  {:<22} {}{}\n  {:<22} {} ({:.3f} s from {:.3f} s)\n", "data type", t.data_type,
               t.in_degrees ? ", angles in degrees" : "", "rows", t.rows(),
               t.rows() > 0 ? t.time_s[t.rows() - 1] - t.time_s[0] : 0.0, t.rows() > 0 ? t.time_s[0] : 0.0);
    fmt::print("  {:<22} {}\n", "rate",
               t.rate_hz > 0.0 ? fmt::format("{:g} Hz (from {})", t.rate_hz, t.rate_source) : std::string("unknown"));
    print_facts(t.header, t.warnings);
    fmt::print("  {} columns{}:\n", t.columns.size(),
               t.components == 4 ? " (orientations: each can be a study's IMU file with `sensor: <column>`)"
                                 : " (not IMU orientations: a study reads only DataType=Quaternion tables)");
    for (const std::string& c : t.columns) fmt::print("    {}\n", escape_for_terminal(c));
    return kSuccess;
  }
  const auto print_imu = [&](const ImuTable& t) {
    fmt::print("{}: {} IMU{}\n", o.study, request.format, t.sensor.empty() ? "" : " sensor " + t.sensor);
    fmt::print("  {:<22} {} Hz ({})\n  {:<22} {}\n  {:<22} {}\n", "rate", t.rate_hz,
               t.rate_source.empty() ? "none in the file: the study's sample_rate_hz is used" : "from " + t.rate_source,
               "samples", t.samples(), "dropped samples", t.dropped_samples);
    fmt::print("  {:<22} gyroscope {}, accelerometer {}, magnetometer {}, orientation {}\n", "channels",
               t.gyr_rad_s.rows() ? "yes (rad/s)" : "no", t.acc_m_s2.rows() ? "yes (m/s^2)" : "no",
               t.mag.rows() ? "yes" : "no", t.global_from_sensor.empty() ? "no" : "yes");
    print_facts(t.info, t.warnings);
  };
  if (request.format == "apdm" && o.sensor.empty()) {
    // Every sensor of a multi-sensor export, each as a study would read it with `sensor: <label>`.
    const FileBytes bytes = read_file_bytes(request.path, o.study);
    const std::vector<std::string> sensors = apdm_sensors(bytes.view(), o.study);
    if (sensors.size() > 1) {
      fmt::print("{}: apdm export with {} sensors (a study names one with `sensor: <label>`)\n\n", o.study,
                 sensors.size());
      for (std::size_t i = 0; i < sensors.size(); ++i) {
        // apdm_sensors gives "label (device id)", or the label alone: read by the id where there is one.
        ApdmOptions options;
        const std::string& name = sensors[i];
        const std::size_t open = name.rfind(" (");
        options.sensor = open != std::string::npos && name.back() == ')' ? name.substr(open + 2, name.size() - open - 3)
                                                                         : name;
        if (i > 0) fmt::print("\n");
        print_imu(parse_apdm(bytes.view(), o.study, options));
      }
      return kSuccess;
    }
  }
  print_imu(read_imu_recording(request));
  return kSuccess;
}

/// Counts of each level of a factor, in order of first appearance.
template <class Level>
std::string level_counts(const std::vector<Trial>& trials, Level (*level)(const Trial&)) {
  std::vector<std::pair<std::string, int>> counts;
  for (const Trial& t : trials) {
    const std::string name = fmt::format("{}", level(t));
    auto it = std::find_if(counts.begin(), counts.end(), [&](const auto& c) { return c.first == name; });
    if (it == counts.end()) counts.emplace_back(name, 1);
    else ++it->second;
  }
  std::string out;
  for (const auto& [name, n] : counts) out += fmt::format("{}{} ({})", out.empty() ? "" : ", ", name, n);
  return out;
}

std::string plane_of(const Trial& t) { return to_string(t.info.plane); }
std::string excitation_of(const Trial& t) { return to_string(t.info.excitation); }
double rom_of(const Trial& t) { return t.info.rom_deg; }

std::string models_list(const std::vector<ModelKind>& models) {
  std::string out;
  for (ModelKind m : models) out += (out.empty() ? "" : ", ") + to_string(m);
  return out;
}

void print_inventory(const LoadedStudy& loaded) {
  const Study& s = loaded.study;
  const PipelineOptions& p = loaded.pipeline;
  long total_samples = 0;
  double total_s = 0.0;
  for (const TrialInventory& inv : loaded.inventory) total_samples += inv.samples, total_s += inv.duration_s;

  fmt::print("study {} ({}): valid, format {}\n", s.name, loaded.study_file.string(), kStudyFormat);
  if (s.optical) {
    fmt::print("  specimen  {} leg; femur {} landmarks, {} cluster markers; tibia {} landmarks, {} cluster markers\n",
               to_string(s.specimen.side), s.specimen.femur.landmarks.size(), s.specimen.femur.cluster.size(),
               s.specimen.tibia.landmarks.size(), s.specimen.tibia.cluster.size());
    fmt::print("  units     gyroscope {}, accelerometer {}, markers {}, specimen {} (read as rad/s, m/s^2, m)\n",
               loaded.units.gyroscope, loaded.units.accelerometer, loaded.units.markers, loaded.units.specimen);
  } else {
    fmt::print("  specimen  none: a marker-free study (IMUs only; axes in sensor frames, no truth, no errors)\n");
    fmt::print("  units     gyroscope {}, accelerometer {} (read as rad/s, m/s^2)\n", loaded.units.gyroscope,
               loaded.units.accelerometer);
  }
  const WindowSpec& w = s.windows;
  switch (w.placement) {
    case WindowPlacement::consecutive:
      fmt::print("  sampling  {} Hz; windows {} x {} samples from sample {}\n", s.sample_rate_hz, w.count, w.length,
                 w.offset);
      break;
    case WindowPlacement::starts:
      fmt::print("  sampling  {} Hz; windows of {} samples at the starts given per trial\n", s.sample_rate_hz,
                 w.length);
      break;
    case WindowPlacement::active:
      fmt::print("  sampling  {} Hz; windows of {} samples where both gyroscopes reach {} rad/s for {:g} % of the "
                 "window, {} samples apart{}{}\n",
                 s.sample_rate_hz, w.length, w.active_min_rate_rad_s, 100.0 * w.active_fraction, w.min_gap,
                 w.count > 0 ? fmt::format(", at most {} per trial", w.count) : std::string(),
                 w.offset > 0 ? fmt::format(", from sample {}", w.offset) : std::string());
      break;
  }
  fmt::print("  models    {}\n", models_list(s.models));
  fmt::print("  output    {} (not written by check)\n", loaded.output_dir.string());
  fmt::print("  trials    {} trials, {} samples, {:.2f} s in total\n\n", s.trials.size(), total_samples, total_s);

  const int max_gap = p.tracking.interpolation == GapInterpolation::none ? 0 : p.tracking.max_gap_samples;
  fmt::print("{:<10} {:<10} {:<10} {:>7} {:>8} {:>10} {:>7}  gaps per marker: samples/runs/longest\n", "trial",
             "plane", "excitation", "rom_deg", "samples", "duration_s", "windows");
  int total_windows = 0;
  bool long_gaps = false;
  for (std::size_t i = 0; i < s.trials.size(); ++i) {
    const TrialInfo& info = s.trials[i].info;
    const TrialInventory& inv = loaded.inventory[i];
    std::string gaps;
    for (const MarkerGaps& g : inv.markers) {
      const bool too_long = g.longest_gap > max_gap;
      long_gaps = long_gaps || too_long;
      gaps += fmt::format("  {} {}/{}/{}{}", g.name, g.gap_samples, g.gap_runs, g.longest_gap, too_long ? "!" : "");
    }
    // Where the windows lie, as `run` will place them (active windows depend on the recording).
    const std::size_t windows =
        model_window_starts(w, s.trials[i], s.sample_rate_hz, p.models.lowpass_hz, p.models.lowpass_order).size();
    total_windows += static_cast<int>(windows);
    fmt::print("{:<10} {:<10} {:<10} {:>7} {:>8} {:>10.2f} {:>7}{}\n", info.id, to_string(info.plane),
               to_string(info.excitation), info.rom_deg, inv.samples, inv.duration_s, windows, gaps);
    const bool foreign = !inv.formats.empty() && inv.formats != "csv, csv, csv";
    for (const FileInventory& f : inv.files)
      if (!foreign && f.gaps > 0 && f.role != "markers")
        fmt::print("{:<10} {:<9} {}: {} dropped samples (all six channels empty), skipped as gaps\n", "", f.role,
                   escape_for_terminal(f.file), f.gaps);
    if (foreign) {
      for (const FileInventory& f : inv.files)
        fmt::print("{:<10} {:<9} {} ({}): {} Hz, {:.2f} s, {}{}\n", "", f.role, escape_for_terminal(f.file), f.format,
                   f.rate_hz > 0.0 ? fmt::format("{:g}", f.rate_hz) : std::string("no rate"), f.duration_s,
                   f.contents,
                   f.gaps ? fmt::format(", {} {}", f.gaps, f.role == "markers" ? "gap frames" : "dropped samples")
                          : "");
      for (const FileInventory& f : inv.files)
        for (const std::string& warning : f.warnings)
          fmt::print("{:<10} warning: {}: {}\n", "", escape_for_terminal(f.file), escape_for_terminal(warning));
      if (!inv.imu_pairing.empty()) fmt::print("{:<10} IMUs {}\n", "", inv.imu_pairing);
      fmt::print("{:<10} sync {}{}\n", "", inv.sync,
                 inv.trimmed_samples ? fmt::format("; {} samples past the common span dropped", inv.trimmed_samples)
                                     : "");
    }
  }
  // The figures the plausibility checks judged, beside their limits (docs/reliability.md, "Physical limits").
  const auto pair = [](const std::array<double, 2>& v, const char* format) {
    std::string out;
    for (std::size_t b = 0; b < 2; ++b)
      out += (b ? " / " : "") + (std::isfinite(v[b]) ? fmt::format(fmt::runtime(format), v[b]) : std::string("-"));
    return out;
  };
  fmt::print("\nplausibility per trial, femur / tibia (limits: cluster fit <= {:g} mm; median |acc| {:.3g} to {:.3g} "
             "m/s^2; gyroscope turn / accelerometer tilt >= {:.3g}; gravity turned by the gyroscope misses by <= "
             "{:g} x the tilt, and by less than {:g} x the miss with the gyroscope's sign reversed; - = not judged)\n",
             loaded.limits.cluster_fit_m * 1e3, kStandardGravity_m_s2 / kMaxGravityRatio,
             kStandardGravity_m_s2 * kMaxGravityRatio, kMinGyroToTiltRatio, kMaxGyroGravityMisfit,
             kMinReversedSignGain);
  fmt::print("{:<10} {:>22} {:>22} {:>22} {:>22} {:>22}\n", "trial", "cluster fit mm", "median |acc| m/s^2",
             "gyroscope / tilt", "gravity miss / tilt", "reversed miss / tilt");
  for (std::size_t i = 0; i < s.trials.size(); ++i) {
    const TrialInventory& inv = loaded.inventory[i];
    fmt::print("{:<10} {:>22} {:>22} {:>22} {:>22} {:>22}\n", s.trials[i].info.id, pair(inv.cluster_fit_mm, "{:.2f}"),
               pair(inv.acc_median_m_s2, "{:.2f}"), pair(inv.gyro_tilt_ratio, "{:.2f}"),
               pair(inv.gyro_gravity_misfit, "{:.2f}"), pair(inv.gyro_gravity_misfit_reversed, "{:.2f}"));
  }
  if (w.placement == WindowPlacement::active)
    fmt::print("{} active windows found in {} trials{}\n", total_windows, s.trials.size(),
               total_windows == 0 ? " (run needs at least one: lower windows.min_rate_rad_s or the length)" : "");
  if (long_gaps)
    fmt::print("! a gap longer than tracking.max_gap_samples ({}) is not interpolated: its frames use the remaining "
               "markers, or are invalid with fewer than 3\n",
               max_gap);
  fmt::print("\nfactor levels (trials)\n");
  fmt::print("  plane       {}\n", level_counts(s.trials, &plane_of));
  fmt::print("  excitation  {}\n", level_counts(s.trials, &excitation_of));
  fmt::print("  rom_deg     {}\n", level_counts(s.trials, &rom_of));
}

int check(const CheckOptions& o, const GlobalOptions& global) {
  const std::string ext = std::filesystem::path(o.study).extension().string();
  if (ext != ".yaml" && ext != ".yml") return check_file(o);
  const LoadedStudy loaded = read_study(o.study);
  if (global.quiet) return kSuccess;
  print_inventory(loaded);
  std::fflush(stdout);
  return kSuccess;
}

const CommandRegistration check_registration{
    "check", "Validate a study folder and print its inventory (trials, samples, gaps, factor levels); writes nothing",
    [](CLI::App& sub, const GlobalOptions& global) {
      auto o = std::make_shared<CheckOptions>();
      sub.add_option("study", o->study, "study.yaml of the study folder, or one recording (C3D, TRC, Xsens, APDM, STO)")
          ->required();
      sub.add_option("--format", o->format, "format of a recording: c3d | trc | xsens | apdm | sto (default: detected)");
      sub.add_option("--sensor", o->sensor, "sensor of a multi-sensor recording (APDM label or id, STO column)");
      return [o, &global] { return check(*o, global); };
    }};

}  // namespace
}  // namespace imualign::cli
