#include "imualign/io/tables/results_writer.h"

#include <fmt/format.h>

#include <Eigen/Core>
#include <cmath>
#include <iterator>
#include <sstream>

#include "imualign/io/tables/csv.h"

namespace imualign {

const char* const kWindowsCsvHeader =
    "trial,plane,excitation,rom_deg,window,start,model,axis,x,y,z,err_deg,err_transverse_deg,err_frontal_deg,"
    "err_sagittal_deg,sensor_x,sensor_y,sensor_z,cost,iterations,converged,identifiable,samples_used,"
    "invalid_frames,termination,axis_sd_deg,residual_ratio,second_minimum_ratio,second_minimum_angle_deg,trust,"
    "joint_femur_x,joint_femur_y,joint_femur_z,joint_tibia_x,joint_tibia_y,joint_tibia_z,consensus_angle_deg";
const char* const kAlignmentCsvHeader =
    "trial,bone,qw,qx,qy,qz,bias_x,bias_y,bias_z,rms_rad_s,angle_to_pooled_deg,samples_used,converged,identifiable,"
    "sync,sync_offset_s,sync_peak";
const char* const kAnglesCsvHeader =
    "trial,sample,time_s,flexion_deg,rotation_deg,adduction_deg,optical_flexion_deg,optical_rotation_deg,"
    "optical_adduction_deg";

namespace {

// 10 significant digits: far below any error of interest, stable across platforms for the same double.
std::string num(double v) {
  if (!std::isfinite(v)) return "";
  return fmt::format("{:.10g}", v);
}
std::string opt(const std::optional<double>& v) { return v ? num(*v) : std::string(); }
// Three cells x,y,z of an optional vector (empty cells when absent).
std::string opt3(const std::optional<Eigen::Vector3d>& v) {
  return v ? fmt::format("{},{},{}", num(v->x()), num(v->y()), num(v->z())) : std::string(",,");
}

}  // namespace

std::string windows_csv_row(const WindowRecord& r) {
  const Eigen::Vector3d& a = r.error.axis_in_anat;
  return fmt::format(
      "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}", csv_field(r.trial.id),
      to_string(r.trial.plane), to_string(r.trial.excitation), num(r.trial.rom_deg), r.window, r.start,
      to_string(r.model), to_string(r.axis), num(a.x()), num(a.y()), num(a.z()), num(r.error.err_deg),
      opt(r.error.transverse_deg), opt(r.error.frontal_deg), opt(r.error.sagittal_deg), num(r.axis_in_sensor.x()),
      num(r.axis_in_sensor.y()), num(r.axis_in_sensor.z()), num(r.cost), r.iterations, r.converged ? 1 : 0,
      r.identifiable ? 1 : 0, r.samples_used, r.invalid_frames, csv_field(r.termination), num(r.axis_sd_deg),
      num(r.residual_ratio), num(r.second_minimum_ratio), num(r.second_minimum_angle_deg), to_string(r.trust)) +
         "," + opt3(r.joint_femur_in_sensor) + "," + opt3(r.joint_tibia_in_sensor) + "," + num(r.consensus_angle_deg);
}

std::string windows_csv(const PipelineResult& result) {
  std::string out = std::string(kWindowsCsvHeader) + "\n";
  for (const WindowRecord& r : result.windows) {
    out += windows_csv_row(r);
    out += '\n';
  }
  return out;
}

std::string alignment_csv(const PipelineResult& result, const std::vector<TrialSyncRecord>& sync) {
  std::string out = std::string(kAlignmentCsvHeader) + "\n";
  for (const AlignmentRecord& a : result.alignments) {
    Eigen::Quaterniond q = a.ct_from_sensor.normalized();
    if (q.w() < 0) q.coeffs() = -q.coeffs();  // one sign for q ~ -q, so tables compare by eye
    std::string sync_columns = ",,";
    for (const TrialSyncRecord& s : sync)
      if (s.trial == a.label)
        sync_columns = fmt::format("{},{},{}", csv_field(s.mode), num(s.offset_s), num(s.peak_correlation));
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", csv_field(a.label), to_string(a.bone),
                       num(q.w()), num(q.x()), num(q.y()), num(q.z()), num(a.bias_in_sensor.x()),
                       num(a.bias_in_sensor.y()), num(a.bias_in_sensor.z()), num(a.residual_rms_rad_s),
                       num(a.angle_to_pooled_deg), a.samples_used, a.converged ? 1 : 0, a.identifiable ? 1 : 0,
                       sync_columns);
  }
  return out;
}

