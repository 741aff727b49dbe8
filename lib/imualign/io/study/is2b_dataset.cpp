#include "imualign/io/study/is2b_dataset.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <iterator>
#include <map>
#include <optional>
#include <tuple>

#include "imualign/core/error.h"
#include "imualign/geometry/anatomical_frame.h"
#include "imualign/geometry/joint_angles.h"
#include "imualign/io/study/study_reader.h"
#include "imualign/io/study/study_writer.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;

constexpr const char* kCtFemurLandmarks[] = {"FHC", "FMCC", "FLCC"};
constexpr const char* kCtTibiaLandmarks[] = {"TMCC", "TLCC", "TAC"};

std::string relative_name(const fs::path& root, const fs::path& file) {
  return fs::relative(file, root).generic_string();
}

/// Study marker name of the IS2B pin marker O<k> of a bone: F<k> / T<k> (unique over both bones, as required).
std::string study_marker_name(Bone bone, const std::string& is2b_name) {
  return (bone == Bone::femur ? "F" : "T") + is2b_name.substr(1);
}

void check_landmarks(const Is2bCt& ct, const Is2bCtBone& bone, const char* bone_name, const char* const (&names)[3]) {
  for (const char* n : names) {
    const bool found =
        std::any_of(bone.landmarks.begin(), bone.landmarks.end(), [&](const NamedPoint& p) { return p.name == n; });
    if (!found)
      throw InputError(ct.source, 0,
                       fmt::format("CT.{}.a.{}: missing landmark (required: {}, {}, {})", bone_name, n, names[0],
                                   names[1], names[2]));
  }
}

AngleDifference difference(const std::vector<double>& d) {
  AngleDifference a;
  if (d.empty()) return a;
  double sum = 0.0, sum2 = 0.0;
  for (double v : d) {
    sum += v;
    sum2 += v * v;
    a.max_abs_deg = std::max(a.max_abs_deg, std::abs(v));
  }
  a.mean_deg = sum / static_cast<double>(d.size());
  a.rms_deg = std::sqrt(sum2 / static_cast<double>(d.size()));
  return a;
}

std::string num7(double v) {
  return std::isnan(v) ? std::string() : fmt::format("{:.7g}", v);
}

/// Cluster frame of the companion script from three markers: x = unit(O2 - O1), z = unit(x x (O3 - O1)), y = z x x;
/// returns ct_from_cluster (columns x, y, z).
Eigen::Matrix3d cluster_frame(const Eigen::Vector3d& o1, const Eigen::Vector3d& o2, const Eigen::Vector3d& o3) {
  const Eigen::Vector3d x = (o2 - o1).normalized();
  const Eigen::Vector3d z = x.cross(o3 - o1).normalized();
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = z.cross(x);
  r.col(2) = z;
  return r;
}

Eigen::Vector4d wxyz(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  return {q.w(), q.x(), q.y(), q.z()};
}

}  // namespace

