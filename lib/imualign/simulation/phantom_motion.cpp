#include "imualign/simulation/phantom_motion.h"

#include <cmath>
#include <string>

#include "imualign/core/error.h"
#include "imualign/geometry/rotation.h"
#include "imualign/simulation/phantom_random.h"

namespace imualign {
namespace {

// Pose, lab-frame angular velocity/acceleration and linear velocity/acceleration of a frame moved along a chain
// of elementary motions (forward kinematics with exact derivatives).
struct FrameState {
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();  // lab_from_frame
  Eigen::Vector3d position = Eigen::Vector3d::Zero();
  Eigen::Vector3d omega = Eigen::Vector3d::Zero();  // in lab
  Eigen::Vector3d alpha = Eigen::Vector3d::Zero();  // d omega / dt, in lab
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();
};

Eigen::Matrix3d elementary_rotation(int axis, double angle) {
  const auto [s, c] = fast_sincos(angle);
  Eigen::Matrix3d m;
  switch (axis) {
    case 0:
      m << 1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c;
      break;
    case 1:
      m << c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c;
      break;
    default:
      m << c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0;
      break;
  }
  return m;
}

// frame <- frame * (rotation, translation), both constant.
void apply_fixed(FrameState& s, const Eigen::Matrix3d& rotation, const Eigen::Vector3d& translation) {
  const Eigen::Vector3d r = s.rotation * translation;
  s.acceleration += s.alpha.cross(r) + s.omega.cross(s.omega.cross(r));
  s.velocity += s.omega.cross(r);
  s.position += r;
  s.rotation = s.rotation * rotation;
}
void apply_fixed(FrameState& s, const Eigen::Isometry3d& pose) {
  apply_fixed(s, pose.linear(), pose.translation());
}

// frame <- frame * Rot(e_axis, q(t)).
void apply_rotation(FrameState& s, int axis, const Jet& q) {
  const Eigen::Vector3d u = s.rotation.col(axis);
  s.alpha += u * q.dd + s.omega.cross(u * q.d);
  s.omega += u * q.d;
  s.rotation = s.rotation * elementary_rotation(axis, q.v);
}

// frame <- frame * Trans(e_axis * q(t)).
void apply_translation(FrameState& s, int axis, const Jet& q) {
  const Eigen::Vector3d u = s.rotation.col(axis);
  const Eigen::Vector3d r = u * q.v;
  s.acceleration += u * q.dd + 2.0 * s.omega.cross(u * q.d) + s.alpha.cross(r) + s.omega.cross(s.omega.cross(r));
  s.velocity += u * q.d + s.omega.cross(r);
  s.position += r;
}

BodyState body_state(const FrameState& s) {
  BodyState b;
  b.lab_from_body = s.rotation;
  b.position_in_lab = s.position;
  b.velocity_in_lab = s.velocity;
  b.acceleration_in_lab = s.acceleration;
  b.omega_in_body = s.rotation.transpose() * s.omega;
  b.specific_force_in_body = s.rotation.transpose() * (s.acceleration - kGravityInLab);
  return b;
}

Eigen::Isometry3d pose_of(const FrameState& s) {
  Eigen::Isometry3d p = Eigen::Isometry3d::Identity();
  p.linear() = s.rotation;
  p.translation() = s.position;
  return p;
}

// A signal of the motion clock as a jet in t.
Jet of_clock(const BandLimited& signal, const Jet& tau) {
  const Jet j = signal(tau.v);
  return compose(j.v, j.d, j.dd, tau);
}

double side_sign(Side side) {
  return side == Side::right ? 1.0 : -1.0;
}

// Flexion-coupled secondary rotations, rad (Wilson et al. 2000; Iwaki et al. 2000).
double internal_rotation_amplitude_rad(const KneeKinematics& k) {
  const double saturation = 1.0 - std::exp(-110.0 / k.internal_rotation_scale_deg);
  return rad_from_deg(k.internal_rotation_at_110_deg) / saturation;
}
double coupled_internal_rotation_rad(const KneeKinematics& k, double flexion_rad) {
  return internal_rotation_amplitude_rad(k) *
         (1.0 - std::exp(-flexion_rad / rad_from_deg(k.internal_rotation_scale_deg)));
}
double coupled_adduction_rad(const KneeKinematics& k, double flexion_rad) {
  return k.adduction_at_110_deg / 110.0 * flexion_rad;
}
double coupled_rollback_m(const KneeKinematics& k, double flexion_rad) {
  return k.rollback_at_110_m / rad_from_deg(110.0) * flexion_rad;
}

Eigen::Matrix3d femur_anat_from_mech(const KneeKinematics& k) {
  const Eigen::Vector3d x = Eigen::Vector3d(1.0, std::tan(rad_from_deg(k.femur_transverse_offset_deg)),
                                            std::tan(rad_from_deg(k.femur_frontal_offset_deg)))
                                .normalized();
  const Eigen::Vector3d z = (Eigen::Vector3d::UnitZ() - x.z() * x).normalized();
  Eigen::Matrix3d m;
  m << x, z.cross(x), z;
  return m;
}

Eigen::Matrix3d tibia_anat_from_mech(const KneeKinematics& k) {
  const Eigen::Vector3d z = Eigen::Vector3d(std::tan(rad_from_deg(k.tibia_frontal_offset_deg)),
                                            std::tan(rad_from_deg(k.tibia_sagittal_offset_deg)), 1.0)
                                .normalized();
  const Eigen::Vector3d x = (Eigen::Vector3d::UnitX() - z.x() * z).normalized();
  Eigen::Matrix3d m;
  m << x, z.cross(x), z;
  return m;
}

// Pin-marker pattern of a cluster (unit scale): a scalene-ish triangle and one marker out of its plane.
const Eigen::Vector3d kMarkerPattern[4] = {{1.0, 0.0, 0.0}, {-0.5, 0.866, 0.0}, {-0.5, -0.866, 0.0}, {0.15, 0.1, 0.85}};

// Condyle centres, shaft landmark, bone pin with cluster and IMU, in anatomical coordinates.
PhantomBoneModel make_bone(const PhantomGeometry& g, PhantomRandom& rng, Side side, Bone bone) {
  const bool femur = bone == Bone::femur;
  PhantomBoneModel m;
  m.length_m = rng.uniform(femur ? g.femur_length_m : g.tibia_length_m);
  const double width = rng.uniform(femur ? g.femur_condyle_width_m : g.tibia_condyle_width_m);
  const double tilt = rad_from_deg(rng.uniform(-g.condyle_line_tilt_max_deg, g.condyle_line_tilt_max_deg));
  // The medial condyle lies to the specimen's right (+I) on a left leg, to its left on a right leg.
  const double medial_x = side == Side::left ? 1.0 : -1.0;
  const Eigen::Vector3d medial = medial_x * 0.5 * width * Eigen::Vector3d(std::cos(tilt), 0.0, std::sin(tilt));
  if (femur) {
    m.landmarks_in_anat = {{"FHC", {0.0, 0.0, m.length_m}}, {"FMCC", medial}, {"FLCC", -medial}};
  } else {
    m.landmarks_in_anat = {{"TMCC", medial}, {"TLCC", -medial}, {"TAC", {0.0, 0.0, -m.length_m}}};
  }
  // Femur pin anterolateral on the distal shaft, tibia pin anteromedial on the proximal shaft.
  const double height = femur ? rng.uniform(g.femur_pin_height_m) : -rng.uniform(g.tibia_pin_height_m);
  const double around = rad_from_deg(rng.uniform(20.0, 70.0));
  const double outward_x = femur ? -medial_x : medial_x;
  const Eigen::Vector3d pin_dir(outward_x * std::cos(around), std::sin(around), 0.0);
  const Eigen::Vector3d pin_base(0.0, 0.0, height);
  const Eigen::Vector3d cluster_centre = pin_base + rng.uniform(g.cluster_distance_m) * pin_dir;
  const Eigen::Vector3d imu_centre = pin_base + rng.uniform(g.imu_distance_m) * pin_dir;
  const Eigen::Quaterniond cluster_rotation = rng.rotation();
  const std::string prefix = femur ? "F" : "T";
  for (int k = 0; k < g.markers_per_cluster; ++k) {
    Eigen::Vector3d jitter;
    for (int c = 0; c < 3; ++c) jitter[c] = rng.uniform(-g.marker_jitter_m, g.marker_jitter_m);
    m.cluster_in_anat.push_back({prefix + std::to_string(k + 1),
                                 cluster_centre + cluster_rotation * (g.cluster_size_m * kMarkerPattern[k] + jitter)});
  }
  m.anat_from_sensor = Eigen::Isometry3d::Identity();
  m.anat_from_sensor.linear() = rng.rotation().toRotationMatrix();
  m.anat_from_sensor.translation() = imu_centre;
  return m;
}

}  // namespace

PhantomSpecimenModel make_phantom_specimen(const PhantomConfig& config, std::uint64_t specimen_seed) {
  config.validate();
  PhantomRandom rng(specimen_seed);
  PhantomSpecimenModel s;
  s.side = config.side;
  s.femur = make_bone(config.geometry, rng, config.side, Bone::femur);
  s.tibia = make_bone(config.geometry, rng, config.side, Bone::tibia);
  s.femur.anat_from_mech = femur_anat_from_mech(config.knee);
  s.tibia.anat_from_mech = tibia_anat_from_mech(config.knee);
  s.joint_gap_m = rng.uniform(config.geometry.joint_gap_m);
  s.ct_flexion_deg = rng.uniform(config.geometry.ct_flexion_deg);
  // The CT frame is an arbitrary rigid pose; the tibia sits where the knee was at the scan.
  s.femur.ct_from_anat = Eigen::Isometry3d::Identity();
  s.femur.ct_from_anat.linear() = rng.rotation().toRotationMatrix();
  for (int c = 0; c < 3; ++c) s.femur.ct_from_anat.translation()[c] = rng.uniform(-0.2, 0.2);
  const double flexion = rad_from_deg(s.ct_flexion_deg);
  s.tibia.ct_from_anat =
      s.femur.ct_from_anat * femur_anat_from_tibia_anat(s, flexion, coupled_adduction_rad(config.knee, flexion),
                                                        coupled_internal_rotation_rad(config.knee, flexion),
                                                        coupled_rollback_m(config.knee, flexion));
  return s;
}

Eigen::Isometry3d femur_anat_from_tibia_anat(const PhantomSpecimenModel& specimen, double flexion_rad,
                                             double adduction_rad, double internal_rotation_rad, double rollback_m) {
  const double sign = side_sign(specimen.side);
  FrameState s;
  apply_fixed(s, specimen.femur.anat_from_mech, Eigen::Vector3d::Zero());
  apply_rotation(s, 0, {-flexion_rad, 0.0, 0.0});
  apply_rotation(s, 1, {sign * adduction_rad, 0.0, 0.0});
  apply_rotation(s, 2, {sign * internal_rotation_rad, 0.0, 0.0});
  apply_translation(s, 1, {rollback_m, 0.0, 0.0});
  apply_fixed(s, specimen.tibia.anat_from_mech.transpose(), Eigen::Vector3d(0.0, 0.0, -specimen.joint_gap_m));
  return pose_of(s);
}

PhantomTrialMotion::PhantomTrialMotion(const PhantomConfig& config, const PhantomSpecimenModel& specimen,
                                       const TrialInfo& info, std::uint64_t motion_seed)
    : specimen_(&specimen) {
  config.validate();
  require(info.rom_deg > 0.0 && info.rom_deg < 170.0, "phantom: rom_deg must be in (0, 170)");
  PhantomRandom rng(motion_seed);
  const KneeKinematics& k = config.knee;
  const LimbMotion& limb = config.limb;
  const ExcitationProfile& e = config.excitation;
  rom_rad_ = rad_from_deg(info.rom_deg);
  extension_rad_ = rad_from_deg(k.extension_deg);
  duration_s_ = config.trial_duration_s;
  sample_rate_hz_ = config.sample_rate_hz;
  clock_ = MotionClock(e.rest_s, e.ramp_s);

  std::vector<double> starts{0.0}, levels;
  switch (info.excitation) {
    case Excitation::slow:
      levels = {e.slow_rate_rad_s};
      break;
    case Excitation::fast:
      levels = {e.fast_rate_rad_s};
      break;
    case Excitation::mixed: {
      bool fast = rng.uniform() < 0.5;
      levels = {fast ? e.fast_rate_rad_s : e.slow_rate_rad_s};
      for (double at = rng.uniform(e.mixed_period_s); at < duration_s_; at += rng.uniform(e.mixed_period_s)) {
        fast = !fast;
        starts.push_back(at);
        levels.push_back(fast ? e.fast_rate_rad_s : e.slow_rate_rad_s);
      }
      break;
    }
  }
  levels_ = SmoothLevels(starts, levels, e.mixed_transition_s);
  modulation_ = BandLimited(rng, e.rate_modulation, e.modulation_band_hz);
  flexion_jitter_ = BandLimited(rng, rad_from_deg(k.flexion_jitter_rms_deg), k.secondary_band_hz);
  adduction_ = BandLimited(rng, rad_from_deg(k.adduction_rms_deg), k.secondary_band_hz);
  internal_rotation_ = BandLimited(rng, rad_from_deg(k.internal_rotation_rms_deg), k.secondary_band_hz);
  hip_flexion_ = BandLimited(rng, rad_from_deg(limb.hip_flexion_rms_deg), limb.band_hz);
  hip_abduction_ = BandLimited(rng, rad_from_deg(limb.hip_abduction_rms_deg), limb.band_hz);
  hip_rotation_ = BandLimited(rng, rad_from_deg(limb.hip_rotation_rms_deg), limb.band_hz);
  for (auto& b : hip_translation_) b = BandLimited(rng, limb.hip_translation_rms_m, limb.band_hz);
  internal_rotation_amplitude_rad_ = internal_rotation_amplitude_rad(k);
  internal_rotation_scale_rad_ = rad_from_deg(k.internal_rotation_scale_deg);
  adduction_per_flexion_ = k.adduction_at_110_deg / 110.0;
  rollback_per_flexion_m_ = k.rollback_at_110_m / rad_from_deg(110.0);
  hip_coupling_ = limb.hip_flexion_coupling;
  hip_flexion_offset_rad_ = rad_from_deg(rng.uniform(-15.0, 15.0));

  // Hip frame at neutral: columns are the femur anatomical axes I (flexion), J (anterior), K (superior) in the lab.
  // vertical: I horizontal, the limb swings in a vertical plane; horizontal: I vertical; mixed: starts vertical
  // and turns about K between the two.
  Eigen::Matrix3d plane;
  if (info.plane == MovementPlane::horizontal) {
    plane << Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(0, 1, 0), Eigen::Vector3d(-1, 0, 0);
  } else {
    plane << Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(-1, 0, 0);
  }
  const double tilt_dir = rng.uniform(0.0, 2.0 * kPi);
  const double tilt = rad_from_deg(rng.uniform(-limb.plane_tilt_max_deg, limb.plane_tilt_max_deg));
  const double yaw = rng.uniform(0.0, 2.0 * kPi);
  lab_from_hip_ = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(tilt, Eigen::Vector3d(std::cos(tilt_dir), std::sin(tilt_dir), 0.0)))
                      .toRotationMatrix() *
                  plane;
  hip_in_lab_ = Eigen::Vector3d(rng.uniform(-0.3, 0.3), rng.uniform(-0.3, 0.3), rng.uniform(0.8, 1.0));
  mixed_plane_ = info.plane == MovementPlane::mixed;
  plane_amplitude_rad_ = rad_from_deg(limb.mixed_plane_amplitude_deg);
  plane_omega_ = 2.0 * kPi / limb.mixed_plane_period_s;
  plane_phase_ = rng.uniform(0.0, 2.0 * kPi);