const char* const kConsensusCsvHeader =
    "trial,model,axis,sensor_x,sensor_y,sensor_z,windows_used,windows_ok,trusted,spread_median_deg,spread_p90_deg,"
    "agreement_with_hinge_norm_deg";

std::string consensus_csv(const PipelineResult& result) {
  std::string out = std::string(kConsensusCsvHeader) + "\n";
  for (const ConsensusRecord& c : result.consensus)
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{}\n", csv_field(c.trial), to_string(c.model),
                       to_string(c.axis), num(c.axis_in_sensor.x()), num(c.axis_in_sensor.y()),
                       num(c.axis_in_sensor.z()), c.windows_used, c.windows_ok, c.trusted ? 1 : 0,
                       num(c.spread_median_deg), num(c.spread_p90_deg), num(c.agreement_deg));
  return out;
}

namespace {

// num() appended in place: the same characters without a std::string per number (angles.csv has ~10^6 numbers in
// a large study).
void append_num(std::string& out, double v) {
  if (std::isfinite(v)) fmt::format_to(std::back_inserter(out), "{:.10g}", v);
}

}  // namespace

void write_angles_csv(std::ostream& out, const PipelineResult& result) {
  out << kAnglesCsvHeader << '\n';
  std::string rows;  // one trial at a time: the table is never held whole
  for (const TrialKneeAngles& t : result.knee_angles) {
    const std::string trial = csv_field(t.trial);
    rows.clear();
    for (std::size_t k = 0; k < t.time_s.size(); ++k) {
      // rotation_deg and adduction_deg of the IMU-only path stay empty: the hinge model has neither.
      fmt::format_to(std::back_inserter(rows), "{},{},", trial, k);
      append_num(rows, t.time_s[k]);
      rows += ',';
      append_num(rows, t.imu_flexion_deg[k]);
      rows += ",,,";
      append_num(rows, t.optical.flexion_deg[k]);
      rows += ',';
      append_num(rows, t.optical.internal_rotation_deg[k]);
      rows += ',';
      append_num(rows, t.optical.adduction_deg[k]);
      rows += '\n';
    }
    out.write(rows.data(), static_cast<std::streamsize>(rows.size()));
  }
}

std::string angles_csv(const PipelineResult& result) {
  std::ostringstream out;
  write_angles_csv(out, result);
  return std::move(out).str();
}

namespace {

// NaN is not JSON: an undefined metric is null.
nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

nlohmann::json comparison_json(const AngleComparison& c) {
  return {{"samples", c.samples},
          {"offset_deg", json_number(c.offset_deg)},
          {"rmse_deg", json_number(c.rmse_deg)},
          {"correlation", json_number(c.correlation)}};
}

}  // namespace

