#include "imualign/io/study/study_reader.h"

#include "imualign/io/yaml/analysis_plan_yaml.h"

#include <fmt/format.h>

#include <algorithm>
#include <numeric>
#include <cctype>
#include <cmath>
#include <future>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <system_error>
#include <thread>
#include <tuple>

#include "imualign/core/text.h"
#include "imualign/geometry/rigid_registration.h"
#include "imualign/formats/imu_pairing.h"
#include "imualign/formats/registry.h"
#include "imualign/io/tables/csv.h"
#include "imualign/io/study/foreign_recording.h"
#include "imualign/io/yaml/pipeline_options_yaml.h"
#include "imualign/io/yaml/yaml_util.h"
#include "imualign/core/numeric_constants.h"
#include "imualign/core/physical_limits.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;


const std::vector<std::string> kImuHeader = {"time_s", "gyr_x", "gyr_y", "gyr_z", "acc_x", "acc_y", "acc_z"};
const std::vector<std::string> kFemurLandmarks = {"FHC", "FMCC", "FLCC"};
const std::vector<std::string> kTibiaLandmarks = {"TMCC", "TLCC", "TAC"};

std::string joined(const std::vector<std::string>& items, std::string_view sep = ", ") {
  std::string out;
  for (std::size_t i = 0; i < items.size(); ++i) out += (i ? std::string(sep) : "") + items[i];
  return out;
}

/// Path of a study file as shown to the user: the study folder as given, joined with the relative path.
std::string display_path(const fs::path& root, const fs::path& relative) {
  return (root.empty() ? relative : root / relative).lexically_normal().string();
}

double gyroscope_factor(const std::string& unit) { return unit == "deg/s" ? kDegToRad : 1.0; }
double accelerometer_factor(const std::string& unit) { return unit == "g" ? kStandardGravity_m_s2 : 1.0; }
double length_factor(const std::string& unit) { return unit == "mm" ? 1e-3 : 1.0; }

/// Fails at `at` with `not_found` when `path` does not exist; a directory, FIFO or device gets read_text_file's
/// message naming the file itself ("is a directory, expected a file", "is not a regular file (a FIFO)").
void require_study_file(const YamlDocument& doc, const YAML::Node& at, const fs::path& path, const std::string& display,
                        const std::string& not_found) {
  if (fs::is_regular_file(path)) return;
  std::error_code ec;
  if (fs::exists(path, ec)) require_regular_file(path, display);
  doc.fail(at, not_found);
}

std::vector<NamedPoint> read_points(const YamlDocument& doc, const YAML::Node& map, const std::string& what,
                                    double to_m, double limit_m) {
  doc.require_map(map, what);
  std::vector<NamedPoint> points;
  std::set<std::string> seen;
  for (auto it = map.begin(); it != map.end(); ++it) {
    const std::string name = doc.get_string(it->first, what);
    if (!seen.insert(name).second) doc.fail(it->first, fmt::format("{}: duplicate name '{}'", what, name));
    if (name.empty() || name.find_first_of(", \t\"") != std::string::npos || !identifier_problem(name).empty())
      doc.fail(it->first, fmt::format("{}: name '{}' must be non-empty without commas, spaces, quotes or control "
                                      "characters, at most {} bytes",
                                      what, name, kMaxIdentifierBytes));
    const Eigen::Vector3d p = doc.get_vector3(it->second, yaml_path(what, name)) * to_m;
    if (!(p.cwiseAbs().maxCoeff() <= limit_m))
      doc.fail(it->second, fmt::format("{}: coordinate {:.6g} m is outside the plausible range of +-{} m (limits.specimen_m "
                                       "in study.yaml; check the unit)",
                                       yaml_path(what, name), p.cwiseAbs().maxCoeff(), limit_m));
    points.push_back({name, p});
  }
  return points;
}

/// Rejects a cluster whose pin markers are fewer than 3, coincident or (near-)collinear.
void check_cluster(const YamlDocument& doc, const YAML::Node& node, const std::string& what,
                   const std::vector<NamedPoint>& cluster) {
  if (cluster.size() < 3)
    doc.fail(node, fmt::format("{}: expected 3 or more pin markers, found {}", what, cluster.size()));
  Eigen::Matrix3Xd points(3, static_cast<Eigen::Index>(cluster.size()));
  for (std::size_t i = 0; i < cluster.size(); ++i) points.col(static_cast<Eigen::Index>(i)) = cluster[i].position_in_ct;
  const double spread_m = std::sqrt((points.colwise() - points.rowwise().mean()).colwise().squaredNorm().mean());
  if (spread_m < kMinClusterSpread_m)
    doc.fail(node, fmt::format("{}: pin markers coincide (RMS distance from their centroid {:.3g} mm, expected at "
                               "least {:.3g} mm)",
                               what, spread_m * 1e3, kMinClusterSpread_m * 1e3));
  const double ratio = point_spread_ratio(points);
  if (ratio < kMinClusterSpreadRatio)
    doc.fail(node, fmt::format("{}: pin markers are collinear (spread ratio {:.3g}, expected at least {}): "
                               "their rotation about the marker line cannot be tracked",
                               what, ratio, kMinClusterSpreadRatio));
}

/// Bounds on the landmarks a bone's Grood & Suntay frame is built from (docs/study-format.md, "Landmark rules"):
/// generous for any adult knee, human or large animal (a human femur is ~0.45 m long with condyle centres ~45 mm
/// apart), yet they catch a unit mistake (metres given under `units: mm` put the condyle centres 0.05 mm apart, and
/// the frame of two near-coincident points is noise) and a landmark taken from the wrong bone.
constexpr double kMinCondyleSeparationM = 0.010;
constexpr double kMaxCondyleSeparationM = 0.25;
constexpr double kMinBoneLengthM = 0.08;  ///< condyle midpoint to the femoral head or the ankle centre
constexpr double kMaxBoneLengthM = 1.0;
/// The long axis is near-perpendicular to the condyle line (~90 deg); within 30 deg of parallel the frame's
/// flexion axis is ill-defined.
constexpr double kMinLongAxisToCondyleLineDeg = 30.0;
/// A trial's flexion range above this is not a knee's (hyperflexion reaches about 160 deg): a unit or typing error.
constexpr double kMaxKneeRangeOfMotionDeg = 180.0;
/// The femoral and tibial condyle midpoints are both at the knee: farther apart than this, a landmark is wrong.
constexpr double kMaxKneeMidpointSeparationM = 0.15;

/// The landmark geometry of one bone against the bounds above; an error names the landmarks, their values in
/// the file's unit and the expected range.
void check_landmark_geometry(const YamlDocument& doc, const YAML::Node& landmarks, const std::string& what,
                             const BoneSpecimen& bone, const std::string& medial, const std::string& lateral,
                             const std::string& far, double to_m, const std::string& unit) {
  const Eigen::Vector3d& m = bone.landmark(medial);
  const Eigen::Vector3d& l = bone.landmark(lateral);
  const Eigen::Vector3d mid = 0.5 * (m + l);
  const Eigen::Vector3d axis = bone.landmark(far) - mid;
  const double separation = (l - m).norm(), length = axis.norm();
  const auto in_unit = [&](double metres) { return fmt::format("{:.4g} {}", metres / to_m, unit); };
  const std::string hint = "check the landmarks and `units:` (coordinates in metres need `units: m`)";
  if (!(separation >= kMinCondyleSeparationM && separation <= kMaxCondyleSeparationM))
    doc.fail(landmarks, fmt::format("{}.landmarks: {} and {} are {} apart, expected {} to {} between the condyle "
                                    "centres; {}",
                                    what, medial, lateral, in_unit(separation), in_unit(kMinCondyleSeparationM),
                                    in_unit(kMaxCondyleSeparationM), hint));
  if (!(length >= kMinBoneLengthM && length <= kMaxBoneLengthM))
    doc.fail(landmarks, fmt::format("{}.landmarks: {} is {} from the midpoint of {} and {}, expected {} to {}; {}",
                                    what, far, in_unit(length), medial, lateral, in_unit(kMinBoneLengthM),
                                    in_unit(kMaxBoneLengthM), hint));
  const double angle_deg =
      std::acos(std::clamp(axis.dot(l - m) / (length * separation), -1.0, 1.0)) / kDegToRad;
  if (!(angle_deg >= kMinLongAxisToCondyleLineDeg && angle_deg <= 180.0 - kMinLongAxisToCondyleLineDeg))
    doc.fail(landmarks, fmt::format("{}.landmarks: the long axis (condyle midpoint to {}) makes {:.1f} deg with the "
                                    "line {}-{}, expected {:g} to {:g} deg (near-perpendicular); check the landmarks",
                                    what, far, angle_deg, medial, lateral, kMinLongAxisToCondyleLineDeg,
                                    180.0 - kMinLongAxisToCondyleLineDeg));
}

