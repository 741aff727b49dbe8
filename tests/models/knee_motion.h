#pragma once
// Exact synthetic knee motion for the model tests: random sensor mountings, a random hinge axis, the femur moving
// through random 3D rotations and the tibia flexing about the hinge (optionally plus a secondary rotation about a
// tibia-fixed axis). Angular velocities and relative orientations are analytic, not differentiated numerically.
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

#include "imualign/core/series.h"
#include "imualign/geometry/rotation.h"
#include "support/matchers.h"

namespace imualign::testing {

struct KneeMotionSpec {
  int samples = 500;
  double rate_hz = 100.0;
  double femur_amplitude_rad = 0.8;      ///< amplitude of each femur rotation (0: femur held still)
  int femur_rotations = 3;               ///< femur rotations about fixed random axes composed (1: a planar femur)
  double flexion_amplitude_rad = 0.5;    ///< flexion amplitude about the hinge (0: no relative rotation)
  double secondary_amplitude_rad = 0.0;  ///< rotation about a tibia-fixed axis orthogonal to the hinge
  double noise_rad_s = 0.0;              ///< white gyroscope noise SD
  bool tibia_still = false;              ///< cancel the femur motion so the tibia frame stays fixed in the world
  /// Flexion only before this fraction of the window, the secondary rotation only after it (1: both throughout).
  double phase_split = 1.0;
};

struct KneeMotion {
  Series3 omega_femur_in_sensor;
  Series3 omega_tibia_in_sensor;
  RotationSeries tibia_sensor_from_femur_sensor;
  Eigen::Vector3d hinge_in_femur_sensor;      ///< j_F (signed: R_t j_F = j_T)
  Eigen::Vector3d hinge_in_tibia_sensor;      ///< j_T
  Eigen::Vector3d secondary_in_tibia_sensor;  ///< k^{S_T}
  Eigen::Quaterniond femur_bone_from_sensor;
  Eigen::Quaterniond tibia_bone_from_sensor;
};

// Rotation about a fixed unit axis e by alpha(t) = A sin(w t + p): body rate alpha'(t) e.
struct Sinusoid {
  double amplitude, frequency_rad_s, phase, offset = 0.0;
  double begin = -1e300, end = 1e300;  ///< active interval [begin, end); the angle is held outside it
  double angle(double t) const {
    return offset + amplitude * std::sin(frequency_rad_s * std::clamp(t, begin, end) + phase);
  }
  double rate(double t) const {
    return t < begin || t >= end ? 0.0 : amplitude * frequency_rad_s * std::cos(frequency_rad_s * t + phase);
  }
};

inline KneeMotion make_knee_motion(SeededRng& rng, const KneeMotionSpec& spec = {}) {
  KneeMotion m;
  m.femur_bone_from_sensor = rng.rotation();
  m.tibia_bone_from_sensor = rng.rotation();
  const Eigen::Vector3d hinge_in_femur_bone = rng.unit_vector();
  const Eigen::Quaterniond femur_from_tibia_at_zero = rng.rotation();  // Q0
  // Secondary axis k (tibia bone frame) chosen orthogonal to the hinge, as for a knee's long axis.
  const Eigen::Vector3d k_in_tibia_bone =
      femur_from_tibia_at_zero.conjugate() * any_orthogonal(hinge_in_femur_bone).normalized();

  Eigen::Vector3d femur_axes[3];
  Sinusoid femur_angles[3];
  for (int i = 0; i < 3; ++i) {
    femur_axes[i] = rng.unit_vector();
    femur_angles[i] = {i < spec.femur_rotations ? spec.femur_amplitude_rad : 0.0, rng.uniform(2.0, 7.0),
                       rng.uniform(0.0, 2.0 * kPi)};
  }
  Sinusoid flexion{spec.flexion_amplitude_rad, rng.uniform(3.0, 8.0), rng.uniform(0.0, 2.0 * kPi), 0.6};
  Sinusoid secondary{spec.secondary_amplitude_rad, rng.uniform(4.0, 11.0), rng.uniform(0.0, 2.0 * kPi)};
  if (spec.phase_split < 1.0) {
    flexion.end = secondary.begin = spec.phase_split * spec.samples / spec.rate_hz;
  }

  m.omega_femur_in_sensor.resize(spec.samples, 3);
  m.omega_tibia_in_sensor.resize(spec.samples, 3);
  m.tibia_sensor_from_femur_sensor.resize(static_cast<std::size_t>(spec.samples));
  for (int s = 0; s < spec.samples; ++s) {
    const double t = s / spec.rate_hz;
    // world_from_femur = R1 R2 R3; body rate of A B is B^T w(A) + w(B).
    Eigen::Quaterniond world_from_femur = Eigen::Quaterniond::Identity();
    Eigen::Vector3d omega_femur = Eigen::Vector3d::Zero();
    for (int i = 0; i < 3; ++i) {
      const Eigen::Quaterniond ri(Eigen::AngleAxisd(femur_angles[i].angle(t), femur_axes[i]));
      omega_femur = ri.conjugate() * omega_femur + femur_angles[i].rate(t) * femur_axes[i];
      world_from_femur = world_from_femur * ri;
    }
    // femur_from_tibia = Rot(hinge, q) Q0 Rot(k, r).
    const Eigen::Quaterniond flex(Eigen::AngleAxisd(flexion.angle(t), hinge_in_femur_bone));
    const Eigen::Quaterniond sec(Eigen::AngleAxisd(secondary.angle(t), k_in_tibia_bone));
    const Eigen::Quaterniond femur_from_tibia = flex * femur_from_tibia_at_zero * sec;
    Eigen::Vector3d omega_relative_in_femur =
        flexion.rate(t) * hinge_in_femur_bone + secondary.rate(t) * (flex * femur_from_tibia_at_zero * k_in_tibia_bone);
    if (spec.tibia_still) {
      // Make the tibia fixed in the world: the femur rotates by the inverse of the relative motion.
      world_from_femur = femur_from_tibia.conjugate();
      omega_femur = -omega_relative_in_femur;
    }
    const Eigen::Vector3d omega_tibia = femur_from_tibia.conjugate() * (omega_femur + omega_relative_in_femur);
    const Eigen::Quaterniond world_from_femur_sensor = world_from_femur * m.femur_bone_from_sensor;
    const Eigen::Quaterniond world_from_tibia_sensor = world_from_femur * femur_from_tibia * m.tibia_bone_from_sensor;
    m.omega_femur_in_sensor.row(s) = (m.femur_bone_from_sensor.conjugate() * omega_femur).transpose();
    m.omega_tibia_in_sensor.row(s) = (m.tibia_bone_from_sensor.conjugate() * omega_tibia).transpose();
    m.tibia_sensor_from_femur_sensor[static_cast<std::size_t>(s)] =
        (world_from_tibia_sensor.conjugate() * world_from_femur_sensor).normalized();
    if (spec.noise_rad_s > 0.0) {
      for (int c = 0; c < 3; ++c) {
        m.omega_femur_in_sensor(s, c) += rng.normal(spec.noise_rad_s);
        m.omega_tibia_in_sensor(s, c) += rng.normal(spec.noise_rad_s);
      }
    }
  }
  m.hinge_in_femur_sensor = m.femur_bone_from_sensor.conjugate() * hinge_in_femur_bone;
  m.hinge_in_tibia_sensor =
      m.tibia_bone_from_sensor.conjugate() * (femur_from_tibia_at_zero.conjugate() * hinge_in_femur_bone);
  m.secondary_in_tibia_sensor = m.tibia_bone_from_sensor.conjugate() * k_in_tibia_bone;
  return m;
}

/// The same motion with both sensor frames re-expressed: new_femur_sensor_from_femur_sensor = qf, likewise qt.
inline KneeMotion reexpress(const KneeMotion& m, const Eigen::Quaterniond& qf, const Eigen::Quaterniond& qt) {
  KneeMotion r = m;
  r.omega_femur_in_sensor = m.omega_femur_in_sensor * qf.toRotationMatrix().transpose();
  r.omega_tibia_in_sensor = m.omega_tibia_in_sensor * qt.toRotationMatrix().transpose();
  for (auto& q : r.tibia_sensor_from_femur_sensor) q = (qt * q * qf.conjugate()).normalized();
  r.hinge_in_femur_sensor = qf * m.hinge_in_femur_sensor;
  r.hinge_in_tibia_sensor = qt * m.hinge_in_tibia_sensor;
  r.secondary_in_tibia_sensor = qt * m.secondary_in_tibia_sensor;
  r.femur_bone_from_sensor = m.femur_bone_from_sensor * qf.conjugate();
  r.tibia_bone_from_sensor = m.tibia_bone_from_sensor * qt.conjugate();
  return r;
}

/// The rotation taking unit vector a onto unit vector b.
inline Eigen::Quaterniond rotation_taking(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return Eigen::Quaterniond::FromTwoVectors(a, b);
}

}  // namespace imualign::testing