nlohmann::json run_json(const PipelineResult& result, const nlohmann::json& configuration) {
  nlohmann::json j;
  j["configuration"] = configuration;
  // false: a marker-free study, without anatomical truth (no errors, no statistics on them).
  j["truth"] = result.truth;
  if (!result.truth) {
    nlohmann::json imu_only = nlohmann::json::array();
    const auto finite_or_null = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
    for (const TrialImuOnly& t : result.imu_only)
      imu_only.push_back({{"trial", t.trial},
                          {"tibia_sign", t.tibia_sign},
                          {"tibia_sign_ambiguous", t.sign_ambiguous},
                          {"tibia_sign_rule", t.sign_rule},
                          {"sign_residual_plus_rad_s", finite_or_null(t.sign_residual_plus_rad_s)},
                          {"sign_residual_minus_rad_s", finite_or_null(t.sign_residual_minus_rad_s)},
                          {"flexion_sign", t.flexion_sign},
                          {"flexion_min_deg", finite_or_null(t.flexion_min_deg)},
                          {"flexion_max_deg", finite_or_null(t.flexion_max_deg)},
                          {"windows_without_motion", t.windows_without_motion},
                          {"gyro_noise_rad_s", t.gyro_noise_rad_s},
                          {"gyro_noise_source", t.gyro_noise_source}});
    j["imu_only"] = imu_only;
  }
  j["versions"] = {{"imualign", "0.1.0"},
                   {"eigen", fmt::format("{}.{}.{}", EIGEN_WORLD_VERSION, EIGEN_MAJOR_VERSION, EIGEN_MINOR_VERSION)},
                   {"fmt", FMT_VERSION},
                   {"nlohmann_json", fmt::format("{}.{}.{}", NLOHMANN_JSON_VERSION_MAJOR, NLOHMANN_JSON_VERSION_MINOR,
                                                 NLOHMANN_JSON_VERSION_PATCH)},
                   {"compiler", __VERSION__}};
  nlohmann::json timing = nlohmann::json::array();
  for (const auto& t : result.timings) timing.push_back({{"stage", t.stage}, {"seconds", t.seconds}});
  j["timing"] = timing;
  nlohmann::json tracking = nlohmann::json::array();
  for (const auto& t : result.tracking)
    tracking.push_back({{"trial", t.trial},
                        {"samples", t.samples},
                        {"invalid_frames_femur", t.invalid_femur},
                        {"invalid_frames_tibia", t.invalid_tibia},
                        {"median_fit_rms_femur_mm", t.fit_rms_femur_mm},
                        {"median_fit_rms_tibia_mm", t.fit_rms_tibia_mm},
                        {"interpolated_marker_samples", t.interpolated_samples},
                        {"outlier_marker_samples", t.outlier_marker_samples},
                        {"rejected_fit_frames_femur", t.rejected_frames_femur},
                        {"rejected_fit_frames_tibia", t.rejected_frames_tibia},
                        {"imu_to_cluster_turn_ratio_femur", json_number(t.turn_ratio_femur)},
                        {"imu_to_cluster_turn_ratio_tibia", json_number(t.turn_ratio_tibia)},
                        {"gyro_noise_femur_rad_s", t.gyro_noise_femur_rad_s},
                        {"gyro_noise_tibia_rad_s", t.gyro_noise_tibia_rad_s},
                        {"gyro_noise_source_femur", t.gyro_noise_source_femur},
                        {"gyro_noise_source_tibia", t.gyro_noise_source_tibia},
                        {"gravity_angle_femur_to_tibia_deg", json_number(t.gravity_angle_femur_to_tibia_deg)},
                        {"clock_offset_in_data_s", json_number(t.clock_offset_in_data_s)},
                        {"clock_offset_peak_correlation", json_number(t.clock_offset_peak_correlation)}});
  j["tracking"] = tracking;
  nlohmann::json flagged = nlohmann::json::array();
  for (const auto& f : result.flagged)
    flagged.push_back({{"trial", f.trial}, {"window", f.window}, {"model", f.model}, {"axis", f.axis},
                       {"reason", f.reason}});
  j["flagged"] = flagged;
  j["windows"] = result.windows.size();
  // Rows without an axis (empty axis and error fields), left out of the statistics and descriptives.
  int no_motion = 0, not_fitted = 0;
  for (const WindowRecord& r : result.windows) {
    no_motion += r.trust == Trust::no_motion ? 1 : 0;
    not_fitted += r.trust == Trust::not_fitted ? 1 : 0;
  }
  j["rows_without_axis"] = {{"no_motion", no_motion}, {"not_fitted", not_fitted}};
  if (!result.knee_angles.empty()) {
    nlohmann::json angles = nlohmann::json::array();
    for (const TrialKneeAngles& t : result.knee_angles) {
      nlohmann::json row = {{"trial", t.trial},
                            {"samples", t.time_s.size()},
                            {"imu_flexion_sign", t.imu_flexion_sign},
                            {"imu_tibia_sign_ambiguous", t.imu_tibia_sign_ambiguous},
                            {"imu_windows_used", t.imu_windows_used},
                            {"sign_agrees", t.sign_agrees},
                            {"as_produced", comparison_json(t.as_produced)},
                            {"sign_corrected", comparison_json(t.sign_corrected)}};
      row["sign_corrected"]["sign"] = t.sign_corrected_sign;
      if (!t.imu_note.empty()) row["note"] = t.imu_note;
      angles.push_back(std::move(row));
    }
    j["knee_angles"] = angles;
  }
  return j;
}

}  // namespace imualign
