#include "imualign/io/study/study_writer.h"

#include <fmt/format.h>
#include <unistd.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <iterator>
#include <utility>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/geometry/rotation.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;
using Buffer = fmt::memory_buffer;

constexpr double kMmPerM = 1000.0;

// Data numbers: 7 significant digits (about 1 um on lab coordinates in mm, 1e-7 relative on rates).
void put(Buffer& b, double v) {
  if (std::isnan(v)) return;  // a gap: empty field
  fmt::format_to(std::back_inserter(b), "{:.7g}", v);
}
std::string text7(double v) {
  return fmt::format("{:.7g}", v);
}
// Truth numbers: 9 significant digits, so truth axes survive the text to ~1e-7 deg.
std::string tnum(double v) {
  return fmt::format("{:.9g}", v);
}
std::string tvec(const Eigen::Vector3d& v) {
  return fmt::format("[{}, {}, {}]", tnum(v.x()), tnum(v.y()), tnum(v.z()));
}
std::string tquat(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();  // one of q, -q: the one with w >= 0
  return fmt::format("[{}, {}, {}, {}]", tnum(q.w()), tnum(q.x()), tnum(q.y()), tnum(q.z()));
}
std::string trange(const UniformRange& r) {
  return fmt::format("[{}, {}]", tnum(r.min), tnum(r.max));
}

std::string mm_point(const Eigen::Vector3d& p_m) {
  return fmt::format("[{}, {}, {}]", text7(kMmPerM * p_m.x()), text7(kMmPerM * p_m.y()), text7(kMmPerM * p_m.z()));
}

std::string points_map(const std::vector<NamedPoint>& points) {
  std::string out = "{";
  for (std::size_t i = 0; i < points.size(); ++i)
    out += fmt::format("{}{}: {}", i ? ", " : "", points[i].name, mm_point(points[i].position_in_ct));
  return out + "}";
}

std::string trial_folder(const Trial& t) {
  return "trials/" + t.info.id;
}

void write_file(const fs::path& path, const std::string& content) {
  std::error_code ec;
  fs::create_directories(path.parent_path(), ec);
  if (ec) throw RuntimeFailure(fmt::format("{}: cannot create folder: {}", path.parent_path().string(), ec.message()));
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) throw RuntimeFailure(fmt::format("{}: cannot open for writing", path.string()));
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  out.flush();
  if (!out) throw RuntimeFailure(fmt::format("{}: write failed", path.string()));
}

bool is_empty_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec) && fs::directory_iterator(p, ec) == fs::directory_iterator();
}

}  // namespace

void write_folder_atomically(const fs::path& folder, const std::function<void(const fs::path&)>& fill,
                             bool replace_existing, const std::string& identifying_file) {
  const fs::path target = fs::absolute(folder).lexically_normal();
  const fs::path parent = target.parent_path();
  const std::string name = target.filename().string();
  std::error_code ec;
  const bool exists = fs::exists(target, ec);
  if (exists && !is_empty_dir(target)) {
    if (!replace_existing)
      throw InputError(fmt::format("{}: exists and is not empty (use --force to replace it)", folder.string()));
    if (!fs::exists(target / identifying_file))
      throw InputError(
          fmt::format("{}: exists and holds no {}; refusing to replace it", folder.string(), identifying_file));
  }
  fs::create_directories(parent, ec);
  if (ec) throw RuntimeFailure(fmt::format("{}: cannot create folder: {}", parent.string(), ec.message()));

  const fs::path staging = parent / fmt::format(".{}.partial-{}", name, ::getpid());
  fs::remove_all(staging, ec);
  try {
    fs::create_directories(staging);
    fill(staging);
  } catch (...) {
    fs::remove_all(staging, ec);
    throw;
  }
  fs::path old;
  if (exists) {
    old = parent / fmt::format(".{}.old-{}", name, ::getpid());
    fs::remove_all(old, ec);
    fs::rename(target, old, ec);
    if (ec) {
      fs::remove_all(staging, ec);
      throw RuntimeFailure(fmt::format("{}: cannot move the old folder aside: {}", folder.string(), ec.message()));
    }
  }
  fs::rename(staging, target, ec);
  if (ec) {
    const std::string what = ec.message();
    if (!old.empty()) fs::rename(old, target, ec);
    fs::remove_all(staging, ec);
    throw RuntimeFailure(fmt::format("{}: cannot rename into place: {}", folder.string(), what));
  }
  if (!old.empty()) fs::remove_all(old, ec);
}