  // Phase-rate scale: the mean |omega| of both sensors over the trial meets the time-average of the target
  // levels. First guess from |omega| ~ |d flexion/dt| / 2 (both bones share the knee's rate), then fixed-point.
  const int samples = static_cast<int>(std::lround(duration_s_ * sample_rate_hz_));
  constexpr int kStride = 20;  // the rates are smooth: every 20th sample (0.2 s) gives the mean to ~1 %
  double target = 0.0;
  int counted = 0;
  for (int i = 0; i < samples; i += kStride, ++counted) target += levels_(clock_(i / sample_rate_hz_).v).v;
  target_rate_ = target / counted;
  modulation_level_ = levels_.mean(clock_(duration_s_).v);
  // Secant iteration on the (nearly linear) map scale -> mean rate; stops at 0.1 % of the target.
  double s0 = kPi / (0.5 * rom_rad_);
  rate_scale_ = s0;
  double m0 = mean_sensor_rate(kStride);
  rate_scale_ = m0 > 0.0 ? s0 * target_rate_ / m0 : s0;
  for (int it = 1; it < e.calibration_iterations && m0 > 0.0; ++it) {
    const double s1 = rate_scale_;
    const double m1 = mean_sensor_rate(kStride);
    if (std::abs(m1 - target_rate_) < 1e-3 * target_rate_ || m1 == m0) break;
    rate_scale_ = std::max(0.1 * s1, s1 + (target_rate_ - m1) * (s1 - s0) / (m1 - m0));
    s0 = s1;
    m0 = m1;
  }
}