BoneSpecimen read_bone(const YamlDocument& doc, const YAML::Node& node, const std::string& what,
                       const std::vector<std::string>& required_landmarks, double to_m, double limit_m) {
  doc.check_keys(node, {"landmarks", "cluster"}, what);
  BoneSpecimen bone;
  const YAML::Node landmarks = doc.required(node, "landmarks", what);
  bone.landmarks = read_points(doc, landmarks, yaml_path(what, "landmarks"), to_m, limit_m);
  for (const std::string& name : required_landmarks) {
    const bool present = std::any_of(bone.landmarks.begin(), bone.landmarks.end(),
                                     [&](const NamedPoint& p) { return p.name == name; });
    if (!present)
      doc.fail(landmarks, fmt::format("{}.landmarks: missing landmark '{}' (required: {})", what, name,
                                      joined(required_landmarks)));
  }
  const YAML::Node cluster = doc.required(node, "cluster", what);
  bone.cluster = read_points(doc, cluster, yaml_path(what, "cluster"), to_m, limit_m);
  check_cluster(doc, cluster, yaml_path(what, "cluster"), bone.cluster);
  return bone;
}

Specimen read_specimen_document(const YamlDocument& doc, std::string* units, double limit_m,
                                std::map<std::string, std::string>* marker_names = nullptr) {
  const YAML::Node& root = doc.root();
  doc.check_keys(root, {"side", "units", "femur", "tibia", "marker_names"}, "");
  Specimen specimen;
  specimen.side = *parse_side(doc.get_choice(doc.required(root, "side", ""), "side", {"left", "right"}));
  const std::string unit = doc.get_choice(doc.required(root, "units", ""), "units", {"mm", "m"});
  if (units) *units = unit;
  const double to_m = length_factor(unit);
  specimen.femur = read_bone(doc, doc.required(root, "femur", ""), "femur", kFemurLandmarks, to_m, limit_m);
  specimen.tibia = read_bone(doc, doc.required(root, "tibia", ""), "tibia", kTibiaLandmarks, to_m, limit_m);
  check_landmark_geometry(doc, root["femur"]["landmarks"], "femur", specimen.femur, "FMCC", "FLCC", "FHC", to_m, unit);
  check_landmark_geometry(doc, root["tibia"]["landmarks"], "tibia", specimen.tibia, "TMCC", "TLCC", "TAC", to_m, unit);
  const double knee_gap = (0.5 * (specimen.femur.landmark("FMCC") + specimen.femur.landmark("FLCC")) -
                           0.5 * (specimen.tibia.landmark("TMCC") + specimen.tibia.landmark("TLCC")))
                              .norm();
  if (!(knee_gap <= kMaxKneeMidpointSeparationM))
    doc.fail(root["tibia"]["landmarks"],
             fmt::format("tibia.landmarks: the tibial condyle midpoint is {:.4g} {} from the femoral one, expected at "
                         "most {:.4g} {} (both are at the knee); check the landmarks and that both bones are in the "
                         "same CT frame",
                         knee_gap / to_m, unit, kMaxKneeMidpointSeparationM / to_m, unit));
  const YAML::Node tibia_cluster = root["tibia"]["cluster"];
  for (const NamedPoint& t : specimen.tibia.cluster)
    for (const NamedPoint& f : specimen.femur.cluster)
      if (t.name == f.name)
        doc.fail(tibia_cluster, fmt::format("tibia.cluster: marker name '{}' is also used in femur.cluster; marker "
                                            "names must be unique (they name the columns of the marker CSV)",
                                            t.name));
  if (const auto names = doc.optional(root, "marker_names")) {
    doc.require_map(*names, "marker_names");
    for (auto it = names->begin(); it != names->end(); ++it) {
      const std::string cluster = doc.get_string(it->first, "marker_names");
      const bool known = std::any_of(specimen.femur.cluster.begin(), specimen.femur.cluster.end(),
                                     [&](const NamedPoint& p) { return p.name == cluster; }) ||
                         std::any_of(specimen.tibia.cluster.begin(), specimen.tibia.cluster.end(),
                                     [&](const NamedPoint& p) { return p.name == cluster; });
      if (!known)
        doc.fail(it->first, fmt::format("marker_names: '{}' is not a cluster marker of femur or tibia", cluster));
      const std::string label = doc.get_string(it->second, yaml_path("marker_names", cluster));
      if (!identifier_problem(label).empty())
        doc.fail(it->second, fmt::format("marker_names.{}: {}", cluster, identifier_problem(label)));
      if (marker_names) (*marker_names)[cluster] = label;
    }
  }
  return specimen;
}

/// `sync:` of a study or trial: `hardware`, `estimate`, `{offset_s: x}`, or `{estimate: {max_offset_s: ...,
/// baseline_s: ..., min_peak_correlation: ..., ambiguity_margin: ...}}`.
SyncSpec parse_sync(const YamlDocument& doc, const YAML::Node& node, const std::string& what) {
  SyncSpec sync;
  if (node.IsScalar()) {
    sync.mode = doc.get_choice(node, what, {"hardware", "estimate"}) == "estimate" ? SyncMode::estimate
                                                                                   : SyncMode::hardware;
    return sync;
  }
  doc.check_keys(node, {"offset_s", "estimate"}, what);
  const auto offset = doc.optional(node, "offset_s");
  const auto estimate = doc.optional(node, "estimate");
  if (offset.has_value() == estimate.has_value())
    doc.fail(node, fmt::format("{}: expected exactly one of offset_s or estimate", what));
  if (offset) {
    sync.mode = SyncMode::offset;
    sync.offset_s = doc.get_double(*offset, yaml_path(what, "offset_s"));
    return sync;
  }
  sync.mode = SyncMode::estimate;
  const std::string where = yaml_path(what, "estimate");
  doc.check_keys(*estimate, {"max_offset_s", "baseline_s", "min_peak_correlation", "ambiguity_margin"}, where);
  for (auto [key, field] : {std::pair{"max_offset_s", &sync.estimate.max_offset_s},
                            std::pair{"baseline_s", &sync.estimate.baseline_s},
                            std::pair{"min_peak_correlation", &sync.estimate.min_peak_correlation},
                            std::pair{"ambiguity_margin", &sync.estimate.ambiguity_margin}})
    if (const auto v = doc.optional(*estimate, key)) *field = doc.get_double(*v, yaml_path(where, key));
  try {
    sync.estimate.validate();
  } catch (const std::invalid_argument& e) {
    std::string what_failed = e.what();
    if (const auto colon = what_failed.find(": "); colon != std::string::npos) what_failed.erase(0, colon + 2);
    doc.fail(*estimate, fmt::format("{}: {}", where, what_failed));
  }
  return sync;
}

/// Time checks within one file: strictly increasing, every interval within half a sample of 1 / sample_rate_hz
/// (a dropped or doubled sample), and the rate over the whole file within `rate_tolerance` of sample_rate_hz (a
/// file recorded at another rate, which the per-step check alone lets through from 67 to 200 Hz at 100 Hz).
void check_time_column(const CsvTable& table, int column, double sample_rate_hz, double rate_tolerance) {
  const double dt = 1.0 / sample_rate_hz;
  for (std::size_t r = 1; r < table.rows; ++r) {
    const double prev = table.at(r - 1, static_cast<std::size_t>(column));
    const double t = table.at(r, static_cast<std::size_t>(column));
    if (!(t > prev))
      throw InputError(table.file, CsvTable::line_of_row(r),
                       fmt::format("time_s not strictly increasing: {} s follows {} s on line {}", t, prev,
                                   CsvTable::line_of_row(r - 1)));
    if (std::abs((t - prev) - dt) > 0.5 * dt)
      throw InputError(table.file, CsvTable::line_of_row(r),
                       fmt::format("time_s step {:.6g} s from line {} does not match sample_rate_hz {} (expected "
                                   "{:.6g} s within half a sample)",
                                   t - prev, CsvTable::line_of_row(r - 1), sample_rate_hz, dt));
  }
  if (table.rows >= 2) {
    const auto c = static_cast<std::size_t>(column);
    const double span = table.at(table.rows - 1, c) - table.at(0, c);
    const double rate = static_cast<double>(table.rows - 1) / span;
    if (std::abs(rate - sample_rate_hz) > rate_tolerance * sample_rate_hz)
      throw InputError(table.file, CsvTable::line_of_row(table.rows - 1),
                       fmt::format("time_s: {} samples over {:.6g} s is {:.6g} Hz, but sample_rate_hz is {} (more than "
                                   "{:g} % apart; limits.rate_tolerance in study.yaml)",
                                   table.rows, span, rate, sample_rate_hz, 100 * rate_tolerance));
  }
}