void write_files_atomically(const fs::path& folder, const std::vector<std::pair<std::string, std::string>>& files,
                            bool replace_existing) {
  write_folder_atomically(
      folder,
      [&](const fs::path& staging) {
        for (const auto& [relative, content] : files) write_file(staging / relative, content);
      },
      replace_existing, "study.yaml");
}

namespace {

void write_folder(const fs::path& folder, const std::vector<std::pair<std::string, std::string>>& files,
                  bool replace_existing) {
  write_files_atomically(folder, files, replace_existing);
}

std::vector<std::pair<std::string, std::string>> study_files(const Study& study, const StudyWriteOptions& options) {
  std::vector<std::pair<std::string, std::string>> files;
  files.emplace_back("study.yaml", study_yaml_text(study, options.comments));
  files.emplace_back("specimen.yaml", specimen_yaml_text(study.specimen));
  for (const Trial& t : study.trials) {
    files.emplace_back(trial_folder(t) + "/imu_femur.csv", imu_csv_text(t.imu_femur));
    files.emplace_back(trial_folder(t) + "/imu_tibia.csv", imu_csv_text(t.imu_tibia));
    files.emplace_back(trial_folder(t) + "/markers.csv", markers_csv_text(t.markers));
  }
  return files;
}

std::string plane_key_first(Bone b) {
  return b == Bone::femur ? "transverse_deg" : "sagittal_deg";
}

std::string bone_truth_text(const PhantomBoneTruth& t) {
  const std::string axis = t.bone == Bone::femur ? "flexion_axis" : "rotation_axis";
  std::string s = fmt::format("{}:\n", to_string(t.bone));
  s += fmt::format("  length_m: {}\n", tnum(t.length_m));
  s += fmt::format("  {}_in_anat: {}   # against the landmarks as written in specimen.yaml\n", axis,
                   tvec(t.axis_in_anat_written));
  s += fmt::format("  {}_in_anat_noise_free: {}\n", axis, tvec(t.axis_in_anat_noise_free));
  s += fmt::format("  {}_in_sensor: {}\n", axis, tvec(t.axis_in_sensor));
  s += fmt::format("  plane_errors: {{{}: {}, frontal_deg: {}}}   # of a perfect estimate, written landmarks\n",
                   plane_key_first(t.bone), tnum(t.plane_errors_written.first_deg),
                   tnum(t.plane_errors_written.second_deg));
  s += fmt::format("  plane_errors_noise_free: {{{}: {}, frontal_deg: {}}}\n", plane_key_first(t.bone),
                   tnum(t.plane_errors_noise_free.first_deg), tnum(t.plane_errors_noise_free.second_deg));
  s += fmt::format("  ct_from_sensor: {}   # [w, x, y, z]\n", tquat(t.ct_from_sensor));
  s += fmt::format("  sensor_position_in_ct_m: {}\n", tvec(t.sensor_position_in_ct));
  s += fmt::format("  anat_from_sensor: {}   # written landmarks\n", tquat(t.anat_from_sensor_written));
  s += fmt::format("  anat_from_sensor_noise_free: {}\n", tquat(t.anat_from_sensor_noise_free));
  s += fmt::format("  anat_from_ct: {{rotation: {}, translation_m: {}}}\n",
                   tquat(Eigen::Quaterniond(t.anat_from_ct_written.linear())),
                   tvec(t.anat_from_ct_written.translation()));
  s += fmt::format("  anat_from_ct_noise_free: {{rotation: {}, translation_m: {}}}\n",
                   tquat(Eigen::Quaterniond(t.anat_from_ct_noise_free.linear())),
                   tvec(t.anat_from_ct_noise_free.translation()));
  auto points = [](const std::vector<NamedPoint>& pts) {
    std::string out = "{";
    for (std::size_t i = 0; i < pts.size(); ++i)
      out += fmt::format("{}{}: {}", i ? ", " : "", pts[i].name, tvec(pts[i].position_in_ct));
    return out + "}";
  };
  s += fmt::format("  landmarks_noise_free_m: {}\n", points(t.landmarks_noise_free));
  s += fmt::format("  cluster_noise_free_m: {}\n", points(t.cluster_noise_free));
  return s;
}

std::string config_text(const PhantomConfig& c) {
  std::string s = "config:\n";
  s += fmt::format("  preset: {}\n  study_name: {}\n  side: {}\n", c.preset, c.study_name, to_string(c.side));
  s += fmt::format("  sample_rate_hz: {}\n  trial_duration_s: {}\n", tnum(c.sample_rate_hz), tnum(c.trial_duration_s));
  std::string roms;
  for (std::size_t i = 0; i < c.rom_deg.size(); ++i) roms += (i ? ", " : "") + tnum(c.rom_deg[i]);
  s += fmt::format("  rom_deg: [{}]\n", roms);
  s += fmt::format("  windows: {{length: {}, count: {}, offset: {}}}\n", c.windows.length, c.windows.count,
                   c.windows.offset);
  const PhantomGeometry& g = c.geometry;
  s += "  geometry:\n";
  s += fmt::format("    femur_length_m: {}\n    tibia_length_m: {}\n", trange(g.femur_length_m),
                   trange(g.tibia_length_m));
  s += fmt::format("    femur_condyle_width_m: {}\n    tibia_condyle_width_m: {}\n", trange(g.femur_condyle_width_m),
                   trange(g.tibia_condyle_width_m));
  s += fmt::format("    condyle_line_tilt_max_deg: {}\n    joint_gap_m: {}\n    ct_flexion_deg: {}\n",
                   tnum(g.condyle_line_tilt_max_deg), trange(g.joint_gap_m), trange(g.ct_flexion_deg));
  s += fmt::format("    femur_pin_height_m: {}\n    tibia_pin_height_m: {}\n", trange(g.femur_pin_height_m),
                   trange(g.tibia_pin_height_m));
  s += fmt::format("    cluster_distance_m: {}\n    imu_distance_m: {}\n", trange(g.cluster_distance_m),
                   trange(g.imu_distance_m));
  s += fmt::format("    cluster_size_m: {}\n    marker_jitter_m: {}\n    markers_per_cluster: {}\n",
                   tnum(g.cluster_size_m), tnum(g.marker_jitter_m), g.markers_per_cluster);
  const KneeKinematics& k = c.knee;
  s += "  knee:\n";
  s += fmt::format("    femur_transverse_offset_deg: {}\n    femur_frontal_offset_deg: {}\n",
                   tnum(k.femur_transverse_offset_deg), tnum(k.femur_frontal_offset_deg));
  s += fmt::format("    tibia_sagittal_offset_deg: {}\n    tibia_frontal_offset_deg: {}\n",
                   tnum(k.tibia_sagittal_offset_deg), tnum(k.tibia_frontal_offset_deg));
  s += fmt::format("    internal_rotation_at_110_deg: {}\n    internal_rotation_scale_deg: {}\n",
                   tnum(k.internal_rotation_at_110_deg), tnum(k.internal_rotation_scale_deg));
  s += fmt::format("    adduction_at_110_deg: {}\n    internal_rotation_rms_deg: {}\n    adduction_rms_deg: {}\n",
                   tnum(k.adduction_at_110_deg), tnum(k.internal_rotation_rms_deg), tnum(k.adduction_rms_deg));
  s += fmt::format("    secondary_band_hz: {}\n    rollback_at_110_m: {}\n    extension_deg: {}\n",
                   trange(k.secondary_band_hz), tnum(k.rollback_at_110_m), tnum(k.extension_deg));
  s += fmt::format("    flexion_jitter_rms_deg: {}\n", tnum(k.flexion_jitter_rms_deg));
  const LimbMotion& l = c.limb;
  s += "  limb:\n";
  s += fmt::format("    hip_flexion_coupling: {}\n    hip_flexion_rms_deg: {}\n", tnum(l.hip_flexion_coupling),
                   tnum(l.hip_flexion_rms_deg));
  s += fmt::format("    hip_abduction_rms_deg: {}\n    hip_rotation_rms_deg: {}\n    hip_translation_rms_m: {}\n",
                   tnum(l.hip_abduction_rms_deg), tnum(l.hip_rotation_rms_deg), tnum(l.hip_translation_rms_m));
  s += fmt::format("    band_hz: {}\n    plane_tilt_max_deg: {}\n", trange(l.band_hz), tnum(l.plane_tilt_max_deg));
  s += fmt::format("    mixed_plane_amplitude_deg: {}\n    mixed_plane_period_s: {}\n",
                   tnum(l.mixed_plane_amplitude_deg), tnum(l.mixed_plane_period_s));
  const ExcitationProfile& e = c.excitation;
  s += "  excitation:\n";
  s += fmt::format("    slow_rate_rad_s: {}\n    fast_rate_rad_s: {}\n    rate_modulation: {}\n",
                   tnum(e.slow_rate_rad_s), tnum(e.fast_rate_rad_s), tnum(e.rate_modulation));
  s += fmt::format("    modulation_band_hz: {}\n    mixed_period_s: {}\n    mixed_transition_s: {}\n",
                   trange(e.modulation_band_hz), trange(e.mixed_period_s), tnum(e.mixed_transition_s));
  s += fmt::format("    rest_s: {}\n    ramp_s: {}\n    calibration_iterations: {}\n", tnum(e.rest_s), tnum(e.ramp_s),
                   e.calibration_iterations);
  const PhantomNoise& n = c.noise;
  s += "  noise:\n";
  s += fmt::format("    gyro_noise_density_rad_s_sqrt_hz: {}\n    gyro_bias_max_rad_s: {}\n",
                   tnum(n.gyro_noise_density_rad_s_sqrt_hz), tnum(n.gyro_bias_max_rad_s));
  s += fmt::format("    acc_noise_density_m_s2_sqrt_hz: {}\n    acc_bias_max_m_s2: {}\n",
                   tnum(n.acc_noise_density_m_s2_sqrt_hz), tnum(n.acc_bias_max_m_s2));
  s += fmt::format("    marker_noise_m: {}\n    gap_rate_per_s: {}\n    gap_min_samples: {}\n    gap_max_samples: {}\n",
                   tnum(n.marker_noise_m), tnum(n.gap_rate_per_s), n.gap_min_samples, n.gap_max_samples);
  s += fmt::format("    ct_landmark_noise_m: {}\n    ct_marker_noise_m: {}\n", tnum(n.ct_landmark_noise_m),
                   tnum(n.ct_marker_noise_m));
  return s;
}

}  // namespace