Is2bDataset read_is2b_dataset(const fs::path& dataset_dir, const Is2bOptions& options) {
  std::error_code ec;
  if (!fs::is_directory(dataset_dir, ec))
    throw InputError(dataset_dir.string(), 0, "IS2B dataset folder not found (expected a folder of .mat files)");
  std::vector<fs::path> mats;
  auto scan = [&](const fs::path& dir) {
    std::vector<fs::path> sub;
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
      if (e.is_directory(ec)) {
        sub.push_back(e.path());
      } else if (e.path().extension() == ".mat") {
        mats.push_back(e.path());
      }
    }
    return sub;
  };
  for (const fs::path& sub : scan(dataset_dir)) scan(sub);
  std::sort(mats.begin(), mats.end());

  Is2bDataset d;
  d.root = dataset_dir;
  std::optional<fs::path> ct, align;
  std::vector<fs::path> trials;
  for (const fs::path& p : mats) {
    const std::string name = p.filename().string();
    std::optional<fs::path>* slot = name == "ct.mat" ? &ct : name == "align.mat" ? &align : nullptr;
    if (slot) {
      if (*slot)
        throw InputError(relative_name(dataset_dir, p), 0,
                         fmt::format("a second {} (the first is {}); expected exactly one", name,
                                     relative_name(dataset_dir, **slot)));
      *slot = p;
      continue;
    }
    try {
      (void)parse_is2b_trial_name(name);
    } catch (const InputError& e) {
      throw InputError(relative_name(dataset_dir, p), 0,
                       e.message() +
                           "; import reads a folder holding only plane-movement trials, ct.mat and "
                           "align.mat");
    }
    trials.push_back(p);
  }
  if (!ct) throw InputError(dataset_dir.string(), 0, "no ct.mat in the dataset folder or its subfolders");
  if (!align) throw InputError(dataset_dir.string(), 0, "no align.mat in the dataset folder or its subfolders");
  if (trials.empty())
    throw InputError(dataset_dir.string(), 0, "no trial file <plane>_<duration>_<excitation>_<rom>.mat found");
  d.ct = read_is2b_ct(*ct, relative_name(dataset_dir, *ct));
  d.align = read_is2b_align(*align, relative_name(dataset_dir, *align));
  check_landmarks(d.ct, d.ct.femur, "femur", kCtFemurLandmarks);
  check_landmarks(d.ct, d.ct.tibia, "tibia", kCtTibiaLandmarks);
  std::map<std::string, std::string> stems;
  for (const fs::path& p : trials) {
    Is2bTrial t = read_is2b_trial(p, options, relative_name(dataset_dir, p));
    if (auto [it, fresh] = stems.emplace(t.name.stem, t.source); !fresh)
      throw InputError(t.source, 0, fmt::format("trial {} appears twice (also {})", t.name.stem, it->second));
    d.trials.push_back(std::move(t));
  }
  std::stable_sort(d.trials.begin(), d.trials.end(), [](const Is2bTrial& a, const Is2bTrial& b) {
    return std::make_tuple(a.name.plane, a.name.excitation, a.name.rom_deg, a.name.duration_s) <
           std::make_tuple(b.name.plane, b.name.excitation, b.name.rom_deg, b.name.duration_s);
  });
  for (const Is2bTrial& t : d.trials)
    if (t.sample_rate_hz != d.trials.front().sample_rate_hz)
      throw InputError(t.source, 0,
                       fmt::format("imu.femur.fs: {} Hz, but {} has {} Hz; a study has one sample rate",
                                   t.sample_rate_hz, d.trials.front().source, d.trials.front().sample_rate_hz));
  return d;
}

Study study_from_is2b(const Is2bDataset& d, const Is2bImportOptions& options) {
  Study s;
  s.name = options.name.empty() ? fs::absolute(d.root).lexically_normal().filename().string() : options.name;
  if (s.name.empty()) s.name = "is2b";
  s.sample_rate_hz = d.trials.front().sample_rate_hz;
  s.windows = options.windows;
  s.specimen.side = options.side;
  const std::pair<Bone, const Is2bCtBone*> bones[] = {{Bone::femur, &d.ct.femur}, {Bone::tibia, &d.ct.tibia}};
  for (const auto& [bone, ct_bone] : bones) {
    BoneSpecimen& b = bone == Bone::femur ? s.specimen.femur : s.specimen.tibia;
    b.landmarks = ct_bone->landmarks;
    for (const NamedPoint& p : ct_bone->markers)
      b.cluster.push_back({study_marker_name(bone, p.name), p.position_in_ct});
  }
  for (const Is2bTrial& t : d.trials) {
    Trial trial;
    trial.info = {t.name.stem, t.name.plane, t.name.excitation, static_cast<double>(t.name.rom_deg)};
    const Eigen::Index n = t.samples;
    // The same expression as the phantom's time base, so both routes give identical time columns.
    const Eigen::VectorXd time = Eigen::VectorXd::LinSpaced(n, 0.0, static_cast<double>(n - 1)) / t.sample_rate_hz;
    trial.imu_femur = {time, t.femur_imu.gyr_rad_s, t.femur_imu.acc_m_s2};
    trial.imu_tibia = {time, t.tibia_imu.gyr_rad_s, t.tibia_imu.acc_m_s2};
    trial.markers.time_s = time;
    const std::pair<Bone, const Is2bBoneTrajectories*> trajs[] = {{Bone::femur, &t.femur_traj},
                                                                  {Bone::tibia, &t.tibia_traj}};
    for (const auto& [bone, traj] : trajs) {
      const Is2bCtBone& ct_bone = bone == Bone::femur ? d.ct.femur : d.ct.tibia;
      for (const NamedPoint& p : ct_bone.markers) {
        const bool tracked = std::any_of(traj->markers.begin(), traj->markers.end(),
                                         [&](const Is2bTrajectory& m) { return m.name == p.name; });
        if (!tracked)
          throw InputError(t.source, 0,
                           fmt::format("traj.{}.o.{}: missing field, but {} CT.{}.o has this pin marker",
                                       to_string(bone), p.name, d.ct.source, to_string(bone)));
      }
      for (const Is2bTrajectory& m : traj->markers) {
        trial.markers.names.push_back(study_marker_name(bone, m.name));
        trial.markers.positions_in_lab.push_back(m.position_m);
      }
    }
    s.trials.push_back(std::move(trial));
  }
  return s;
}