/// Values of `columns` (already in SI units after `factor`) outside +-limit: an InputError at file:line naming the
/// column, or, with OnImplausible::gap, NaN in the columns' row group (a sample without that channel). Returns the
/// samples turned into gaps.
int check_range(CsvTable& table, const std::vector<std::array<int, 3>>& groups, double factor, double limit,
                const PlausibilityLimits& limits, const char* quantity, const char* unit, const char* limit_key,
                double shown_limit, const char* shown_unit) {
  int gaps = 0;
  for (std::size_t r = 0; r < table.rows; ++r) {
    for (const auto& g : groups) {
      bool bad = false;
      for (int k = 0; k < 3; ++k) {
        const double v = table.at(r, static_cast<std::size_t>(g[static_cast<std::size_t>(k)]));
        if (std::isnan(v) || std::abs(v * factor) <= limit) continue;
        if (limits.on_implausible == OnImplausible::error)
          throw InputError(table.file, CsvTable::line_of_row(r),
                           fmt::format("column '{}': {} {:.6g} {} is outside the plausible range of +-{:g} {} "
                                       "(limits.{} in study.yaml; check the unit, or set limits.on_implausible: gap)",
                                       table.header[static_cast<std::size_t>(g[static_cast<std::size_t>(k)])], quantity,
                                       v * factor, unit, shown_limit, shown_unit, limit_key));
        bad = true;
      }
      if (bad) {
        for (int k = 0; k < 3; ++k)
          table.set(r, static_cast<std::size_t>(g[static_cast<std::size_t>(k)]), std::numeric_limits<double>::quiet_NaN());
        ++gaps;
      }
    }
  }
  return gaps;
}

/// A study IMU CSV; `gap_samples` (when given) counts the dropped samples (all six channels empty).
CsvTable read_imu_csv(const fs::path& path, const std::string& display, double sample_rate_hz,
                      const PlausibilityLimits& limits, long* gap_samples = nullptr) {
  CsvTable table = read_csv(
      path,
      [&](const std::vector<std::string>& header) {
        if (header != kImuHeader)
          throw InputError(display, 1, fmt::format("wrong IMU header: expected '{}', found '{}'",
                                                   joined(kImuHeader, ","), joined(header, ",")));
        std::vector<CsvColumn> kinds(header.size(), CsvColumn::number_or_gap);
        kinds[0] = CsvColumn::number;
        return kinds;
      },
      display);
  check_time_column(table, 0, sample_rate_hz, limits.rate_tolerance);
  // A dropped sample (as `imualign convert` writes one) leaves all six channels empty; it is a gap the windows and
  // the alignment skip. A row with some channels and not others is damaged, not dropped.
  if (gap_samples) *gap_samples = 0;
  for (std::size_t r = 0; r < table.rows; ++r) {
    int missing = 0;
    std::size_t first_missing = 0;
    for (std::size_t c = 1; c <= 6; ++c)
      if (std::isnan(table.at(r, c))) {
        if (missing++ == 0) first_missing = c;
      }
    if (missing == 6 && gap_samples) ++*gap_samples;
    if (missing != 0 && missing != 6)
      throw InputError(display, CsvTable::line_of_row(r),
                       fmt::format("column '{}': expected a number, found an empty field or NaN; a sample is complete "
                                   "or, when dropped, empty in all six channels",
                                   table.header[first_missing]));
  }
  return table;
}

struct MarkerColumns {
  std::vector<std::string> names;          ///< cluster markers, femur then tibia
  std::vector<std::array<int, 3>> column;  ///< x, y, z column of each
};

CsvTable read_marker_csv(const fs::path& path, const std::string& display, const std::vector<std::string>& names,
                         const std::string& specimen_display, double sample_rate_hz, double rate_tolerance,
                         MarkerColumns& columns) {
  CsvTable table = read_csv(
      path,
      [&](const std::vector<std::string>& header) {
        if (header.empty() || header[0] != "time_s")
          throw InputError(display, 1,
                           fmt::format("wrong marker header: expected 'time_s' first, then <name>_x,<name>_y,<name>_z "
                                       "for every cluster marker; found '{}'",
                                       header.empty() ? "" : header[0]));
        std::vector<CsvColumn> kinds(header.size(), CsvColumn::ignore);
        kinds[0] = CsvColumn::number;
        columns.names = names;
        columns.column.clear();
        for (const std::string& name : names) {
          std::array<int, 3> idx{};
          for (int k = 0; k < 3; ++k) {
            const std::string col = name + "_" + "xyz"[k];
            const auto first = std::find(header.begin(), header.end(), col);
            if (first == header.end())
              throw InputError(display, 1,
                               fmt::format("wrong marker header: missing column '{}' for cluster marker {} of {}; "
                                           "expected time_s then {}_x,{}_y,{}_z for every cluster marker",
                                           col, name, specimen_display, name, name, name));
            if (std::find(first + 1, header.end(), col) != header.end())
              throw InputError(display, 1, fmt::format("wrong marker header: column '{}' appears twice", col));
            idx[static_cast<std::size_t>(k)] = static_cast<int>(first - header.begin());
            kinds[static_cast<std::size_t>(idx[static_cast<std::size_t>(k)])] = CsvColumn::number_or_gap;
          }
          columns.column.push_back(idx);
        }
        return kinds;
      },
      display);
  check_time_column(table, 0, sample_rate_hz, rate_tolerance);
  return table;
}

ImuRecording to_imu(const CsvTable& t, double gyr_factor, double acc_factor) {
  const auto n = static_cast<Eigen::Index>(t.rows);
  ImuRecording imu;
  imu.time_s.resize(n);
  imu.gyr_rad_s.resize(n, 3);
  imu.acc_m_s2.resize(n, 3);
  for (Eigen::Index r = 0; r < n; ++r) {
    const auto row = static_cast<std::size_t>(r);
    imu.time_s[r] = t.at(row, 0);
    for (int k = 0; k < 3; ++k) {
      imu.gyr_rad_s(r, k) = t.at(row, static_cast<std::size_t>(1 + k)) * gyr_factor;
      imu.acc_m_s2(r, k) = t.at(row, static_cast<std::size_t>(4 + k)) * acc_factor;
    }
  }
  return imu;
}

/// Frames of a trial (evenly spread) on which each cluster's fit to the CT coordinates is checked.
constexpr Eigen::Index kClusterCheckFrames = 64;

/// The median rigid-fit RMS residual (metres) of `cluster` (CT coordinates) onto its markers in `m`, over up to
/// kClusterCheckFrames frames spread over the trial with at least 3 of its markers seen; nullopt without such
/// frames (a trial with the cluster hidden is a tracking gap, not a mismatch). `order` (empty: the identity) gives
/// the CT coordinates of cluster[order[i]] to the markers of cluster[i]: another labelling of the same cluster.
std::optional<double> median_cluster_fit_m(const MarkerRecording& m, const std::vector<NamedPoint>& cluster,
                                           const std::vector<std::size_t>& order = {}) {
  const Eigen::Index n = m.time_s.size();
  std::vector<const Series3*> tracks;
  Eigen::Matrix3Xd source(3, static_cast<Eigen::Index>(cluster.size()));
  for (std::size_t i = 0; i < cluster.size(); ++i) {
    const auto it = std::find(m.names.begin(), m.names.end(), cluster[i].name);
    if (it == m.names.end()) return std::nullopt;
    tracks.push_back(&m.positions_in_lab[static_cast<std::size_t>(it - m.names.begin())]);
    source.col(static_cast<Eigen::Index>(i)) = cluster[order.empty() ? i : order[i]].position_in_ct;
  }
  std::vector<double> rms;
  const Eigen::Index frames = std::min(n, kClusterCheckFrames);
  Eigen::Matrix3Xd target(3, source.cols());
  for (Eigen::Index f = 0; f < frames; ++f) {
    const Eigen::Index row = frames > 1 ? f * (n - 1) / (frames - 1) : 0;
    for (Eigen::Index i = 0; i < source.cols(); ++i)
      target.col(i) = tracks[static_cast<std::size_t>(i)]->row(row).transpose();
    const RigidFit fit = fit_rigid(source, target);  // NaN (unseen) markers are skipped
    if (fit.ok) rms.push_back(fit.rms_m);
  }
  if (rms.empty()) return std::nullopt;
  std::nth_element(rms.begin(), rms.begin() + static_cast<long>(rms.size() / 2), rms.end());
  return rms[rms.size() / 2];
}

/// A wrong labelling of a pin cluster fits its markers worse than the right one unless the cluster is symmetric:
/// three pins whose two distances to the third are within a millimetre or two are nearly so, and with two labels
/// swapped still fit within limits.cluster_fit_mm (the sample study's femur pins: 1.1 mm, against 0.3 mm labelled
/// right). A rotation of the cluster by half a turn then takes the place of the right pose, and every axis error of
/// that bone moves (by a median of 71 deg on the sample study, with exit status 0). So every other labelling (all
/// orders for up to 4 pins, every swap of two for more) is fitted too, and one that fits kMinRelabelGain times better
/// than the given labels is an error. The right labels of any cluster fit best by construction; a symmetric cluster
/// fits two labellings alike, which is no error (its tracking is consistent either way).
constexpr double kMinRelabelGain = 2.0;

struct Relabelling {
  std::vector<std::size_t> order;  ///< order[i]: the pin whose CT coordinates fit the markers labelled cluster[i]
  double fit_m = 0.0;
};