std::string study_yaml_text(const Study& study, const std::vector<std::string>& comments) {
  std::string s;
  for (const std::string& c : comments) s += "# " + c + "\n";
  s += "format: imualign-study/1\n";
  s += fmt::format("name: {}\n", study.name);
  s += "specimen: specimen.yaml\n";
  s += fmt::format("sample_rate_hz: {}\n", text7(study.sample_rate_hz));
  s += "units: {gyroscope: rad/s, accelerometer: m/s^2, markers: mm}\n";
  s += fmt::format("windows: {{length: {}, count: {}, offset: {}}}\n", study.windows.length, study.windows.count,
                   study.windows.offset);
  std::string models;
  for (std::size_t i = 0; i < study.models.size(); ++i) models += (i ? ", " : "") + to_string(study.models[i]);
  s += fmt::format("models: [{}]\n", models);
  s += "pipeline: {}\n";
  s += "output: results\n";
  s += "trials:\n";
  for (const Trial& t : study.trials) {
    s += fmt::format("  - id: {}\n", t.info.id);
    s += fmt::format("    plane: {}\n", to_string(t.info.plane));
    s += fmt::format("    excitation: {}\n", to_string(t.info.excitation));
    s += fmt::format("    rom_deg: {}\n", text7(t.info.rom_deg));
    s += fmt::format("    imu_femur: {}/imu_femur.csv\n", trial_folder(t));
    s += fmt::format("    imu_tibia: {}/imu_tibia.csv\n", trial_folder(t));
    s += fmt::format("    markers: {}/markers.csv\n", trial_folder(t));
  }
  return s;
}

