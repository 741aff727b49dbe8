// `imualign estimate FEMUR_IMU TIBIA_IMU -o OUT [--sensor-femur NAME] [--sensor-tibia NAME] [--window-length N]
// [--windows active|consecutive] [--lowpass-hz F] ...`: the IMU-only path (pipeline/imu_only.h) on one pair of IMU
// files of any supported format, without markers or truth. Prints the consensus axes of each model, their agreement
// with Eq. (2)'s and an angle summary; writes OUT/windows.csv (one row per model and window), OUT/angles.csv (one
// row per input sample) and OUT/estimate.json, all at once or not at all.
#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <memory>
#include <tuple>

#include "commands/command.h"
#include "imualign/core/error.h"
#include "imualign/formats/imu_pairing.h"
#include "imualign/formats/registry.h"
#include "imualign/io/study/plausibility.h"
#include "imualign/io/tables/atomic_output.h"
#include "imualign/io/tables/csv.h"
#include "imualign/pipeline/imu_only.h"

namespace imualign::cli {
namespace {

// NaN is not JSON: an unknown number is null.
nlohmann::json finite_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

namespace fs = std::filesystem;

struct EstimateOptions {
  std::string femur, tibia, out;
  std::string sensor_femur, sensor_tibia;
  int window_length = 500;
  std::string windows = "active";
  double active_min_rate_rad_s = ActiveWindowOptions{}.min_rate_rad_s;
  double active_min_fraction = ActiveWindowOptions{}.min_active_fraction;
  int active_min_gap = 0;
  int heading_passes = 1;
  double lowpass_hz = 0.0;
  double rate_hz = 0.0;
  int flexion_sign = 0;
  int tibia_sign = 0;
  std::string implausible = "error";  ///< PlausibilityLimits::on_implausible for both files
};

std::string num(double v) { return std::isfinite(v) ? fmt::format("{:.10g}", v) : std::string(); }

/// A study IMU CSV (time_s,gyr_x..z,acc_x..z in rad/s and m/s^2, docs/study-format.md) as an ImuTable; its rate
/// is that of its time column.
ImuTable read_study_imu_csv(const std::string& path) {
  const std::vector<std::string> expected = {"time_s", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z"};
  const CsvTable table = read_csv(
      path,
      [&](const std::vector<std::string>& header) {
        if (header != expected)
          throw InputError(path, 1, "wrong IMU header: expected 'time_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z' (rad/s, "
                                    "m/s^2)");
        std::vector<CsvColumn> kinds(header.size(), CsvColumn::number_or_gap);
        kinds[0] = CsvColumn::number;
        return kinds;
      },
      path);
  ImuTable t;
  t.source = path;
  t.format = "csv";
  const auto n = static_cast<Eigen::Index>(table.rows);
  t.time_s.resize(n);
  t.gyr_rad_s.resize(n, 3);
  t.acc_m_s2.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const auto r = static_cast<std::size_t>(i);
    t.time_s[i] = table.at(r, 0);
    for (int k = 0; k < 3; ++k) {
      t.gyr_rad_s(i, k) = table.at(r, static_cast<std::size_t>(1 + k));
      t.acc_m_s2(i, k) = table.at(r, static_cast<std::size_t>(4 + k));
    }
  }
  if (n >= 2) {
    const double span = t.time_s[n - 1] - t.time_s[0];
    if (!(span > 0.0)) throw InputError(path, 3, "time_s does not increase");
    t.rate_hz = static_cast<double>(n - 1) / span;
    t.rate_source = "time column";
  }
  return t;
}

ImuTable read_imu(const std::string& path, const std::string& sensor, double rate_hz) {
  ImuTable t = detect_format(path, path) == "csv" ? read_study_imu_csv(path)
                                                 : read_imu_recording(RecordingRequest{path, path, "", sensor, rate_hz});
  if (t.gyr_rad_s.rows() == 0) throw InputError(path, 0, "the file has no gyroscope channels, which the models need");
  if (t.acc_m_s2.rows() == 0)
    throw InputError(path, 0, "the file has no accelerometer channels, which the orientation filter needs");
  if (!(t.rate_hz > 0.0))
    throw InputError(path, 0, "the file gives no sample rate; pass --rate-hz");
  return t;
}

std::string windows_csv(const ImuOnlyResult& r) {
  std::string s = "model,window,start,moving,identifiable,femur_x,femur_y,femur_z,tibia_x,tibia_y,tibia_z,"
                  "angle_to_consensus_femur_deg,angle_to_consensus_tibia_deg,relative_rate_rad_s,"
                  "axis_sd_deg,residual_ratio,trust,tibia_axis_sd_deg,tibia_trust,used_femur,used_tibia,"
                  "termination\n";
  for (const ImuOnlyModel& m : r.models)
    for (const ImuOnlyWindow& w : m.windows) {
      s += fmt::format("{},{},{},{},{}", to_string(m.model), w.window, w.start, w.moving ? 1 : 0,
                       w.identifiable ? 1 : 0);
      for (const Eigen::Vector3d* a : {&w.axis_femur_in_sensor, &w.axis_tibia_in_sensor})
        for (int k = 0; k < 3; ++k) s += "," + num((*a)(k));
      s += fmt::format(",{},{},{},{},{},{},{},{},{},{},{}\n", num(w.angle_to_consensus_femur_deg),
                       num(w.angle_to_consensus_tibia_deg), num(w.relative_rate_rad_s),
                       num(w.femur_trust.axis_sd_deg), num(w.femur_trust.residual_ratio),
                       to_string(w.femur_trust.trust), num(w.tibia_trust.axis_sd_deg),
                       to_string(w.tibia_trust.trust), w.used_femur ? 1 : 0, w.used_tibia ? 1 : 0,
                       csv_field(w.termination));
    }
  return s;
}

std::string angles_csv(const ImuOnlyResult& r, const Eigen::VectorXd& time_s) {
  // flexion_fusion_deg: the gyroscope-accelerometer cross-check (orientation/hinge_angle_fusion.h), empty cells
  // where it was not computed.
  std::string s = "sample,time_s,flexion_deg,flexion_fusion_deg\n";
  const auto fused = [&](std::size_t i) { return i < r.flexion_fusion_deg.size() ? num(r.flexion_fusion_deg[i]) : ""; };
  for (std::size_t i = 0; i < r.flexion_deg.size(); ++i)
    s += fmt::format("{},{},{},{}\n", i, num(time_s[static_cast<Eigen::Index>(i)]), num(r.flexion_deg[i]), fused(i));
  return s;
}

nlohmann::json axis_json(const AxisConsensusResult& c, bool trusted, int windows_ok) {
  if (!c.found) return nullptr;
  return {{"axis_in_sensor", {c.axis.x(), c.axis.y(), c.axis.z()}},
          {"median_angle_to_consensus_deg", c.median_angle_deg},
          {"p90_angle_to_consensus_deg", c.p90_angle_deg},
          {"windows_used", c.windows_used},
          {"windows_ok", windows_ok},
          // false: no window's verdict was ok, and the consensus is of the identifiable windows
          {"trusted", trusted}};
}

nlohmann::json model_json(const ImuOnlyModel& m) {
  nlohmann::json j = {{"model", to_string(m.model)},
                      {"windows", m.windows.size()},
                      {"femur", axis_json(m.femur, m.femur_trusted, m.windows_ok_femur)},
                      {"tibia", axis_json(m.tibia, m.tibia_trusted, m.windows_ok_tibia)}};
  if (m.model != ModelKind::hinge_norm) {
    const auto or_null = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
    j["agreement_with_hinge_norm_deg"] = {{"femur", or_null(m.agreement_femur_deg)},
                                          {"tibia", or_null(m.agreement_tibia_deg)}};
  }
  return j;
}

int estimate(const EstimateOptions& o, const GlobalOptions& global) {
  // The output is checked before any work: a file, or a folder that `estimate` did not write, is refused.
  const fs::path out = o.out;
  std::error_code ec;
  if (fs::exists(out, ec)) {
    if (!fs::is_directory(out, ec)) throw InputError(o.out, 0, "the output exists and is not a folder");
    if (!fs::is_empty(out, ec) && !fs::exists(out / "estimate.json", ec))
      throw InputError(o.out, 0, "the output is a folder that imualign estimate did not write (no estimate.json): "
                                 "refusing to replace it");
  }
  ImuTable femur = read_imu(o.femur, o.sensor_femur, o.rate_hz);
  ImuTable tibia = read_imu(o.tibia, o.sensor_tibia, o.rate_hz);
  // The study's default physical limits (docs/reliability.md): a value no motion IMU records is an error, or with
  // --implausible gap a counted gap.
  PlausibilityLimits limits;
  limits.on_implausible = o.implausible == "gap" ? OnImplausible::gap : OnImplausible::error;
  // A study CSV has one sample per line after its header, so an error names the line; the foreign readers'
  // tables keep no line per sample, and their errors name the sample.
  const auto line_of = [](const ImuTable& imu) -> std::function<long(Eigen::Index)> {
    if (imu.format != "csv") return {};
    return [](Eigen::Index i) { return CsvTable::line_of_row(static_cast<std::size_t>(i)); };
  };
  const long implausible_femur = apply_imu_limits(femur, limits, line_of(femur));
  const long implausible_tibia = apply_imu_limits(tibia, limits, line_of(tibia));
  for (const ImuTable* imu : {&femur, &tibia}) {
    if (const std::string problem = gravity_problem(imu->acc_m_s2); !problem.empty())
      throw InputError(imu->source, 0, problem);
    if (const std::string problem = gyro_gravity_problem(imu->gyr_rad_s, imu->acc_m_s2, imu->rate_hz);
        !problem.empty())
      throw InputError(imu->source, 0, problem);
  }
  if (std::abs(femur.rate_hz - tibia.rate_hz) > 1e-6 * femur.rate_hz)
    throw InputError(o.tibia, 0,
                     fmt::format("rate {} Hz differs from the femur file's {} Hz; the two IMUs must be sampled "
                                 "together",
                                 tibia.rate_hz, femur.rate_hz));
  // The same instants of both files: by their shared sample counter where both have one (an Xsens export per
  // sensor of one recording), else sample i of one is sample i of the other; cut to the common span.
  const ImuPairing pairing = pair_imu_recordings(femur, tibia);
  if (pairing.samples == 0)
    throw InputError(o.tibia, 0, fmt::format("no sample in common with {}: {}", o.femur, describe(pairing, femur)));
  const Eigen::Index n = pairing.samples;
  ImuOnlyOptions options;
  options.window_length = o.window_length;
  options.windows = o.windows == "consecutive" ? ImuOnlyWindows::consecutive : ImuOnlyWindows::active;
  options.active.min_rate_rad_s = o.active_min_rate_rad_s;
  options.active.min_active_fraction = o.active_min_fraction;
  options.active.min_gap = o.active_min_gap;
  options.heading_passes = o.heading_passes;
  options.lowpass_hz = o.lowpass_hz;
  options.flexion_sign = o.flexion_sign;
  options.tibia_sign = o.tibia_sign;
  if (n < options.window_length)
    throw InputError(o.femur, 0,
                     fmt::format("{} common samples, fewer than one window of {}", n, options.window_length));
  try {
    options.validate(femur.rate_hz);
  } catch (const std::invalid_argument& e) {
    throw InputError("options", 0, e.what());
  }
  const Eigen::Index f0 = pairing.femur_first, t0 = pairing.tibia_first;
  ImuRecording f{femur.time_s.segment(f0, n), femur.gyr_rad_s.middleRows(f0, n), femur.acc_m_s2.middleRows(f0, n)};
  ImuRecording t{tibia.time_s.segment(t0, n), tibia.gyr_rad_s.middleRows(t0, n), tibia.acc_m_s2.middleRows(t0, n)};
  const ImuOnlyResult r = estimate_imu_only(f, t, femur.rate_hz, options);
  const ImuOnlyModel& eq2 = r.hinge_norm();

  nlohmann::json j = {{"format", "imualign-estimate/1"},
                      {"femur_file", o.femur},
                      {"tibia_file", o.tibia},
                      {"sample_rate_hz", femur.rate_hz},
                      {"samples", n},
                      {"trimmed_samples", std::max(femur.gyr_rad_s.rows(), tibia.gyr_rad_s.rows()) - n},
                      {"pairing",
                       {{"rule", pairing.rule},
                        {"femur_first_sample", pairing.femur_first},
                        {"tibia_first_sample", pairing.tibia_first},
                        {"first_counter", pairing.first_counter},
                        {"femur_dropped_samples", pairing.femur_dropped},
                        {"tibia_dropped_samples", pairing.tibia_dropped},
                        {"text", describe(pairing, femur)}}},
                      {"implausible",
                       {{"on_implausible", to_string(limits.on_implausible)},
                        {"gyroscope_rad_s", limits.gyroscope_rad_s},
                        {"accelerometer_m_s2", limits.accelerometer_m_s2},
                        {"femur_samples", implausible_femur},
                        {"tibia_samples", implausible_tibia}}},
                      {"femur_warnings", femur.warnings},
                      {"tibia_warnings", tibia.warnings},
                      {"window_length", options.window_length},
                      {"window_selection", to_string(options.windows)},
                      {"lowpass_hz", options.lowpass_hz},
                      {"heading_passes", r.heading_passes},
                      {"gyro_noise_rad_s", r.gyro_noise_rad_s},
                      {"gyro_noise_source", r.gyro_noise_source},
                      {"windows", eq2.windows.size()},
                      {"windows_without_motion", r.windows_without_motion},
                      {"windows_not_identifiable", r.windows_not_identifiable},
                      {"femur", axis_json(eq2.femur, eq2.femur_trusted, eq2.windows_ok_femur)},
                      {"tibia", axis_json(eq2.tibia, eq2.tibia_trusted, eq2.windows_ok_tibia)},
                      {"tibia_sign", r.consensus_sign},
                      {"tibia_sign_residuals_rad_s", {r.sign_residual_rad_s[0], r.sign_residual_rad_s[1]}},
                      {"tibia_sign_ambiguous", r.sign_ambiguous},
                      {"tibia_sign_rule", r.sign_rule},
                      {"tibia_sign_minor_excursion_deg",
                       {finite_or_null(r.sign_minor_excursion_deg[0]), finite_or_null(r.sign_minor_excursion_deg[1])}},
                      {"flexion_sign", r.flexion_sign},
                      {"model", "hinge_norm"}};
  // The gyroscope-accelerometer flexion against flexion_deg, after removing a constant.
  j["flexion_fusion"] = {{"computed", !r.flexion_fusion_deg.empty()},
                         {"note", r.fusion_note},
                         {"rmse_deg", finite_or_null(r.flexion_fusion_rmse_deg)},
                         {"correlation", finite_or_null(r.flexion_fusion_correlation)},
                         {"windows", r.fusion_windows},
                         {"acc_samples", r.fusion_acc_samples},
                         {"acc_weight", options.fusion.acc_weight},
                         {"min_projected_acc_m_s2", options.fusion.min_projected_acc_m_s2},
                         {"joint_femur_in_sensor_m",
                          {finite_or_null(r.fusion_joint_femur_in_sensor.x()),
                           finite_or_null(r.fusion_joint_femur_in_sensor.y()),
                           finite_or_null(r.fusion_joint_femur_in_sensor.z())}},
                         {"joint_tibia_in_sensor_m",
                          {finite_or_null(r.fusion_joint_tibia_in_sensor.x()),
                           finite_or_null(r.fusion_joint_tibia_in_sensor.y()),
                           finite_or_null(r.fusion_joint_tibia_in_sensor.z())}}};
  j["models"] = nlohmann::json::array();
  for (const ImuOnlyModel& m : r.models) j["models"].push_back(model_json(m));
  StagedFolder staged(out);
  AtomicOutputBatch batch(staged.path());
  batch.add("windows.csv", windows_csv(r));
  batch.add("angles.csv", angles_csv(r, f.time_s));
  batch.add("estimate.json", j.dump(2) + "\n");
  batch.commit();
  staged.commit();

  if (!global.quiet) {
    for (const ImuTable* file : {&femur, &tibia})
      for (const std::string& w : file->warnings) fmt::print("warning: {}: {}\n", file->source, w);
    if (implausible_femur + implausible_tibia > 0)
      fmt::print("{} femur and {} tibia samples outside the physical limits read as gaps\n", implausible_femur,
                 implausible_tibia);
    if (pairing.femur_dropped > 0 || pairing.tibia_dropped > 0 || pairing.femur_first > 0 || pairing.tibia_first > 0)
      fmt::print("{}\n", describe(pairing, femur));
    fmt::print("{} {} windows of {} samples: {} identifiable, {} without motion, {} not identifiable\n",
               eq2.windows.size(), to_string(options.windows), options.window_length,
               static_cast<int>(eq2.windows.size()) - r.windows_without_motion - r.windows_not_identifiable,
               r.windows_without_motion, r.windows_not_identifiable);
    if (eq2.windows.empty())
      fmt::print("  ! no window of {} samples has both bones moving for {:.0f} % of it: give a shorter "
                 "--window-length, a lower --active-min-rate or --active-fraction, or --windows consecutive\n",
                 options.window_length, 100.0 * options.active.min_active_fraction);
    for (const ImuOnlyModel& m : r.models) {
      fmt::print("{}:\n", to_string(m.model));
      const char* tibia_name = m.model == ModelKind::two_axes || m.model == ModelKind::two_axes_pca
                                   ? "tibia rotation"
                                   : "tibia";
      for (const auto& [name, c, trusted] : {std::tuple{"femur", &m.femur, m.femur_trusted},
                                             std::tuple{tibia_name, &m.tibia, m.tibia_trusted}}) {
        if (!c->found) {
          fmt::print("  {} axis: none (no identifiable window)\n", name);
          continue;
        }
        fmt::print("  {} axis in sensor ({:+.4f}, {:+.4f}, {:+.4f}) from {} windows{}; windows to consensus: median "
                   "{:.2f} deg, p90 {:.2f} deg\n",
                   name, c->axis.x(), c->axis.y(), c->axis.z(), c->windows_used,
                   trusted ? " with trust ok" : " (! no window ok: all identifiable ones, see windows.csv trust)",
                   c->median_angle_deg, c->p90_angle_deg);
      }
      if (std::isfinite(m.agreement_femur_deg))
        fmt::print("  agreement with hinge_norm: femur axis {:.2f} deg{}\n", m.agreement_femur_deg,
                   std::isfinite(m.agreement_tibia_deg) ? fmt::format(", tibia axis {:.2f} deg", m.agreement_tibia_deg)
                                                        : std::string());
    }
    if (r.sign_rule == "one-sided range")
      fmt::print("  tibia axis sign {:+d} from the knee's one-sided range (the off-axis residuals {:.3f} and {:.3f} "
                 "rad/s, less than a factor 2 apart, do not decide it; the other sign's flexion goes {:.0f} deg the "
                 "wrong way, this one's {:.0f} deg)\n",
                 r.consensus_sign, r.sign_residual_rad_s[0], r.sign_residual_rad_s[1],
                 r.sign_minor_excursion_deg[r.consensus_sign > 0 ? 1 : 0],
                 r.sign_minor_excursion_deg[r.consensus_sign > 0 ? 0 : 1]);
    if (r.sign_ambiguous)
      fmt::print("  ! the tibia axis's sign is not determined by these data ({}: off-axis residuals {:.3f} and {:.3f} "
                 "rad/s, the flexion's wrong-way excursions {:.0f} and {:.0f} deg): the relative heading and the "
                 "flexion angle may be those of the mirrored knee; give --tibia-sign\n",
                 r.sign_rule, r.sign_residual_rad_s[0], r.sign_residual_rad_s[1], r.sign_minor_excursion_deg[0],
                 r.sign_minor_excursion_deg[1]);
    std::vector<double> flex;
    for (double v : r.flexion_deg)
      if (std::isfinite(v)) flex.push_back(v);
    if (!flex.empty()) {
      std::sort(flex.begin(), flex.end());
      fmt::print("  flexion (relative to the first sample): 5th-95th percentile {:.1f} to {:.1f} deg over {} samples\n",
                 flex[flex.size() / 20], flex[flex.size() * 19 / 20], flex.size());
    }
    if (!r.flexion_fusion_deg.empty())
      fmt::print("  gyroscope-accelerometer flexion (cross-check): RMSE {:.2f} deg after removing a constant, "
                 "correlation {:.3f}\n",
                 r.flexion_fusion_rmse_deg, r.flexion_fusion_correlation);
    else
      fmt::print("  gyroscope-accelerometer flexion: {}\n", r.fusion_note);
    fmt::print("results in {}\n", o.out);
  }
  return kSuccess;
}

const CommandRegistration estimate_registration{
    "estimate",
    "IMU-only: knee axes (Eq. 2, then Eq. 3 and two-axes on the IMU relative orientation; trusted consensus) and "
    "flexion from two IMU files, without markers",
    [](CLI::App& sub, const GlobalOptions& global) {
      auto o = std::make_shared<EstimateOptions>();
      sub.add_option("femur", o->femur, "femur (thigh) IMU file, any supported IMU format")->required();
      sub.add_option("tibia", o->tibia, "tibia (shank) IMU file, sampled together with the femur's")->required();
      sub.add_option("-o,--out", o->out, "output folder (windows.csv, angles.csv, estimate.json)")->required();
      sub.add_option("--sensor-femur", o->sensor_femur, "sensor of a multi-sensor femur file");
      sub.add_option("--sensor-tibia", o->sensor_tibia, "sensor of a multi-sensor tibia file");
      sub.add_option("--window-length", o->window_length, "samples per window (default 500)")
          ->check(integer_from_to(10, 10000000));
      sub.add_option("--windows", o->windows,
                     "active (default): windows only where both bones move; consecutive: back to back from the "
                     "first sample")
          ->check(CLI::IsMember({"active", "consecutive"}));
      sub.add_option("--active-min-rate", o->active_min_rate_rad_s,
                     "active windows: a sample is active when both gyroscope rate norms reach this, rad/s "
                     "(default 0.3)")
          ->check(CLI::Range(0.0, 1e3));
      sub.add_option("--active-fraction", o->active_min_fraction,
                     "active windows: the fraction of a window's samples that must be active (default 0.8)")
          ->check(CLI::Range(0.0, 1.0));
      sub.add_option("--active-min-gap", o->active_min_gap,
                     "active windows: samples between one window's end and the next's start (default 0)")
          ->check(integer_from_to(0, 10000000));
      sub.add_option("--heading-passes", o->heading_passes,
                     "1 (default): the relative orientation from Eq. (2)'s axes; 2: again from Eq. (3)'s")
          ->check(CLI::IsMember({1, 2}));
      sub.add_option("--lowpass-hz", o->lowpass_hz,
                     "zero-phase low-pass of the gyroscopes for the models, Hz (default 0: off; 4 for skin-mounted "
                     "sensors, docs/imu-only.md)")
          ->check(CLI::Range(0.0, 1e6));
      sub.add_option("--tibia-sign", o->tibia_sign,
                     "+1 or -1: the tibia axis's sign against the femur's; 0 (default): chosen by the data")
          ->check(CLI::IsMember({-1, 0, 1}));
      sub.add_option("--flexion-sign", o->flexion_sign,
                     "+1 or -1: the sign of the angle about the femur axis that is flexion; 0 (default): the angle's "
                     "longer tail is flexion, as in gait")
          ->check(CLI::IsMember({-1, 0, 1}));
      sub.add_option("--rate-hz", o->rate_hz, "sample rate of files that give none (an Xsens export without Update Rate)")
          ->check(CLI::Range(0.0, 1e6));
      sub.add_option("--implausible", o->implausible,
                     "error (default) or gap: a gyroscope or accelerometer value beyond the physical limits "
                     "(4000 deg/s, 32 g; docs/reliability.md) stops the run, or is read as a gap")
          ->check(CLI::IsMember({"error", "gap"}));
      return [o, &global] { return estimate(*o, global); };
    }};

}  // namespace
}  // namespace imualign::cli