std::vector<Is2bKinematicsComparison> compare_reference_kinematics(const Is2bDataset& d, const Study& study,
                                                                   const TrackingOptions& tracking) {
  const AnatomicalFrames frames = anatomical_frames(study.specimen);
  const Eigen::Matrix3d femur_anat_from_ct = frames.femur_anat_from_ct.linear();
  const Eigen::Matrix3d tibia_anat_from_ct = frames.tibia_anat_from_ct.linear();
  std::vector<Is2bKinematicsComparison> out;
  for (std::size_t k = 0; k < study.trials.size(); ++k) {
    const Trial& trial = study.trials[k];
    const Is2bTrial& t = d.trials[k];
    const ClusterTrack femur = track_cluster(trial.markers, study.specimen.femur.cluster, tracking);
    const ClusterTrack tibia = track_cluster(trial.markers, study.specimen.tibia.cluster, tracking);
    std::vector<double> flex, rot, abd;
    for (Eigen::Index i = 0; i < t.samples; ++i) {
      const auto u = static_cast<std::size_t>(i);
      if (!femur.valid[u] || !tibia.valid[u]) continue;
      const double ref[3] = {t.kin.flexion_deg[i], t.kin.rotation_deg[i], t.kin.abduction_deg[i]};
      if (!std::isfinite(ref[0]) || !std::isfinite(ref[1]) || !std::isfinite(ref[2])) continue;
      // femur_anat_from_tibia_anat = femur_anat_from_ct * lab_from_femur_ct^T * lab_from_tibia_ct * tibia_ct_from_anat
      const Eigen::Matrix3d r = femur_anat_from_ct * femur.lab_from_ct_rotation[u].toRotationMatrix().transpose() *
                                tibia.lab_from_ct_rotation[u].toRotationMatrix() * tibia_anat_from_ct.transpose();
      const KneeAnglesDeg a = grood_suntay_angles(r, study.specimen.side);
      flex.push_back(ref[0] - a.flexion_deg);
      rot.push_back(ref[1] + a.internal_rotation_deg);
      abd.push_back(ref[2] + a.adduction_deg);
    }
    Is2bKinematicsComparison c;
    c.trial = trial.info.id;
    c.samples = t.samples;
    c.compared = static_cast<long>(flex.size());
    c.flexion = difference(flex);
    c.rotation = difference(rot);
    c.abduction = difference(abd);
    out.push_back(c);
  }
  return out;
}

std::string reference_kinematics_csv_text(const Is2bTrial& t) {
  fmt::memory_buffer b;
  fmt::format_to(std::back_inserter(b), "time_s,flexion_deg,rotation_deg,abduction_deg\n");
  const Eigen::VectorXd time =
      Eigen::VectorXd::LinSpaced(t.samples, 0.0, static_cast<double>(t.samples - 1)) / t.sample_rate_hz;
  for (Eigen::Index i = 0; i < t.samples; ++i)
    fmt::format_to(std::back_inserter(b), "{},{},{},{}\n", num7(time[i]), num7(t.kin.flexion_deg[i]),
                   num7(t.kin.rotation_deg[i]), num7(t.kin.abduction_deg[i]));
  return fmt::to_string(b);
}