std::string specimen_yaml_text(const Specimen& specimen) {
  std::string s;
  s += fmt::format("side: {}\n", to_string(specimen.side));
  s += "units: mm\n";
  s += "femur:\n";
  s += fmt::format("  landmarks: {}\n", points_map(specimen.femur.landmarks));
  s += fmt::format("  cluster: {}\n", points_map(specimen.femur.cluster));
  s += "tibia:\n";
  s += fmt::format("  landmarks: {}\n", points_map(specimen.tibia.landmarks));
  s += fmt::format("  cluster: {}\n", points_map(specimen.tibia.cluster));
  return s;
}

std::string imu_csv_text(const ImuRecording& imu) {
  require(imu.gyr_rad_s.rows() == imu.time_s.size() && imu.acc_m_s2.rows() == imu.time_s.size(),
          "write IMU: time, gyroscope and accelerometer must have the same number of rows");
  Buffer b;
  b.reserve(static_cast<std::size_t>(imu.time_s.size()) * 80 + 64);
  fmt::format_to(std::back_inserter(b), "time_s,gyr_x,gyr_y,gyr_z,acc_x,acc_y,acc_z\n");
  for (Eigen::Index i = 0; i < imu.time_s.size(); ++i) {
    put(b, imu.time_s[i]);
    for (int c = 0; c < 3; ++c) {
      b.push_back(',');
      put(b, imu.gyr_rad_s(i, c));
    }
    for (int c = 0; c < 3; ++c) {
      b.push_back(',');
      put(b, imu.acc_m_s2(i, c));
    }
    b.push_back('\n');
  }
  return fmt::to_string(b);
}