/// The labelling of `cluster` other than the given one that fits best, when it fits kMinRelabelGain times better
/// than `given_fit_m`; nullopt otherwise.
std::optional<Relabelling> better_labelling(const MarkerRecording& m, const std::vector<NamedPoint>& cluster,
                                            double given_fit_m) {
  std::vector<std::vector<std::size_t>> orders;
  std::vector<std::size_t> order(cluster.size());
  std::iota(order.begin(), order.end(), std::size_t{0});
  if (cluster.size() <= 4) {
    while (std::next_permutation(order.begin(), order.end())) orders.push_back(order);
  } else {
    for (std::size_t a = 0; a < cluster.size(); ++a)
      for (std::size_t b = a + 1; b < cluster.size(); ++b) {
        std::vector<std::size_t> swapped = order;
        std::swap(swapped[a], swapped[b]);
        orders.push_back(swapped);
      }
  }
  std::optional<Relabelling> best;
  for (const auto& o : orders) {
    const std::optional<double> fit = median_cluster_fit_m(m, cluster, o);
    if (fit && (!best || *fit < best->fit_m)) best = Relabelling{o, *fit};
  }
  if (best && best->fit_m * kMinRelabelGain < given_fit_m) return best;
  return std::nullopt;
}

MarkerRecording to_markers(const CsvTable& t, const MarkerColumns& columns, double to_m,
                           std::vector<MarkerGaps>& gaps) {
  const auto n = static_cast<Eigen::Index>(t.rows);
  MarkerRecording m;
  m.time_s.resize(n);
  for (Eigen::Index r = 0; r < n; ++r) m.time_s[r] = t.at(static_cast<std::size_t>(r), 0);
  m.names = columns.names;
  gaps.clear();
  for (std::size_t i = 0; i < columns.names.size(); ++i) {
    Series3 p(n, 3);
    MarkerGaps g;
    g.name = columns.names[i];
    int run = 0;
    for (Eigen::Index r = 0; r < n; ++r) {
      bool gap = false;
      for (int k = 0; k < 3; ++k) {
        const double v = t.at(static_cast<std::size_t>(r), static_cast<std::size_t>(columns.column[i][k]));
        p(r, k) = v * to_m;
        gap = gap || std::isnan(v);
      }
      if (gap) {
        p.row(r).setConstant(std::numeric_limits<double>::quiet_NaN());
        ++g.gap_samples;
        if (run == 0) ++g.gap_runs;
        g.longest_gap = std::max(g.longest_gap, ++run);
      } else {
        run = 0;
      }
    }
    m.positions_in_lab.push_back(std::move(p));
    gaps.push_back(g);
  }
  return m;
}

/// Same row count and the same time_s within half a sample as the reference file.
void check_synchronised(const CsvTable& reference, const CsvTable& other, double sample_rate_hz,
                        const std::string& trial_id) {
  if (other.rows != reference.rows) {
    const bool other_longer = other.rows > reference.rows;
    const CsvTable& longer = other_longer ? other : reference;
    const CsvTable& shorter = other_longer ? reference : other;
    throw InputError(longer.file, CsvTable::line_of_row(shorter.rows),
                     fmt::format("trial {}: {} data rows, but {} has {}; the IMU and marker files of a trial must "
                                 "have the same row count",
                                 trial_id, longer.rows, shorter.file, shorter.rows));
  }
  const double half_sample = 0.5 / sample_rate_hz;
  for (std::size_t r = 0; r < other.rows; ++r) {
    const double a = reference.at(r, 0);
    const double b = other.at(r, 0);
    if (std::abs(a - b) > half_sample)
      throw InputError(other.file, CsvTable::line_of_row(r),
                       fmt::format("trial {}: time_s {} s differs from {} s in {} (line {}) by more than half a "
                                   "sample ({} s); the files of a trial must be synchronised",
                                   trial_id, b, a, reference.file, CsvTable::line_of_row(r), half_sample));
  }
}

/// The study CSV files of the next trials, read on other threads while the trial loop checks the current one. The
/// loop takes a file's table, or the error reading it raised, when it reaches that file, so that errors come in
/// the order and with the messages of files read one after another. A file the loop does not read as a study CSV
/// (another format, or a study that fails before that trial) was read in vain and is dropped.
class CsvPrefetch {
 public:
  struct Imu {
    CsvTable table;
    long gaps = 0;
  };
  struct Markers {
    CsvTable table;
    MarkerColumns columns;
  };
  static std::string key(const fs::path& path, const std::string& display) { return path.string() + '\n' + display; }
  template <typename Read>
  void imu(const fs::path& path, const std::string& display, Read read) {
    launch(imu_, path, display, read);
  }
  template <typename Read>
  void markers(const fs::path& path, const std::string& display, Read read) {
    launch(markers_, path, display, read);
  }
  std::optional<Imu> take_imu(const fs::path& path, const std::string& display) { return take(imu_, path, display); }
  std::optional<Markers> take_markers(const fs::path& path, const std::string& display) {
    return take(markers_, path, display);
  }

 private:
  template <typename T, typename Read>
  static void launch(std::map<std::string, std::future<T>>& files, const fs::path& path, const std::string& display,
                     Read read) {
    if (files.count(key(path, display))) return;
    try {
      files.emplace(key(path, display), std::async(std::launch::async, read));
    } catch (const std::system_error&) {
      // No thread to be had: the trial loop reads the file itself.
    }
  }
  template <typename T>
  static std::optional<T> take(std::map<std::string, std::future<T>>& files, const fs::path& path,
                               const std::string& display) {
    const auto it = files.find(key(path, display));
    if (it == files.end()) return std::nullopt;
    std::future<T> read = std::move(it->second);
    files.erase(it);
    return read.get();  // rethrows the reader's error
  }
  std::map<std::string, std::future<Imu>> imu_;
  std::map<std::string, std::future<Markers>> markers_;
};

/// The path a trial's file entry names when it may be a study CSV (a plain path, or {file: ..} with no format or
/// format csv), else nothing. Only a guess for CsvPrefetch: the trial loop checks the entry itself.
std::optional<std::string> prefetchable_csv(const YAML::Node& entry) {
  // Nodes are only read here, never assigned: assigning a yaml-cpp node rebinds the document's node.
  if (!entry) return std::nullopt;  // a missing key (an invalid node, which IsMap() would throw on)
  std::string file;
  bool format_csv = false;
  if (entry.IsScalar()) {
    file = entry.Scalar();
  } else if (entry.IsMap()) {
    const YAML::Node format = entry["format"];
    if (format && !(format.IsScalar() && format.Scalar() == "csv")) return std::nullopt;
    const YAML::Node path = entry["file"];
    if (!path || !path.IsScalar()) return std::nullopt;
    file = path.Scalar();
    format_csv = static_cast<bool>(format);
  } else {
    return std::nullopt;
  }
  std::string ext = fs::path(file).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  if (!format_csv && ext != ".csv") return std::nullopt;
  return file;
}

PlausibilityLimits parse_limits(const YamlDocument& doc, const YAML::Node& node) {
  doc.check_keys(node, {"gyroscope_deg_s", "accelerometer_g", "markers_m", "specimen_m", "cluster_fit_mm",
                        "alignment_spread_deg", "rate_tolerance", "on_implausible"},
                 "limits");
  PlausibilityLimits limits;
  // maximum (in the key's unit) and maximum_si: the IMU limits may be lowered only, as the models refuse readings
  // beyond core/physical_limits.h's ranges whatever the study says; the maximum itself is that range exactly
  // (4000 * kDegToRad is one rounding above kMaxGyroscope_rad_s).
  const auto positive = [&](const char* key, double& value, double factor,
                            double maximum = std::numeric_limits<double>::infinity(),
                            double maximum_si = std::numeric_limits<double>::infinity()) {
    if (const auto n = doc.optional(node, key)) {
      const double v = doc.get_double(*n, yaml_path("limits", key));
      if (!(v > 0.0)) doc.fail(*n, fmt::format("limits.{}: expected a positive number, found {}", key, n->Scalar()));
      if (!(v <= maximum))
        doc.fail(*n, fmt::format("limits.{}: expected at most {:g} (the physical range the models accept, "
                                 "docs/reliability.md), found {}",
                                 key, maximum, n->Scalar()));
      value = std::min(v * factor, maximum_si);
    }
  };
  positive("gyroscope_deg_s", limits.gyroscope_rad_s, kDegToRad, kMaxGyroscope_deg_s, kMaxGyroscope_rad_s);
  positive("accelerometer_g", limits.accelerometer_m_s2, kStandardGravity_m_s2, kMaxAccelerometer_g,
           kMaxAccelerometer_m_s2);
  positive("markers_m", limits.marker_m, 1.0);
  positive("specimen_m", limits.specimen_m, 1.0);
  positive("cluster_fit_mm", limits.cluster_fit_m, 1e-3);
  positive("alignment_spread_deg", limits.alignment_spread_deg, 1.0);
  if (const auto n = doc.optional(node, "rate_tolerance")) {
    limits.rate_tolerance = doc.get_double(*n, "limits.rate_tolerance");
    if (!(limits.rate_tolerance > 0.0 && limits.rate_tolerance < 0.5))
      doc.fail(*n, fmt::format("limits.rate_tolerance: expected a fraction in (0, 0.5), found {}", n->Scalar()));
  }
  if (const auto n = doc.optional(node, "on_implausible"))
    limits.on_implausible =
        doc.get_choice(*n, "limits.on_implausible", {"error", "gap"}) == "gap" ? OnImplausible::gap : OnImplausible::error;
  return limits;
}