std::string is2b_import_report_text(const Is2bDataset& d, const Is2bImportSummary& s) {
  std::string r;
  r += "# IS2B import report\n\n";
  r +=
      fmt::format("Dataset `{}`: {} trials, {} Hz, specimen side {} (given on the command line; not in the files).\n\n",
                  d.root.string(), d.trials.size(), s.study.sample_rate_hz, to_string(s.study.specimen.side));
  r += "## Reference kinematics against imualign's Grood & Suntay angles\n\n";
  r += "Difference = dataset `kin` - imualign, degrees, over the samples where both clusters are tracked and the "
       "reference is finite. imualign: clusters tracked by rigid registration of the ct.mat pin markers, anatomical "
       "frames from the ct.mat landmarks (docs/frames-and-alignment.md), angles by geometry/joint_angles.h; "
       "rotation compared as external (= -internal), abduction as -adduction.\n\n";
  r += "| trial | samples | compared | flexion RMS | flexion mean | rotation RMS | rotation mean | abduction RMS | "
       "abduction mean |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const Is2bKinematicsComparison& c : s.comparison)
    r += fmt::format("| {} | {} | {} | {:.4g} | {:.4g} | {:.4g} | {:.4g} | {:.4g} | {:.4g} |\n", c.trial, c.samples,
                     c.compared, c.flexion.rms_deg, c.flexion.mean_deg, c.rotation.rms_deg, c.rotation.mean_deg,
                     c.abduction.rms_deg, c.abduction.mean_deg);
  r += "\n## align.mat\n\n";
  r += fmt::format(
      "align.femur = [{:.6f}, {:.6f}, {:.6f}, {:.6f}], align.tibia = [{:.6f}, {:.6f}, {:.6f}, {:.6f}] "
      "(w, x, y, z). Kept for reference; imualign estimates its own sensor-to-cluster alignment.\n",
      d.align.femur_wxyz[0], d.align.femur_wxyz[1], d.align.femur_wxyz[2], d.align.femur_wxyz[3], d.align.tibia_wxyz[0],
      d.align.tibia_wxyz[1], d.align.tibia_wxyz[2], d.align.tibia_wxyz[3]);
  r += "\n## Notes\n\n";
  r += "- Pin markers: CT/traj `femur.o.O<k>` are study markers `F<k>`, `tibia.o.O<k>` are `T<k>`.\n";
  for (const Is2bTrial& t : d.trials)
    if (t.kin.third_angle_field == "adduction")
      r += fmt::format("- {}: kin.adduction read as abduction = -adduction\n", t.source);
  for (const std::string& w : s.warnings) r += "- " + w + "\n";
  return r;
}