std::string markers_csv_text(const MarkerRecording& markers) {
  require(markers.names.size() == markers.positions_in_lab.size(), "write markers: one trajectory per name");
  for (const Series3& p : markers.positions_in_lab)
    require(p.rows() == markers.time_s.size(), "write markers: every trajectory must have one row per time");
  Buffer b;
  b.reserve(static_cast<std::size_t>(markers.time_s.size()) * (8 + 30 * markers.names.size()) + 64);
  fmt::format_to(std::back_inserter(b), "time_s");
  for (const std::string& n : markers.names) fmt::format_to(std::back_inserter(b), ",{0}_x,{0}_y,{0}_z", n);
  b.push_back('\n');
  for (Eigen::Index i = 0; i < markers.time_s.size(); ++i) {
    put(b, markers.time_s[i]);
    for (const Series3& p : markers.positions_in_lab) {
      for (int c = 0; c < 3; ++c) {
        b.push_back(',');
        put(b, kMmPerM * p(i, c));
      }
    }
    b.push_back('\n');
  }
  return fmt::to_string(b);
}

std::string truth_yaml_text(const PhantomTruth& truth) {
  std::string s;
  s += "# Ground truth of an imualign phantom study (docs/phantom.md). SI units; angles in degrees where named _deg;\n";
  s += "# quaternions [w, x, y, z], Hamilton, active, target_from_source. Not read by `imualign run`.\n";
  s += "format: imualign-phantom-truth/1\n";
  s += fmt::format("preset: {}\nseed: {}\nside: {}\n", truth.config.preset, truth.seed, to_string(truth.side));
  s += fmt::format("ct_flexion_deg: {}\njoint_gap_m: {}\n", tnum(truth.ct_flexion_deg), tnum(truth.joint_gap_m));
  s += bone_truth_text(truth.femur);
  s += bone_truth_text(truth.tibia);
  s += "trials:\n";
  for (const PhantomTrialTruth& t : truth.trials) {
    s += fmt::format("  - id: {}\n", t.info.id);
    s += fmt::format("    plane: {}\n    excitation: {}\n    rom_deg: {}\n", to_string(t.info.plane),
                     to_string(t.info.excitation), tnum(t.info.rom_deg));
    s += fmt::format("    seed: {}\n", t.seed);
    s += fmt::format("    gyro_bias_rad_s: {{femur: {}, tibia: {}}}\n", tvec(t.gyro_bias_femur_rad_s),
                     tvec(t.gyro_bias_tibia_rad_s));
    s += fmt::format("    acc_bias_m_s2: {{femur: {}, tibia: {}}}\n", tvec(t.acc_bias_femur_m_s2),
                     tvec(t.acc_bias_tibia_m_s2));
    s += fmt::format("    mean_rate_rad_s: {{femur: {}, tibia: {}}}\n", tnum(t.mean_rate_femur_rad_s),
                     tnum(t.mean_rate_tibia_rad_s));
    s += fmt::format("    sd_rate_rad_s: {{femur: {}, tibia: {}}}\n", tnum(t.sd_rate_femur_rad_s),
                     tnum(t.sd_rate_tibia_rad_s));
    s += fmt::format("    flexion_deg: {{min: {}, max: {}, range: {}}}\n", tnum(t.flexion_min_deg),
                     tnum(t.flexion_max_deg), tnum(t.flexion_range_deg));
    s += fmt::format("    adduction_range_deg: {}\n    internal_rotation_range_deg: {}\n", tnum(t.adduction_range_deg),
                     tnum(t.internal_rotation_range_deg));
    s += fmt::format("    rate_scale: {}\n    gaps: {{count: {}, samples: {}}}\n", tnum(t.rate_scale), t.gap_count,
                     t.gap_samples);
  }
  s += config_text(truth.config);
  return s;
}

void write_study(const Study& study, const std::filesystem::path& folder, const StudyWriteOptions& options) {
  write_folder(folder, study_files(study, options), options.replace_existing);
}

void write_phantom_study(const PhantomStudy& phantom, const std::filesystem::path& folder,
                         const StudyWriteOptions& options) {
  auto files = study_files(phantom.study, options);
  files.emplace_back("truth.yaml", truth_yaml_text(phantom.truth));
  write_folder(folder, files, options.replace_existing);
}

}  // namespace imualign