double PhantomTrialMotion::mean_sensor_rate(int stride) const {
  const int samples = static_cast<int>(std::lround(duration_s_ * sample_rate_hz_));
  double sum = 0.0;
  int counted = 0;
  for (int i = 0; i < samples; i += stride, ++counted) {
    const PhantomState s = evaluate(i / sample_rate_hz_);
    sum += 0.5 * (s.femur_sensor.omega_in_body.norm() + s.tibia_sensor.omega_in_body.norm());
  }
  return sum / counted;
}

KneeAngles PhantomTrialMotion::knee_angles(const Jet& tau) const {
  // Flexion phase phi(tau) = scale * (integral of the level + modulation), flexion = ext + RoM (1 - cos phi) / 2.
  const Jet level = levels_(tau.v);
  const Jet modulation = modulation_(tau.v);
  const double phi = rate_scale_ * (levels_.integral(tau.v) + modulation_level_ * modulation_.integral(tau.v));
  const Jet phase = compose(phi, rate_scale_ * (level.v + modulation_level_ * modulation.v),
                            rate_scale_ * (level.d + modulation_level_ * modulation.d), tau);
  const double half = 0.5 * rom_rad_;
  const auto [s, c] = fast_sincos(phase.v);
  KneeAngles a;
  a.flexion = compose(extension_rad_ + half * (1.0 - c), half * s, half * c, phase) + of_clock(flexion_jitter_, tau);
  a.adduction = adduction_per_flexion_ * a.flexion + of_clock(adduction_, tau);
  const double e = std::exp(-a.flexion.v / internal_rotation_scale_rad_);
  const double amp = internal_rotation_amplitude_rad_;
  const double scale = internal_rotation_scale_rad_;
  a.internal_rotation = compose(amp * (1.0 - e), amp / scale * e, -amp / (scale * scale) * e, a.flexion) +
                        of_clock(internal_rotation_, tau);
  a.rollback = rollback_per_flexion_m_ * a.flexion;
  return a;
}