Is2bImportSummary import_is2b(const fs::path& dataset_dir, const fs::path& out, const Is2bImportOptions& options,
                              const Is2bOptions& reader) {
  const Is2bDataset d = read_is2b_dataset(dataset_dir, reader);
  Is2bImportSummary s;
  s.study = study_from_is2b(d, options);
  for (const Is2bTrial& t : d.trials)
    for (const std::string& w : t.warnings) s.warnings.push_back(t.source + ": " + w);
  s.comparison = compare_reference_kinematics(d, s.study, options.tracking);
  std::vector<std::pair<std::string, std::string>> files;
  files.emplace_back("study.yaml",
                     study_yaml_text(s.study, {fmt::format("imported from the IS2B dataset {} by imualign import is2b",
                                                           dataset_dir.string()),
                                               "reference kinematics: trials/<id>/reference_kinematics.csv; "
                                               "comparison: import-report.md"}));
  files.emplace_back("specimen.yaml", specimen_yaml_text(s.study.specimen));
  for (std::size_t k = 0; k < s.study.trials.size(); ++k) {
    const Trial& t = s.study.trials[k];
    const std::string dir = "trials/" + t.info.id + "/";
    files.emplace_back(dir + "imu_femur.csv", imu_csv_text(t.imu_femur));
    files.emplace_back(dir + "imu_tibia.csv", imu_csv_text(t.imu_tibia));
    files.emplace_back(dir + "markers.csv", markers_csv_text(t.markers));
    files.emplace_back(dir + "reference_kinematics.csv", reference_kinematics_csv_text(d.trials[k]));
  }
  files.emplace_back("import-report.md", is2b_import_report_text(d, s));
  // Staged, then read back as `imualign run` will read it: a study that would not run is not written.
  write_folder_atomically(
      out,
      [&](const fs::path& staging) {
        for (const auto& [relative, content] : files) {
          std::ofstream f(staging / relative, std::ios::binary);
          if (!f) {
            fs::create_directories((staging / relative).parent_path());
            f.open(staging / relative, std::ios::binary);
          }
          f << content;
          if (!f) throw RuntimeFailure(fmt::format("{}: cannot write {}", out.string(), relative));
        }
        try {
          (void)read_study(staging / "study.yaml");
        } catch (const InputError& e) {
          const std::string where =
              e.file().empty() ? std::string() : fs::path(e.file()).lexically_relative(staging).generic_string();
          throw InputError(dataset_dir.string(), 0,
                           fmt::format("the imported study would not validate ({}{}): {}", where,
                                       e.line() > 0 ? fmt::format(":{}", e.line()) : std::string(), e.message()));
        }
      },
      options.replace_existing, "study.yaml");
  return s;
}