LoadedStudy read_study_document(const YamlDocument& doc, const fs::path& study_yaml) {
  LoadedStudy loaded;
  loaded.study_file = study_yaml;
  loaded.root = study_yaml.parent_path();
  const fs::path& root = loaded.root;
  const YAML::Node& top = doc.root();
  doc.require_map(top, "");

  // The format comes first: a different version's keys would otherwise be reported as unknown.
  const YAML::Node format = doc.required(top, "format", "");
  if (doc.get_string(format, "format") != kStudyFormat)
    doc.fail(format, fmt::format("format: expected '{}', found '{}'", kStudyFormat, format.Scalar()));
  doc.check_keys(top, {"format", "name", "specimen", "sample_rate_hz", "units", "windows", "models", "pipeline",
                       "analysis", "output", "limits", "sync", "trials"},
                 "");

  Study& study = loaded.study;
  if (const auto name = doc.optional(top, "name")) {
    study.name = doc.get_string(*name, "name");
    if (const std::string problem = identifier_problem(study.name); !problem.empty())
      doc.fail(*name, "name: the study name " + problem);
  } else {
    std::error_code ec;
    // The folder's name may hold any bytes; escaped, it is valid UTF-8 for run.json and the report.
    study.name = escape_for_terminal(
        fs::weakly_canonical(fs::absolute(root.empty() ? fs::path(".") : root), ec).filename().string());
  }

  const YAML::Node rate = doc.required(top, "sample_rate_hz", "");
  study.sample_rate_hz = doc.get_double(rate, "sample_rate_hz");
  if (study.sample_rate_hz <= 0.0)
    doc.fail(rate, fmt::format("sample_rate_hz: expected a positive number, found {}", rate.Scalar()));

  if (const auto limits = doc.optional(top, "limits")) loaded.limits = parse_limits(doc, *limits);
  SyncSpec study_sync;
  if (const auto sync = doc.optional(top, "sync")) study_sync = parse_sync(doc, *sync, "sync");

  const YAML::Node units = doc.required(top, "units", "");
  doc.check_keys(units, {"gyroscope", "accelerometer", "markers"}, "units");
  loaded.units.gyroscope =
      doc.get_choice(doc.required(units, "gyroscope", "units"), "units.gyroscope", {"rad/s", "deg/s"});
  loaded.units.accelerometer =
      doc.get_choice(doc.required(units, "accelerometer", "units"), "units.accelerometer", {"m/s^2", "g"});
  // A marker-free study (no specimen) needs no marker unit.
  const bool optical = doc.optional(top, "specimen").has_value();
  study.optical = optical;
  if (const auto marker_units = doc.optional(units, "markers"); marker_units || optical)
    loaded.units.markers = doc.get_choice(doc.required(units, "markers", "units"), "units.markers", {"mm", "m"});

  std::optional<YAML::Node> window_starts_node;
  if (const auto windows = doc.optional(top, "windows")) {
    doc.check_keys(*windows,
                   {"length", "count", "offset", "starts", "select", "min_rate_rad_s", "min_active_fraction", "min_gap"},
                   "windows");
    WindowSpec& spec = study.windows;
    const auto select = doc.optional(*windows, "select");
    if (select) {
      doc.get_choice(*select, "windows.select", {"active", "consecutive"});
      if (select->Scalar() == "active") {
        spec.placement = WindowPlacement::active;
        spec.count = 0;  // no limit unless given
      }
    }
    window_starts_node = doc.optional(*windows, "starts");
    if (window_starts_node) {
      if (spec.placement == WindowPlacement::active)
        doc.fail(*window_starts_node, "windows.starts: give either explicit starts or select: active, not both");
      spec.placement = WindowPlacement::starts;
      for (const char* key : {"count", "offset"})
        if (const auto n = doc.optional(*windows, key))
          doc.fail(*n, fmt::format("windows.{}: not used with explicit starts (each trial's starts give its windows)",
                                   key));
    }
    if (spec.placement != WindowPlacement::active)
      for (const char* key : {"min_rate_rad_s", "min_active_fraction", "min_gap"})
        if (const auto n = doc.optional(*windows, key))
          doc.fail(*n, fmt::format("windows.{}: applies only to select: active", key));
    const auto get = [&](const char* key, int& value, int minimum, const char* expected) {
      if (const auto n = doc.optional(*windows, key)) {
        value = doc.get_int(*n, yaml_path("windows", key));
        if (value < minimum) doc.fail(*n, fmt::format("windows.{}: expected {}, found {}", key, expected, value));
      }
    };
    get("length", spec.length, 1, "a positive number of samples");
    get("count", spec.count, 1,
        spec.placement == WindowPlacement::active ? "a positive maximum number of windows per trial"
                                                  : "a positive number of windows");
    get("offset", spec.offset, 0, "a number of samples >= 0");
    get("min_gap", spec.min_gap, 0, "a number of samples >= 0");
    if (const auto n = doc.optional(*windows, "min_rate_rad_s")) {
      spec.active_min_rate_rad_s = doc.get_double(*n, "windows.min_rate_rad_s");
      if (!(spec.active_min_rate_rad_s > 0.0))
        doc.fail(*n, fmt::format("windows.min_rate_rad_s: expected a positive rate in rad/s, found {}", n->Scalar()));
    }
    if (const auto n = doc.optional(*windows, "min_active_fraction")) {
      spec.active_fraction = doc.get_double(*n, "windows.min_active_fraction");
      if (!(spec.active_fraction > 0.0 && spec.active_fraction <= 1.0))
        doc.fail(*n, fmt::format("windows.min_active_fraction: expected a fraction in (0, 1], found {}", n->Scalar()));
    }
    if (window_starts_node) {
      if (!window_starts_node->IsMap() || window_starts_node->size() == 0)
        doc.fail(*window_starts_node, "windows.starts: expected a mapping of trial id to a list of first samples");
      for (const auto& entry : *window_starts_node) {
        if (!entry.first.IsScalar())
          doc.fail(entry.first, "windows.starts: expected trial ids as keys, found a list or mapping");
        const std::string id = entry.first.Scalar();
        const std::string what = yaml_path("windows.starts", id);
        const YAML::Node& list = entry.second;
        if (!list.IsSequence() || list.size() == 0)
          doc.fail(list, fmt::format("{}: expected a non-empty list of first samples", what));
        std::vector<int> starts;
        for (const YAML::Node& v : list) {
          const int start = doc.get_int(v, what);
          if (start < 0) doc.fail(v, fmt::format("{}: expected first samples >= 0, found {}", what, start));
          if (!starts.empty() && start <= starts.back())
            doc.fail(v, fmt::format("{}: first samples must increase, found {} after {}", what, start, starts.back()));
          starts.push_back(start);
        }
        spec.starts[id] = std::move(starts);
      }
    }
  }

  if (const auto models = doc.optional(top, "models")) {
    if (!models->IsSequence() || models->size() == 0)
      doc.fail(*models, "models: expected a non-empty list of hinge_norm, hinge_rotation, two_axes, two_axes_pca, knee_2dof");
    study.models.clear();
    for (const YAML::Node& m : *models) {
      const ModelKind kind = *parse_model(
          doc.get_choice(m, "models", {"hinge_norm", "hinge_rotation", "two_axes", "two_axes_pca", "knee_2dof"}));
      if (std::find(study.models.begin(), study.models.end(), kind) != study.models.end())
        doc.fail(m, fmt::format("models: '{}' is listed twice", m.Scalar()));
      study.models.push_back(kind);
    }
  }

  loaded.pipeline =
      parse_pipeline_options(doc, doc.optional(top, "pipeline").value_or(YAML::Node()), study.sample_rate_hz);

  fs::path output = "results";
  if (const auto out = doc.optional(top, "output")) {
    output = doc.get_string(*out, "output");
    if (output.empty()) doc.fail(*out, "output: expected a folder name relative to the study folder, found nothing");
    if (output.is_absolute())
      doc.fail(*out, fmt::format("output: expected a folder relative to the study folder, found the absolute path "
                                 "'{}'",
                                 output.string()));
    // A study folder is a unit that is copied and shared: its own `output` stays inside it, so running someone's
    // study never writes elsewhere on the machine (`run -o` may point anywhere; the user chose it there).
    const fs::path normal = output.lexically_normal();
    if (normal.empty() || normal == "." || normal == "./" || *normal.begin() == "..")
      doc.fail(*out, fmt::format("output: expected a folder inside the study folder, found '{}'{}", output.string(),
                                 normal.empty() || normal == "." || normal == "./"
                                     ? " (the study folder itself)"
                                     : " (it leaves the study folder; use `imualign run -o` to write elsewhere)"));
  }
  loaded.output_dir = (root / output).lexically_normal();

  // Optional analysis plan of the study (default: the paper's plan), read now so `check` reports its errors.
  loaded.analysis_plan = builtin_analysis_plan();
  if (const auto plan_node = doc.optional(top, "analysis")) {
    const fs::path plan_relative = doc.get_string(*plan_node, "analysis");
    loaded.analysis_plan_file = root / plan_relative;
    const std::string plan_display = display_path(root, plan_relative);
    require_study_file(doc, *plan_node, loaded.analysis_plan_file, plan_display,
                       fmt::format("analysis: file not found: {}", plan_display));
    loaded.analysis_plan = read_analysis_plan_file(loaded.analysis_plan_file, plan_display);
  }

  std::string specimen_display;
  std::map<std::string, std::string> file_labels;
  if (optical) {
    const YAML::Node specimen_node = doc.required(top, "specimen", "");
    const fs::path specimen_relative = doc.get_string(specimen_node, "specimen");
    loaded.specimen_file = root / specimen_relative;
    specimen_display = display_path(root, specimen_relative);
    require_study_file(doc, specimen_node, loaded.specimen_file, specimen_display,
                       fmt::format("specimen: file not found: {}", specimen_display));
    std::string specimen_units;
    study.specimen = read_specimen_document(YamlDocument::load(loaded.specimen_file, specimen_display),
                                            &specimen_units, loaded.limits.specimen_m, &file_labels);
    loaded.units.specimen = specimen_units;
  }

  std::vector<std::string> marker_names;
  for (const auto* bone : {&study.specimen.femur, &study.specimen.tibia})
    for (const NamedPoint& p : bone->cluster) marker_names.push_back(p.name);

  const YAML::Node trials = doc.required(top, "trials", "");
  if (!trials.IsSequence() || trials.size() == 0) doc.fail(trials, "trials: expected a non-empty list of trials");
  std::map<std::string, long> id_lines;
  const double gyr_factor = gyroscope_factor(loaded.units.gyroscope);
  const double acc_factor = accelerometer_factor(loaded.units.accelerometer);
  const double marker_factor = length_factor(loaded.units.markers);
  const WindowSpec& w = study.windows;
  const long samples_needed = w.placement == WindowPlacement::consecutive
                                  ? static_cast<long>(w.offset) + static_cast<long>(w.count) * w.length
                                  : 0;

  // Two trials' files are read ahead on other threads (none on a single core).
  constexpr std::size_t kPrefetchTrials = 2;
  CsvPrefetch prefetch;
  std::size_t prefetched = 0;
  const bool read_ahead = std::thread::hardware_concurrency() > 1;
  const auto read_ahead_trial = [&](std::size_t k) {
    const YAML::Node t = trials[k];
    if (!t.IsMap()) return;
    for (const char* role : {"imu_femur", "imu_tibia", "markers"}) {
      if (!optical && std::string_view(role) == "markers") continue;
      const std::optional<std::string> relative = prefetchable_csv(t[role]);
      if (!relative) continue;
      const fs::path path = root / *relative;
      const std::string display = display_path(root, *relative);
      if (std::string_view(role) == "markers") {
        prefetch.markers(path, display, [&, path, display] {
          CsvPrefetch::Markers m;
          m.table = read_marker_csv(path, display, marker_names, specimen_display, study.sample_rate_hz,
                                    loaded.limits.rate_tolerance, m.columns);
          return m;
        });
      } else {
        prefetch.imu(path, display, [&, path, display] {
          CsvPrefetch::Imu r;
          r.table = read_imu_csv(path, display, study.sample_rate_hz, loaded.limits, &r.gaps);
          return r;
        });
      }
    }
  };

  for (std::size_t i = 0; i < trials.size(); ++i) {
    for (; read_ahead && prefetched < std::min(trials.size(), i + kPrefetchTrials); ++prefetched)
      read_ahead_trial(prefetched);
    const YAML::Node t = trials[i];
    const std::string what = fmt::format("trials[{}]", i);
    doc.check_keys(t, {"id", "plane", "excitation", "rom_deg", "imu_femur", "imu_tibia", "markers", "sync"}, what);
    Trial trial;
    TrialInfo& info = trial.info;
    const YAML::Node id = doc.required(t, "id", what);
    info.id = doc.get_string(id, yaml_path(what, "id"));
    if (info.id.empty()) doc.fail(id, fmt::format("{}.id: expected a non-empty trial id", what));
    if (const std::string problem = identifier_problem(info.id); !problem.empty())
      doc.fail(id, fmt::format("{}.id: the trial id {}", what, problem));
    if (const auto [it, inserted] = id_lines.emplace(info.id, yaml_line(id)); !inserted)
      doc.fail(id, fmt::format("{}.id: duplicate trial id '{}' (first used on line {})", what, info.id, it->second));
    const std::string trial_what = "trial " + info.id;
    info.plane = *parse_plane(
        doc.get_choice(doc.required(t, "plane", what), trial_what + ": plane", {"vertical", "horizontal", "mixed"}));
    info.excitation = *parse_excitation(
        doc.get_choice(doc.required(t, "excitation", what), trial_what + ": excitation", {"slow", "fast", "mixed"}));
    const YAML::Node rom = doc.required(t, "rom_deg", what);
    info.rom_deg = doc.get_double(rom, trial_what + ": rom_deg");
    if (!(info.rom_deg > 0.0 && info.rom_deg <= kMaxKneeRangeOfMotionDeg))
      doc.fail(rom, fmt::format("{}: rom_deg: expected a positive range of motion in degrees, at most {:g} (a knee "
                                "flexes through about 160 at most), found {}",
                                trial_what, kMaxKneeRangeOfMotionDeg, rom.Scalar()));

    TrialSource source;
    source.line = yaml_line(t);
    // A file is a path (format from its extension) or {file: path, format: ..., sensor: ...}.
    struct FileSpec {
      std::string display, format, sensor;
    };
    const auto file = [&](const char* key, fs::path& resolved, FileSpec& spec) {
      const YAML::Node n = doc.required(t, key, what);
      const std::string where = fmt::format("{}: {}", trial_what, key);
      YAML::Node path_node = n;
      if (n.IsMap()) {
        doc.check_keys(n, {"file", "format", "sensor"}, where);
        path_node = doc.required(n, "file", where);
        if (const auto f = doc.optional(n, "format"))
          spec.format = doc.get_choice(*f, where + ".format", {"csv", "c3d", "trc", "xsens", "apdm", "sto"});
        if (const auto sensor = doc.optional(n, "sensor")) spec.sensor = doc.get_string(*sensor, where + ".sensor");
      }
      const fs::path relative = doc.get_string(path_node, where);
      resolved = root / relative;
      spec.display = display_path(root, relative);
      require_study_file(doc, path_node, resolved, spec.display,
                         fmt::format("{}: {} file not found: {}", trial_what, key, spec.display));
      if (spec.format.empty()) spec.format = detect_format(resolved, spec.display);
    };
    FileSpec femur_spec, tibia_spec, markers_spec;
    file("imu_femur", source.imu_femur, femur_spec);
    file("imu_tibia", source.imu_tibia, tibia_spec);
    if (optical) {
      file("markers", source.markers, markers_spec);
    } else {
      if (const auto m = doc.optional(t, "markers"))
        doc.fail(*m, fmt::format("{}: markers: a study without a specimen has no use for markers (the CT landmarks "
                                 "and pin markers of specimen.yaml define the anatomical frames); give `specimen`, or "
                                 "leave the markers out for a marker-free study",
                                 trial_what));
      if (const auto sy = doc.optional(t, "sync"))
        doc.fail(*sy, fmt::format("{}: sync: synchronises markers with the IMUs; a marker-free study has none",
                                  trial_what));
    }
    const std::string& femur_display = femur_spec.display;
    const std::string& markers_display = markers_spec.display;
    SyncSpec sync =
        doc.optional(t, "sync") ? parse_sync(doc, t["sync"], trial_what + ": sync") : study_sync;
    if (!optical && sync.mode != SyncMode::hardware)
      doc.fail(top["sync"], "sync: synchronises markers with the IMUs; a marker-free study has none");
    if (optical && sync.mode != SyncMode::hardware && markers_spec.format == "csv")
      doc.fail(t, fmt::format("{}: sync: {} needs a marker recording with its own time base (C3D or TRC); a "
                              "study CSV is synchronised by its rows",
                              trial_what, sync.mode == SyncMode::offset ? "offset_s" : "estimate"));

    TrialInventory inventory;
    int reader_implausible_markers = 0;  // cluster-marker samples a lab file's reader found implausible
    // An IMU file of the study format is read as its table; one of another format as the reader's recording,
    // converted once both are read (two such files are paired first: formats/imu_pairing.h).
    std::optional<ImuTable> femur_recording, tibia_recording;
    const auto read_imu = [&](const fs::path& path, const FileSpec& spec, const char* role,
                              std::optional<ImuTable>& recording) {
      FileInventory entry{role, spec.display, spec.format, study.sample_rate_hz, 0.0, "gyr, acc", 0, {}};
      if (spec.format == "csv") {
        CsvTable table;
        if (std::optional<CsvPrefetch::Imu> read = prefetch.take_imu(path, spec.display)) {
          table = std::move(read->table);
          entry.gaps = read->gaps;
        } else {
          table = read_imu_csv(path, spec.display, study.sample_rate_hz, loaded.limits, &entry.gaps);
        }
        entry.duration_s = static_cast<double>(table.rows) / study.sample_rate_hz;
        inventory.files.push_back(entry);
        return table;
      }
      RecordingRequest request{path, spec.display, spec.format, spec.sensor, study.sample_rate_hz};
      recording = read_imu_recording(request);
      const ImuTable& imu = *recording;
      entry.rate_hz = imu.rate_hz;
      entry.duration_s = imu.rate_hz > 0.0 ? static_cast<double>(imu.samples()) / imu.rate_hz : 0.0;
      entry.contents = (imu.sensor.empty() ? std::string() : "sensor " + imu.sensor + ": ") +
                      (imu.gyr_rad_s.rows() ? "gyr" : "no gyr") + (imu.acc_m_s2.rows() ? ", acc" : ", no acc") +
                      (imu.global_from_sensor.empty() ? "" : ", orientation") +
                      (imu.rate_source.empty() ? "" : "; rate from " + imu.rate_source);
      entry.gaps = imu.dropped_samples;
      entry.warnings = imu.warnings;
      inventory.files.push_back(entry);
      return CsvTable{};
    };
    CsvTable femur = read_imu(source.imu_femur, femur_spec, "imu_femur", femur_recording);
    CsvTable tibia = read_imu(source.imu_tibia, tibia_spec, "imu_tibia", tibia_recording);
    if (femur_recording && tibia_recording) {
      // Two files of another format: the same instants by their shared sample counter where both carry one (an
      // Xsens export per sensor), the trial starting at their first common sample.
      const ImuPairing pairing = pair_imu_recordings(*femur_recording, *tibia_recording);
      if (pairing.samples == 0)
        doc.fail(t, fmt::format("{}: {} and {} have no sample in common ({})", trial_what, tibia_spec.display,
                                femur_spec.display, describe(pairing, *femur_recording)));
      inventory.imu_pairing = describe(pairing, *femur_recording);
      inventory.imu_leading_samples_dropped = pairing.femur_first + pairing.tibia_first;
      if (pairing.femur_first > 0 || pairing.tibia_first > 0) {
        femur_recording = imu_samples(*femur_recording, pairing.femur_first, pairing.samples);
        tibia_recording = imu_samples(*tibia_recording, pairing.tibia_first, pairing.samples);
      }
    }
    if (femur_recording)
      femur = imu_as_study_table(*femur_recording, study.sample_rate_hz, loaded.limits.rate_tolerance);
    if (tibia_recording)
      tibia = imu_as_study_table(*tibia_recording, study.sample_rate_hz, loaded.limits.rate_tolerance);
    femur_recording.reset();
    tibia_recording.reset();
    MarkerColumns columns;
    CsvTable markers;
    if (!optical) {
      // no markers: the trial is its IMU recordings
    } else if (markers_spec.format == "csv") {
      if (std::optional<CsvPrefetch::Markers> read = prefetch.take_markers(source.markers, markers_display)) {
        markers = std::move(read->table);
        columns = std::move(read->columns);
      } else {
        markers = read_marker_csv(source.markers, markers_display, marker_names, specimen_display, study.sample_rate_hz,
                                  loaded.limits.rate_tolerance, columns);
      }
      inventory.files.push_back({"markers", markers_display, "csv", study.sample_rate_hz,
                                 static_cast<double>(markers.rows) / study.sample_rate_hz,
                                 fmt::format("{} cluster markers", marker_names.size()), 0, {}});
    } else {
      std::vector<double> imu_time(femur.rows);
      for (std::size_t r = 0; r < femur.rows; ++r) imu_time[r] = femur.at(r, 0);
      const MarkerTable recording =
          read_marker_recording(RecordingRequest{source.markers, markers_display, markers_spec.format, "", 0.0});
      {
        FileInventory entry{"markers", markers_display, markers_spec.format, recording.rate_hz, 0.0, "", 0, {}};
        entry.duration_s = recording.rate_hz > 0.0 ? static_cast<double>(recording.frames()) / recording.rate_hz : 0.0;
        for (int label : cluster_label_indices(recording, marker_names, file_labels))
          entry.gaps += recording.gap_frames[static_cast<std::size_t>(label)];
        entry.contents = fmt::format("{} cluster markers of {} labels, units {}", marker_names.size(),
                                    recording.labels.size(), recording.units.empty() ? "?" : recording.units);
        entry.warnings = recording.warnings;
        inventory.files.push_back(entry);
      }
      // Coordinates the reader found beyond any capture volume (formats/marker_table.h) are judged by the study's
      // own limits.on_implausible, like every other implausible value: an error by default, else counted gaps.
      if (!recording.implausible_frames.empty()) {
        long implausible = 0;
        for (int label : cluster_label_indices(recording, marker_names, file_labels))
          implausible += recording.implausible_frames[static_cast<std::size_t>(label)];
        if (implausible > 0 && loaded.limits.on_implausible == OnImplausible::error)
          throw InputError(markers_display, 0,
                           fmt::format("{}: {} cluster-marker samples with a coordinate beyond {:g} m, the first at {}: "
                                       "not a position (a corrupt value, or a wrong scale or unit); set "
                                       "limits.on_implausible: gap to read them as gaps",
                                       trial_what, implausible, kMaxPlausibleMarkerCoordinateM,
                                       recording.first_implausible));
        reader_implausible_markers = static_cast<int>(implausible);
      }
      if (sync.mode == SyncMode::estimate) {
        // The gyroscopes in rad/s, an implausible sample unknown (whether it later is an error or a gap).
        const auto gyroscope = [&](const CsvTable& imu, const FileSpec& spec) {
          const double factor = spec.format == "csv" ? gyr_factor : 1.0;
          Series3 g(static_cast<Eigen::Index>(imu.rows), 3);
          for (std::size_t r = 0; r < imu.rows; ++r)
            for (int k = 0; k < 3; ++k) {
              const double v = factor * imu.at(r, static_cast<std::size_t>(1 + k));
              g(static_cast<Eigen::Index>(r), k) = std::abs(v) <= loaded.limits.gyroscope_rad_s ? v : kNaN;
            }
          return g;
        };
        const std::size_t n = std::min(femur.rows, tibia.rows);
        Series3 femur_gyr = gyroscope(femur, femur_spec).topRows(static_cast<Eigen::Index>(n));
        Series3 tibia_gyr = gyroscope(tibia, tibia_spec).topRows(static_cast<Eigen::Index>(n));
        const Eigen::VectorXd imu_time_s =
            Eigen::Map<const Eigen::VectorXd>(imu_time.data(), static_cast<Eigen::Index>(n));
        const ClockOffsetResult estimated =
            estimate_marker_clock_offset(recording, study.specimen, file_labels, femur_gyr, tibia_gyr, imu_time_s,
                                         loaded.pipeline.tracking, sync.estimate);
        if (!estimated.found)
          doc.fail(doc.optional(t, "sync") ? t["sync"] : t,
                   fmt::format("{}: sync: estimate: {} ({})", trial_what, estimated.problem, markers_display));
        sync.offset_s = estimated.offset_s;
        inventory.sync_peak_correlation = estimated.peak_correlation;
        inventory.sync_second_peak_correlation = estimated.second_peak_correlation;
      }
      markers = markers_as_study_table(recording, marker_names, file_labels, sync, imu_time, study.sample_rate_hz,
                                       loaded.limits.rate_tolerance);
      columns.names = marker_names;
      for (std::size_t m = 0; m < marker_names.size(); ++m) {
        const int c = static_cast<int>(1 + 3 * m);
        columns.column.push_back({c, c + 1, c + 2});
      }
    }
    // Files of other formats need not end together (an Xsens export per sensor): the trial is their common span.
    const bool foreign =
        femur_spec.format != "csv" || tibia_spec.format != "csv" || (optical && markers_spec.format != "csv");
    if (foreign) {
      const std::size_t common = optical ? std::min({femur.rows, tibia.rows, markers.rows}) : std::min(femur.rows, tibia.rows);
      inventory.trimmed_samples =
          static_cast<int>((optical ? std::max({femur.rows, tibia.rows, markers.rows}) : std::max(femur.rows, tibia.rows)) -
                           common);
      for (CsvTable* table : {&femur, &tibia, &markers}) {
        if (table == &markers && !optical) continue;
        table->rows = common;
        table->values.resize(common * table->stored);
      }
    }
    const double femur_gyr = femur_spec.format == "csv" ? gyr_factor : 1.0;
    const double femur_acc = femur_spec.format == "csv" ? acc_factor : 1.0;
    const double tibia_gyr = tibia_spec.format == "csv" ? gyr_factor : 1.0;
    const double tibia_acc = tibia_spec.format == "csv" ? acc_factor : 1.0;
    const double markers_to_m = markers_spec.format == "csv" ? marker_factor : 1.0;
    const PlausibilityLimits& lim = loaded.limits;
    for (auto [imu, g, a] : {std::tuple{&femur, femur_gyr, femur_acc}, std::tuple{&tibia, tibia_gyr, tibia_acc}}) {
      inventory.implausible_imu_samples +=
          check_range(*imu, {{1, 2, 3}}, g, lim.gyroscope_rad_s, lim, "angular rate", "rad/s", "gyroscope_deg_s",
                      lim.gyroscope_rad_s / kDegToRad, "deg/s");
      inventory.implausible_imu_samples +=
          check_range(*imu, {{4, 5, 6}}, a, lim.accelerometer_m_s2, lim, "acceleration", "m/s^2", "accelerometer_g",
                      lim.accelerometer_m_s2 / kStandardGravity_m_s2, "g");
    }
    if (optical)
      inventory.implausible_marker_samples = reader_implausible_markers +
                                             check_range(markers, columns.column, markers_to_m, lim.marker_m, lim,
                                                         "marker coordinate", "m", "markers_m", lim.marker_m, "m");
    inventory.formats =
        femur_spec.format + ", " + tibia_spec.format + ", " + (optical ? markers_spec.format : std::string("none"));
    inventory.sync_mode = sync.mode == SyncMode::hardware ? "hardware"
                          : sync.mode == SyncMode::offset ? "offset"
                                                          : "estimate";
    inventory.sync_offset_s = sync.offset_s;
    inventory.sync = sync.mode == SyncMode::hardware ? "hardware"
                     : sync.mode == SyncMode::offset
                         ? fmt::format("offset {} s (markers resampled)", sync.offset_s)
                         : fmt::format("estimated offset {:.4f} s (correlation peak {:.3f}, next {:.3f}; markers "
                                       "resampled)",
                                       sync.offset_s, inventory.sync_peak_correlation,
                                       inventory.sync_second_peak_correlation);
    if (femur.rows == 0) throw InputError(femur_display, 2, trial_what + ": no data rows after the header");
    check_synchronised(femur, tibia, study.sample_rate_hz, info.id);
    if (optical) check_synchronised(femur, markers, study.sample_rate_hz, info.id);
    if (static_cast<long>(femur.rows) < samples_needed)
      doc.fail(t, fmt::format("{}: {} samples, but windows need offset + count x length = {} + {} x {} = {} samples",
                              trial_what, femur.rows, w.offset, w.count, w.length, samples_needed));
    if (w.placement == WindowPlacement::starts) {
      const auto it = w.starts.find(info.id);
      if (it == w.starts.end())
        doc.fail(*window_starts_node, fmt::format("windows.starts: no first samples for trial {}", info.id));
      const long last = static_cast<long>(it->second.back()) + w.length;
      if (static_cast<long>(femur.rows) < last)
        doc.fail((*window_starts_node)[info.id],
                 fmt::format("windows.starts.{}: the window from sample {} needs {} samples, the trial has {}", info.id,
                             it->second.back(), last, femur.rows));
    }

    // Each table is freed as soon as its arrays are filled, so that at most one file is held twice.
    const std::size_t samples = femur.rows;
    trial.imu_femur = to_imu(femur, femur_gyr, femur_acc);
    femur = {};
    trial.imu_tibia = to_imu(tibia, tibia_gyr, tibia_acc);
    tibia = {};
    for (const auto& [imu, display] : {std::pair{&trial.imu_femur, &femur_display},
                                       std::pair{&trial.imu_tibia, static_cast<const std::string*>(&tibia_spec.display)}}) {
      const std::size_t b = imu == &trial.imu_femur ? 0 : 1;
      inventory.acc_median_m_s2[b] = median_acceleration_norm(imu->acc_m_s2);
      const GyroTiltRatio tilt_ratio = gyro_to_tilt_ratio(imu->gyr_rad_s, imu->acc_m_s2, study.sample_rate_hz);
      const GyroGravityFit gravity_fit = gyro_gravity_fit(imu->gyr_rad_s, imu->acc_m_s2, study.sample_rate_hz);
      inventory.gyro_tilt_ratio[b] = tilt_ratio.ratio;
      inventory.gyro_gravity_misfit[b] = gravity_fit.misfit;
      inventory.gyro_gravity_misfit_reversed[b] = gravity_fit.misfit_reversed;
      const std::string problem = gravity_problem(imu->acc_m_s2);
      if (!problem.empty())
        throw InputError(*display, 0,
                         fmt::format("{}: {}; units.accelerometer in study.yaml, or the file's own", trial_what,
                                     problem));
      const std::string gyro = gyro_gravity_problem(tilt_ratio, gravity_fit);
      if (!gyro.empty())
        throw InputError(*display, 0,
                         fmt::format("{}: {}; units.gyroscope in study.yaml, or the file's own", trial_what, gyro));
    }
    if (optical) trial.markers = to_markers(markers, columns, markers_to_m, inventory.markers);
    markers = {};
    if (optical)
      for (const auto& [bone, cluster] : {std::pair{"femur", &study.specimen.femur.cluster},
                                          std::pair{"tibia", &study.specimen.tibia.cluster}}) {
        const std::optional<double> fit_m = median_cluster_fit_m(trial.markers, *cluster);
        if (fit_m) inventory.cluster_fit_mm[std::string_view(bone) == "femur" ? 0 : 1] = *fit_m * 1e3;
        if (fit_m && !(*fit_m <= lim.cluster_fit_m)) {
          std::vector<std::string> names;
          for (const NamedPoint& p : *cluster) names.push_back(p.name);
          throw InputError(markers_display, 0,
                           fmt::format("{}: the {} cluster ({}) fits the pin coordinates of {} with a median RMS "
                                       "residual of {:.3g} mm, more than the {:g} mm a rigid pin cluster allows "
                                       "(limits.cluster_fit_mm): check the markers' unit (units.markers; a recording "
                                       "in metres read as mm fits as a shrunken cluster), the marker labels "
                                       "(marker_names), and that {} is this specimen's CT",
                                       trial_what, bone, joined(names), specimen_display, *fit_m * 1e3,
                                       lim.cluster_fit_m * 1e3, specimen_display));
        }
        if (fit_m) {
          if (const std::optional<Relabelling> better = better_labelling(trial.markers, *cluster, *fit_m)) {
            std::string labelled, pins;
            for (std::size_t pin = 0; pin < cluster->size(); ++pin)
              if (better->order[pin] != pin) {
                labelled += (labelled.empty() ? "" : ", ") + (*cluster)[pin].name;
                pins += (pins.empty() ? "" : ", ") + (*cluster)[better->order[pin]].name;
              }
            const std::string pairs = fmt::format("the markers labelled {} on the pins of {}", labelled, pins);
            throw InputError(markers_display, 0,
                             fmt::format("{}: the {} cluster's markers fit the pin coordinates of {} {:.3g} times "
                                         "better relabelled ({}: median RMS residual {:.3g} mm, against {:.3g} mm as "
                                         "labelled): the labels of the pins in {} or of the markers in the file are "
                                         "swapped (the bone's pose would be off by a rotation the residual hides)",
                                         trial_what, bone, specimen_display, *fit_m / better->fit_m, pairs,
                                         better->fit_m * 1e3, *fit_m * 1e3, specimen_display));
          }
        }
      }
    inventory.samples = static_cast<int>(samples);
    inventory.duration_s = static_cast<double>(samples) / study.sample_rate_hz;

    study.trials.push_back(std::move(trial));
    loaded.sources.push_back(std::move(source));
    loaded.inventory.push_back(std::move(inventory));
  }
  if (window_starts_node)
    for (const auto& entry : *window_starts_node)
      if (!id_lines.count(entry.first.Scalar()))
        doc.fail(entry.first, fmt::format("windows.starts: no trial has the id '{}'", entry.first.Scalar()));
  return loaded;
}

}  // namespace

Specimen read_specimen(const fs::path& specimen_yaml, const std::string& display_name) {
  const YamlDocument doc = YamlDocument::load(specimen_yaml, display_name);
  return read_specimen_document(doc, nullptr, PlausibilityLimits{}.specimen_m);
}

Specimen parse_specimen(const std::string& text, const std::string& file) {
  return read_specimen_document(YamlDocument::parse(text, file), nullptr, PlausibilityLimits{}.specimen_m);
}

LoadedStudy read_study(const fs::path& study_yaml) {
  return read_study_document(YamlDocument::load(study_yaml), study_yaml);
}

LoadedStudy parse_study(const std::string& text, const fs::path& study_yaml) {
  return read_study_document(YamlDocument::parse(text, study_yaml.string()), study_yaml);
}

}  // namespace imualign
