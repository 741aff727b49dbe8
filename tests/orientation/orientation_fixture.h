#pragma once
// Shared by the orientation tests: a least-squares drift rate, and the pure-hinge phantom trial whose two IMUs
// carry opposite gyroscope biases (so that their basic-VQF headings drift apart).
#include <Eigen/Geometry>
#include <cmath>
#include <vector>

#include "imualign/orientation/vqf_basic.h"
#include "imualign/simulation/phantom.h"

namespace imualign::testing {

/// Least-squares slope of y (per second of t) times 60: a rate per minute in y's unit.
inline double slope_per_minute(const std::vector<double>& t, const std::vector<double>& y) {
  double mt = 0, my = 0;
  for (std::size_t i = 0; i < t.size(); ++i) mt += t[i], my += y[i];
  mt /= static_cast<double>(t.size());
  my /= static_cast<double>(t.size());
  double sty = 0, stt = 0;
  for (std::size_t i = 0; i < t.size(); ++i) sty += (t[i] - mt) * (y[i] - my), stt += (t[i] - mt) * (t[i] - mt);
  return sty / stt * 60.0;
}

/// One trial of the pure-hinge phantom (preset hinge, seed 4): its hinge axis in each sensor, and the basic-VQF
/// orientations of both IMUs with a bias of `bias_rad_s` on every axis, added to the femur's gyroscope and taken
/// from the tibia's.
struct BiasedHingeTrial {
  static constexpr std::uint64_t kSeed = 4;
  static constexpr double kRateHz = 100.0;
  PhantomConfig config = phantom_preset("hinge");
  int index;  ///< the trial's place in the design
  PhantomStudy study;  ///< that trial alone
  PhantomSpecimenModel specimen = phantom_specimen(config, kSeed);
  const Trial* trial = nullptr;
  PhantomTrialMotion motion;
  Eigen::Vector3d axis_in_femur_sensor, axis_in_tibia_sensor;  ///< the femur's flexion axis, and seen from the tibia
  VqfBasicResult femur, tibia;

  BiasedHingeTrial(const BiasedHingeTrial&) = delete;  // `motion` refers to `specimen`
  BiasedHingeTrial& operator=(const BiasedHingeTrial&) = delete;
  BiasedHingeTrial(int design_index, double bias_rad_s)
      : index(design_index),
        study(simulate_phantom(config, kSeed,
                               [this](const TrialInfo& t) {
                                 return t.id == phantom_trial_design(config)[static_cast<std::size_t>(index)].id;
                               })),
        trial(&study.study.trials.front()),
        motion(phantom_trial_motion(config, specimen, kSeed, design_index)) {
    const PhantomState s0 = motion.evaluate(0.0);
    axis_in_femur_sensor = study.truth.femur.axis_in_sensor;
    axis_in_tibia_sensor = s0.tibia_sensor.lab_from_body.transpose() * s0.femur_sensor.lab_from_body *
                           axis_in_femur_sensor;
    const Series3 femur_gyr = trial->imu_femur.gyr_rad_s.rowwise() + Eigen::RowVector3d::Constant(bias_rad_s);
    const Series3 tibia_gyr = trial->imu_tibia.gyr_rad_s.rowwise() - Eigen::RowVector3d::Constant(bias_rad_s);
    femur = estimate_orientation_vqf_basic(femur_gyr, trial->imu_femur.acc_m_s2, kRateHz);
    tibia = estimate_orientation_vqf_basic(tibia_gyr, trial->imu_tibia.acc_m_s2, kRateHz);
  }
};

}  // namespace imualign::testing
