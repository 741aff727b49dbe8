#include "imualign/io/study/foreign_recording.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>

#include "imualign/core/error.h"
#include "imualign/core/numeric_constants.h"

namespace imualign {
namespace {

/// A wanted instant within this fraction of a frame from a recorded frame is that frame: what is left of the
/// rounding of t * rate, not an interpolation (so a gap next to it does not make it a gap).
constexpr double kSameFrameFraction = 1e-6;

CsvTable empty_table(const std::string& file, std::vector<std::string> header, std::size_t rows) {
  CsvTable t;
  t.file = file;
  t.header = std::move(header);
  t.rows = rows;
  t.stored = t.header.size();
  t.slot.resize(t.header.size());
  for (std::size_t i = 0; i < t.slot.size(); ++i) t.slot[i] = static_cast<int>(i);
  t.values.assign(rows * t.stored, kNaN);
  return t;
}

void check_rate(const std::string& file, double rate_hz, double study_rate_hz, double tolerance, const char* what) {
  if (rate_hz > 0.0 && std::abs(rate_hz - study_rate_hz) > tolerance * study_rate_hz)
    throw InputError(file, 0,
                     fmt::format("{} rate {} Hz differs from sample_rate_hz {} by more than {:g} %{}", what, rate_hz,
                                 study_rate_hz, 100 * tolerance,
                                 std::string(what) == "marker"
                                     ? "; give the trial (or study) `sync: {offset_s: 0}` to resample the markers"
                                     : ""));
}

}  // namespace

CsvTable imu_as_study_table(const ImuTable& imu, double study_rate_hz, double rate_tolerance) {
  if (imu.gyr_rad_s.rows() == 0)
    throw InputError(imu.source, 0, "the file has no gyroscope channels, which every alignment model needs");
  if (imu.acc_m_s2.rows() == 0) throw InputError(imu.source, 0, "the file has no accelerometer channels");
  check_rate(imu.source, imu.rate_hz, study_rate_hz, rate_tolerance, "IMU");
  const double rate = imu.rate_hz > 0.0 ? imu.rate_hz : study_rate_hz;
  const auto n = static_cast<std::size_t>(imu.samples());
  CsvTable t = empty_table(imu.source, {"time_s", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z"}, n);
  for (std::size_t r = 0; r < n; ++r) {
    const auto i = static_cast<Eigen::Index>(r);
    t.set(r, 0, static_cast<double>(r) / rate);
    // A dropped sample is NaN in every channel: the windows and the alignment skip it.
    const bool complete = imu.gyr_rad_s.row(i).allFinite() && imu.acc_m_s2.row(i).allFinite();
    for (int k = 0; k < 3; ++k) {
      t.set(r, static_cast<std::size_t>(1 + k), complete ? imu.gyr_rad_s(i, k) : kNaN);
      t.set(r, static_cast<std::size_t>(4 + k), complete ? imu.acc_m_s2(i, k) : kNaN);
    }
  }
  return t;
}

std::vector<int> cluster_label_indices(const MarkerTable& markers, const std::vector<std::string>& cluster_names,
                                       const std::map<std::string, std::string>& file_label) {
  std::vector<int> index;
  for (const std::string& name : cluster_names) {
    const auto it = file_label.find(name);
    const std::string label = it == file_label.end() ? name : it->second;
    const int i = markers.index_of(label);
    if (i < 0) {
      std::string labels;
      for (const std::string& l : markers.labels) labels += (labels.empty() ? "" : ", ") + l;
      throw InputError(markers.source, 0,
                       fmt::format("no marker '{}' for cluster marker {} (map names in specimen.yaml `marker_names:`); "
                                   "the file's labels: {}",
                                   label, name, labels));
    }
    index.push_back(i);
  }
  return index;
}

ClockOffsetResult estimate_marker_clock_offset(const MarkerTable& markers, const Specimen& specimen,
                                               const std::map<std::string, std::string>& file_label,
                                               const Series3& femur_gyr_rad_s, const Series3& tibia_gyr_rad_s,
                                               const Eigen::VectorXd& imu_time_s, const TrackingOptions& tracking,
                                               const ClockOffsetOptions& options) {
  std::vector<RateNorm> inertial, optical;
  const double t0 = markers.frames() > 0 ? markers.time_s[0] : 0.0;
  for (const auto& [bone, gyr] : {std::pair{&specimen.femur, &femur_gyr_rad_s}, std::pair{&specimen.tibia, &tibia_gyr_rad_s}}) {
    std::vector<std::string> names;
    for (const NamedPoint& p : bone->cluster) names.push_back(p.name);
    const std::vector<int> index = cluster_label_indices(markers, names, file_label);
    MarkerRecording recording;
    recording.time_s = markers.time_s.array() - t0;
    recording.names = names;
    for (int i : index) recording.positions_in_lab.push_back(markers.positions_m[static_cast<std::size_t>(i)]);
    const ClusterTrack track = track_cluster(recording, bone->cluster, tracking);
    optical.push_back(
        rate_norm_from_orientations(track.lab_from_ct_rotation, track.valid, recording.time_s, options.baseline_s));
    inertial.push_back(rate_norm_from_gyroscope(*gyr, imu_time_s, options.baseline_s));
  }
  return estimate_clock_offset(inertial, optical, options);
}

CsvTable markers_as_study_table(const MarkerTable& markers, const std::vector<std::string>& cluster_names,
                                const std::map<std::string, std::string>& file_label, const SyncSpec& sync,
                                const std::vector<double>& imu_time_s, double study_rate_hz, double rate_tolerance) {
  const std::vector<int> index = cluster_label_indices(markers, cluster_names, file_label);
  std::vector<std::string> header{"time_s"};
  for (const std::string& name : cluster_names)
    for (const char* axis : {"_x", "_y", "_z"}) header.push_back(name + axis);
  if (sync.mode == SyncMode::hardware) {
    check_rate(markers.source, markers.rate_hz, study_rate_hz, rate_tolerance, "marker");
    const auto n = static_cast<std::size_t>(markers.frames());
    CsvTable t = empty_table(markers.source, header, n);
    for (std::size_t r = 0; r < n; ++r) {
      t.set(r, 0, static_cast<double>(r) / study_rate_hz);
      for (std::size_t m = 0; m < index.size(); ++m)
        for (int k = 0; k < 3; ++k)
          t.set(r, 1 + 3 * m + static_cast<std::size_t>(k),
                markers.positions_m[static_cast<std::size_t>(index[m])](static_cast<Eigen::Index>(r), k));
    }
    return t;
  }
  if (!(markers.rate_hz > 0.0)) throw InputError(markers.source, 0, "the file gives no frame rate, so it cannot be resampled");
  const std::size_t n = imu_time_s.size();
  CsvTable t = empty_table(markers.source, header, n);
  const double t0 = markers.frames() > 0 ? markers.time_s[0] : 0.0;
  for (std::size_t r = 0; r < n; ++r) {
    t.set(r, 0, imu_time_s[r]);
    // Position of the wanted instant in frames of the marker recording.
    const double u = (imu_time_s[r] + sync.offset_s - t0) * markers.rate_hz;
    const double last = static_cast<double>(markers.frames() - 1);
    if (!(u >= -kSameFrameFraction && u <= last + kSameFrameFraction)) continue;  // outside the recording: a gap
    const double nearest = std::round(u);
    const bool on_frame = std::abs(u - nearest) <= kSameFrameFraction;
    const auto a = static_cast<Eigen::Index>(on_frame ? nearest : std::floor(u));
    const Eigen::Index b = on_frame ? a : a + 1;
    const double w = on_frame ? 0.0 : u - static_cast<double>(a);
    for (std::size_t m = 0; m < index.size(); ++m) {
      const Series3& p = markers.positions_m[static_cast<std::size_t>(index[m])];
      if (!p.row(a).allFinite() || !p.row(b).allFinite()) continue;
      for (int k = 0; k < 3; ++k)
        t.set(r, 1 + 3 * m + static_cast<std::size_t>(k), on_frame ? p(a, k) : (1.0 - w) * p(a, k) + w * p(b, k));
    }
  }
  return t;
}

}  // namespace imualign