void write_is2b_phantom(const PhantomStudy& phantom, const fs::path& folder, MatVersion version,
                        bool replace_existing) {
  const PhantomConfig& config = phantom.truth.config;
  const std::uint64_t seed = phantom.truth.seed;
  const Study& study = phantom.study;
  const PhantomSpecimenModel model = phantom_specimen(config, seed);
  const double duration = config.trial_duration_s;
  require(duration == std::round(duration) && duration >= 1.0,
          "simulate --layout is2b: the trial duration must be a whole number of seconds (it is in the file name)");

  // ct.mat: the specimen as written (CT noise included), pin markers renamed O1.. in cluster order.
  Is2bCt ct;
  const std::pair<const BoneSpecimen*, Is2bCtBone*> ct_bones[] = {{&study.specimen.femur, &ct.femur},
                                                                  {&study.specimen.tibia, &ct.tibia}};
  for (const auto& [src, dst] : ct_bones) {
    dst->landmarks = src->landmarks;
    for (std::size_t k = 0; k < src->cluster.size(); ++k)
      dst->markers.push_back({fmt::format("O{}", k + 1), src->cluster[k].position_in_ct});
  }
  // align.mat: cluster_from_sensor of each bone, the cluster frame built as in the companion script.
  Is2bAlign align;
  auto cluster_from_sensor = [](const Is2bCtBone& b, const Eigen::Quaterniond& ct_from_sensor) {
    const Eigen::Matrix3d ct_from_cluster =
        cluster_frame(b.markers[0].position_in_ct, b.markers[1].position_in_ct, b.markers[2].position_in_ct);
    return wxyz(Eigen::Quaterniond(ct_from_cluster.transpose() * ct_from_sensor.toRotationMatrix()));
  };
  align.femur_wxyz = cluster_from_sensor(ct.femur, phantom.truth.femur.ct_from_sensor);
  align.tibia_wxyz = cluster_from_sensor(ct.tibia, phantom.truth.tibia.ct_from_sensor);

  auto fill = [&](const fs::path& staging) {
    write_is2b_ct(staging / "ct.mat", ct, version);
    write_is2b_align(staging / "align.mat", align, version);
    for (std::size_t k = 0; k < study.trials.size(); ++k) {
      const Trial& trial = study.trials[k];
      const TrialInfo& info = trial.info;
      require(info.rom_deg == std::round(info.rom_deg),
              "simulate --layout is2b: rom_deg must be whole degrees (it is in the file name)");
      const PhantomTrialMotion motion = phantom_trial_motion(config, model, seed, static_cast<int>(k));
      const Eigen::Index n = trial.imu_femur.time_s.size();
      Is2bTrial t;
      t.name = {
          is2b_trial_stem(info.plane, static_cast<int>(duration), info.excitation, static_cast<int>(info.rom_deg)),
          info.plane, static_cast<int>(duration), info.excitation, static_cast<int>(info.rom_deg)};
      t.samples = n;
      t.sample_rate_hz = study.sample_rate_hz;
      t.femur_imu = {study.sample_rate_hz, trial.imu_femur.gyr_rad_s, trial.imu_femur.acc_m_s2};
      t.tibia_imu = {study.sample_rate_hz, trial.imu_tibia.gyr_rad_s, trial.imu_tibia.acc_m_s2};
      std::size_t index = 0;
      for (const auto& [bone_specimen, traj] :
           {std::pair{&study.specimen.femur, &t.femur_traj}, std::pair{&study.specimen.tibia, &t.tibia_traj}}) {
        for (std::size_t m = 0; m < bone_specimen->cluster.size(); ++m, ++index)
          traj->markers.push_back({fmt::format("O{}", m + 1), trial.markers.positions_in_lab[index]});
        for (const NamedPoint& p : bone_specimen->landmarks) traj->landmarks.push_back({p.name, Series3(n, 3)});
      }
      t.kin.flexion_deg.resize(n);
      t.kin.rotation_deg.resize(n);
      t.kin.abduction_deg.resize(n);
      t.kin.third_angle_field = "abduction";
      Is2bKinFrames frames;
      for (Series3* s :
           {&frames.femur_i, &frames.femur_j, &frames.femur_k, &frames.tibia_i, &frames.tibia_j, &frames.tibia_k})
        s->resize(n, 3);
      for (Eigen::Index i = 0; i < n; ++i) {
        const PhantomState state = motion.evaluate(trial.imu_femur.time_s[i]);
        for (std::size_t m = 0; m < study.specimen.femur.landmarks.size(); ++m)
          t.femur_traj.landmarks[m].position_m.row(i) =
              (state.lab_from_femur_ct * study.specimen.femur.landmarks[m].position_in_ct).transpose();
        for (std::size_t m = 0; m < study.specimen.tibia.landmarks.size(); ++m)
          t.tibia_traj.landmarks[m].position_m.row(i) =
              (state.lab_from_tibia_ct * study.specimen.tibia.landmarks[m].position_in_ct).transpose();
        // Truth: Grood & Suntay angles of the noise-free anatomical frames.
        const Eigen::Matrix3d lab_from_femur_anat =
            state.lab_from_femur_ct.linear() * model.femur.ct_from_anat.linear();
        const Eigen::Matrix3d lab_from_tibia_anat =
            state.lab_from_tibia_ct.linear() * model.tibia.ct_from_anat.linear();
        const KneeAnglesDeg a =
            grood_suntay_angles(lab_from_femur_anat.transpose() * lab_from_tibia_anat, study.specimen.side);
        t.kin.flexion_deg[i] = a.flexion_deg;
        t.kin.rotation_deg[i] = -a.internal_rotation_deg;
        t.kin.abduction_deg[i] = -a.adduction_deg;
        frames.femur_i.row(i) = lab_from_femur_anat.col(0).transpose();
        frames.femur_j.row(i) = lab_from_femur_anat.col(1).transpose();
        frames.femur_k.row(i) = lab_from_femur_anat.col(2).transpose();
        frames.tibia_i.row(i) = lab_from_tibia_anat.col(0).transpose();
        frames.tibia_j.row(i) = lab_from_tibia_anat.col(1).transpose();
        frames.tibia_k.row(i) = lab_from_tibia_anat.col(2).transpose();
      }
      write_is2b_trial(staging / (t.name.stem + ".mat"), t, &frames, version);
    }
    std::ofstream truth(staging / "truth.yaml", std::ios::binary);
    truth << truth_yaml_text(phantom.truth);
    if (!truth) throw RuntimeFailure(fmt::format("{}: cannot write truth.yaml", folder.string()));
  };
  write_folder_atomically(folder, fill, replace_existing, "ct.mat");
}

}  // namespace imualign