PhantomState PhantomTrialMotion::evaluate(double t_s) const {
  const PhantomSpecimenModel& sp = *specimen_;
  const Jet tau = clock_(t_s);
  PhantomState out;
  out.knee = knee_angles(tau);
  const KneeAngles& knee = out.knee;

  // Hip: a free hip centre moved by the physiotherapist, then the thigh's rotations about it.
  FrameState s;
  apply_fixed(s, Eigen::Matrix3d::Identity(), hip_in_lab_);
  for (int axis = 0; axis < 3; ++axis) apply_translation(s, axis, of_clock(hip_translation_[axis], tau));
  apply_fixed(s, lab_from_hip_, Eigen::Vector3d::Zero());
  if (mixed_plane_) {
    const auto [sin_arg, cos_arg] = fast_sincos(plane_omega_ * tau.v + plane_phase_);
    const double h = 0.5 * plane_amplitude_rad_;
    apply_rotation(
        s, 2, compose(h * (1.0 - cos_arg), h * plane_omega_ * sin_arg, h * plane_omega_ * plane_omega_ * cos_arg, tau));
  }
  const Jet hip_flexion = Jet{hip_flexion_offset_rad_ + hip_coupling_ * (knee.flexion.v - extension_rad_),
                              hip_coupling_ * knee.flexion.d, hip_coupling_ * knee.flexion.dd} +
                          of_clock(hip_flexion_, tau);
  apply_rotation(s, 0, hip_flexion);
  apply_rotation(s, 1, of_clock(hip_abduction_, tau));
  apply_rotation(s, 2, of_clock(hip_rotation_, tau));
  apply_fixed(s, Eigen::Matrix3d::Identity(), Eigen::Vector3d(0.0, 0.0, -sp.femur.length_m));
  const FrameState femur_anat = s;

  // Knee: Grood & Suntay JCS, flexion about the femur mechanical axis (negative about +I: the tibia moves
  // posteriorly), ab/adduction about the floating axis, axial rotation about the tibia mechanical axis.
  const double sign = side_sign(sp.side);
  apply_fixed(s, sp.femur.anat_from_mech, Eigen::Vector3d::Zero());
  apply_rotation(s, 0, -1.0 * knee.flexion);
  apply_rotation(s, 1, sign * knee.adduction);
  apply_rotation(s, 2, sign * knee.internal_rotation);
  apply_translation(s, 1, knee.rollback);
  apply_fixed(s, sp.tibia.anat_from_mech.transpose(), Eigen::Vector3d(0.0, 0.0, -sp.joint_gap_m));
  const FrameState tibia_anat = s;

  FrameState femur_sensor = femur_anat;
  apply_fixed(femur_sensor, sp.femur.anat_from_sensor);
  FrameState tibia_sensor = tibia_anat;
  apply_fixed(tibia_sensor, sp.tibia.anat_from_sensor);
  out.femur_sensor = body_state(femur_sensor);
  out.tibia_sensor = body_state(tibia_sensor);
  out.lab_from_femur_ct = pose_of(femur_anat) * sp.femur.ct_from_anat.inverse();
  out.lab_from_tibia_ct = pose_of(tibia_anat) * sp.tibia.ct_from_anat.inverse();
  return out;
}

}  // namespace imualign
