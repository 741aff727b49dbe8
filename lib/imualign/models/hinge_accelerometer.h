#pragma once
// Accelerometer constraints of a hinge joint (Seel et al. 2012, joint position; Olsson et al. 2019, weighted
// gyroscope and acceleration constraints), the optional term of the hinge models (hinge.h, docs/models.md).
// A point on the hinge axis is fixed in both bones, so its specific force seen by the two sensors differs only by a
// rotation about the axis. With r the joint position in the sensor frame (m, from the sensor origin to the joint
// centre), the joint-centre specific force is c = a + Gamma(r), Gamma(r) = omega x (omega x r) + omega_dot x r
// (rigid-body kinematics; the a - Gamma(r) is the same with r pointing from the joint to the sensor), and
// the two invariants of that rotation give two residuals per sample, both multiplied by the weight w (s/m, so that w e is in rad/s like Eq. 2/3):
//   e_p = w (j_F . c_F - j_T . c_T)        component along the axis (Olsson et al. 2019; needs paired axis signs)
//   e_n = w (|c_F| - |c_T|)                norm (Seel et al. 2012, joint position)
// Parameters x = (theta_F, phi_F, theta_T, phi_T, r_F, r_T) (spherical axes as in hinge.h, r in metres).
// The raw projection form (AccelerometerResiduals::raw_projection) is Olsson, Kok, Seel & Halvorsen 2020's
// residual as their published code computes it: e_p on the raw readings (c = a, no lever arm, no positions) and
// no norm residual, one row per sample; the r columns of its Jacobian are zero, so r stays at 0.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "imualign/core/series.h"
#include "imualign/models/gauss_newton.h"

namespace imualign {

/// Which accelerometer residuals (docs/models.md, "Accelerometer term").
enum class AccelerometerResiduals {
  joint_centre,    ///< e_p and e_n at the estimated joint centre, c = a + Gamma(r): 2 rows per sample
  raw_projection,  ///< e_p on the raw readings, c = a (Olsson et al. 2020's code): 1 row per sample, no r
};

/// Residual rows per sample of a form.
constexpr int accelerometer_rows_per_sample(AccelerometerResiduals form) {
  return form == AccelerometerResiduals::joint_centre ? 2 : 1;
}

/// Accelerometer data of one window, aligned sample by sample with the gyroscope series given to the hinge models.
struct HingeAccelerometers {
  Series3 acc_femur_in_sensor;          ///< specific force a_F, m/s^2
  Series3 acc_tibia_in_sensor;          ///< a_T, m/s^2
  Series3 omega_dot_femur_in_sensor;    ///< angular acceleration of the femur sensor, rad/s^2
  Series3 omega_dot_tibia_in_sensor;    ///< rad/s^2
};

/// Throws InputError unless every series of `acc` has the samples of the gyroscope series and is finite, and the
/// accelerometers lie within core/physical_limits.h's range (+-32 g).
void check_hinge_accelerometers(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                const HingeAccelerometers& acc);

/// Angular acceleration by central differences (one-sided at the ends) of a gyroscope series sampled at
/// sample_rate_hz; rad/s^2.
Series3 angular_acceleration(const Series3& omega_in_sensor, double sample_rate_hz);

/// The 10-vector (theta_F, phi_F, theta_T, phi_T, r_F, r_T).
using HingePositionParameters = Eigen::Matrix<double, 10, 1>;

/// Residuals (joint_centre: 2 per sample, e_p then e_n; raw_projection: e_p only) and Jacobian d e / d x at x,
/// weight w in s/m; exposed for the central-difference tests. |c| below norm_guard (m/s^2, free fall) gives a zero
/// norm row in the Jacobian.
void hinge_acceleration_residuals(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                  const HingeAccelerometers& acc, const HingePositionParameters& x, double weight,
                                  Eigen::VectorXd& residuals, Eigen::MatrixXd* jacobian, double norm_guard = 1e-9,
                                  AccelerometerResiduals form = AccelerometerResiduals::joint_centre);

/// Moves (r_F, r_T) along the axis to the point closest to both sensor origins (Seel et al. 2012): the joint
/// position is defined only up to a shift s along the axis, r_F + s j_F, r_T + s j_T with j_F, j_T the same physical
/// direction; s = -(r_F . j_F + r_T . j_T) / 2.
void shift_to_closest_point(const Eigen::Vector3d& axis_femur, const Eigen::Vector3d& axis_tibia,
                            Eigen::Vector3d& joint_femur, Eigen::Vector3d& joint_tibia);

/// One local solve of gyroscope cost + accelerometer cost over (axes, positions).
struct HingePositionRun {
  AxisPair axes;  ///< paired signs (the projection residual fixes them)
  Eigen::Vector3d joint_femur = Eigen::Vector3d::Zero();  ///< r_F, m, as the solver left it (not yet shifted)
  Eigen::Vector3d joint_tibia = Eigen::Vector3d::Zero();  ///< r_T, m
  double cost = 0.0;                                       ///< gyroscope solver cost + accelerometer cost
  Eigen::Matrix<double, 10, 10> jtj = Eigen::Matrix<double, 10, 10>::Zero();  ///< at the estimate, chart tangents
  bool converged = false;
  std::string termination;
  int iterations = 0;
};

/// Gauss-Newton over two sphere charts and the Euclidean block (r_F, r_T): the gyroscope problem supplies its
/// 4x4 linearisation (gauss_newton.h), the accelerometer residuals add theirs over all 10 parameters. The step is
/// the truncated pseudo-inverse (the shift along the axis is a null direction); the Armijo backtracking of
/// gauss_newton() (armijo_backtrack). `energy` sets the rounding floor of the stop rule.
HingePositionRun gauss_newton_with_accelerometers(const AxisPairProblem& gyro, const Series3& omega_femur_in_sensor,
                                                  const Series3& omega_tibia_in_sensor, const HingeAccelerometers& acc,
                                                  double weight, const AxisPair& start, double energy,
                                                  const GaussNewtonSettings& settings,
                                                  AccelerometerResiduals form = AccelerometerResiduals::joint_centre);

/// 1/2 sum e^2 of the accelerometer residuals at (axes, positions).
double hinge_acceleration_cost(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                               const HingeAccelerometers& acc, const AxisPair& axes, const Eigen::Vector3d& joint_femur,
                               const Eigen::Vector3d& joint_tibia, double weight,
                               AccelerometerResiduals form = AccelerometerResiduals::joint_centre);

}  // namespace imualign
