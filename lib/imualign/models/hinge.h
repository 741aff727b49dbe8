#pragma once
// Hinge joint model of the knee (Seel et al. 2012), two implementations compared in Weygers et al. 2021:
//   Eq. (2)  e_t = ||omega_T x j_T|| - ||omega_F x j_F||                       (1 residual per sample)
//   Eq. (3)  e_t = (omega_T x j_T) - R_t (omega_F x j_F),  R_t = tibia_sensor_from_femur_sensor   (3 per sample)
// Axes are parametrised in spherical coordinates j = (cos phi cos theta, cos phi sin theta, sin phi),
// x = (theta_F, phi_F, theta_T, phi_T). The cost is 1/2 sum e_t^2.
// Optional accelerometer term (accelerometer_weight > 0; off by default, the paper's models): the residuals of
// hinge_accelerometer.h are added to the cost and the joint positions r_F, r_T estimated with the axes.
#include <optional>
#include <string>

#include "imualign/core/series.h"
#include "imualign/models/hinge_accelerometer.h"

namespace imualign {

enum class HingeSolver { gauss_newton, nlopt };

struct HingeOptions {
  HingeSolver solver =
      HingeSolver::gauss_newton;      ///< gauss_newton (analytic Jacobian) or nlopt (LBFGS on the same cost)
  int max_iterations = 100;           ///< cap on Gauss-Newton iterations per start
  double relative_tolerance = 1e-10;  ///< stop when the cost decreases by less than this fraction of itself
  double armijo_c1 = 1e-4;            ///< sufficient-decrease constant of the backtracking line search
  int max_backtracks = 30;            ///< halvings of the step before the line search gives up
  double cross_guard = 1e-9;          ///< |omega x j| below this (rad/s) contributes a zero Jacobian row (Eq. 2)
  int multi_starts = 6;               ///< deterministic starting points (plus each start's sign flip)
  double min_rate_rad_s = 0.1;        ///< a window whose relative rate RMS is below this is not identifiable
  double distinct_minimum_deg = 1.0;  ///< two minima whose femur axes differ by more than this are distinct
  /// Identifiability (docs/models.md): at the best minimum, lambda_min / lambda_max of J^T J below this means a
  /// parameter direction the data hardly constrain (a bone held still, no relative rotation).
  double min_condition_ratio = 1e-4;
  /// Identifiability: sqrt(lambda_min(J^T J) / samples) (rad/s) below this also means not identifiable.
  double min_excitation_rad_s = 0.02;
  /// Eq. (2), Gauss-Newton, several starts: screen the starts on every k-th sample (k chosen so that at most this
  /// many remain), then refine the two best distinct minima on the full window (0: no screening).
  int screening_samples = 100;
  bool sign_flip = true;          ///< Eq. (3): re-run every start's minimum from (j_F, -j_T); Eq. (2) is flip-invariant
  bool data_driven_start = true;  ///< Eq. (3): first start from the principal relative-rate directions
  /// Eq. (3), Gauss-Newton: near a minimum, step with the cost's exact Hessian (sphere_quadratic.h), which converges
  /// quadratically also at the large-residual flipped-tibia minimum; false: plain Gauss-Newton throughout.
  bool exact_hessian = true;
  std::optional<Eigen::Vector3d> initial_axis_femur;  ///< extra first start (both initial axes must be given)
  std::optional<Eigen::Vector3d> initial_axis_tibia;
  /// w: weight of the accelerometer residuals (hinge_accelerometer.h) against the gyroscope ones; s/m (a ratio of
  /// residual noise levels, gyroscope rad/s over accelerometer m/s^2); 0 (default) disables the term.
  double accelerometer_weight = 0.0;
  /// With the accelerometer term: w from the data (docs/models.md, "Weighting"). Gyroscope and accelerometer
  /// residuals are two groups of unknown variance; their joint maximum-likelihood fit weights each by its inverse
  /// variance, i.e. w = sigma_g / sigma_a, estimated from the groups' residuals at the fit and refitted until w moves
  /// by less than 0.1 % (at most kMaxWeightUpdates refits). accelerometer_weight is the first w.
  bool accelerometer_variance_weighting = false;
  /// With the accelerometer term: joint_centre (default: projection and norm residuals at the estimated joint
  /// centre, which also gives the joint positions) or raw_projection (the projection residual on the raw readings,
  /// as Olsson, Kok, Seel & Halvorsen 2020's published code computes it; no joint positions).
  AccelerometerResiduals accelerometer_residuals = AccelerometerResiduals::joint_centre;
  void validate() const;
};

/// Refits of the variance weighting before it stops with the weight it has.
constexpr int kMaxWeightUpdates = 10;
/// The variance weighting stops once w moves by less than this fraction of itself.
constexpr double kWeightRelativeTolerance = 1e-3;

struct HingeResult {
  Eigen::Vector3d axis_femur_in_sensor = Eigen::Vector3d::UnitX();  ///< j_F, unit, in the femur sensor frame
  Eigen::Vector3d axis_tibia_in_sensor = Eigen::Vector3d::UnitX();  ///< j_T, unit, in the tibia sensor frame
  /// With the accelerometer term: the point of the hinge axis closest to both sensor origins (Seel et al. 2012),
  /// in the femur / tibia sensor frame, m; empty without the term or when it was not estimated.
  std::optional<Eigen::Vector3d> joint_femur_in_sensor;
  std::optional<Eigen::Vector3d> joint_tibia_in_sensor;
  bool converged = false;
  bool identifiable = false;
  std::string termination;
  int iterations = 0;         ///< iterations of the winning start
  double final_cost = 0.0;    ///< 1/2 sum e^2
  double residual_rms = 0.0;  ///< rad/s
  int samples_used = 0;
  double second_minimum_cost = 0.0;             ///< lowest cost among distinct minima other than the best (NaN if none)
  double second_minimum_angle_deg = 0.0;        ///< angle between best and second femur axes (NaN if none)
  double second_minimum_tibia_angle_deg = 0.0;  ///< same for the tibia axes (Eq. 3: signed pair; NaN if none)
  int distinct_minima = 0;                      ///< distinct converged minima found over all starts
  int starts = 0;                               ///< starts run (including sign flips)
  double condition_ratio = 0.0;                 ///< lambda_min / lambda_max of J^T J at the estimate
  double excitation_rad_s = 0.0;                ///< sqrt(lambda_min(J^T J) / samples) at the estimate
  /// J^T J at the estimate in the tangent angles (a_F, b_F, a_T, b_T) (rad) of the charts chart_at(j_F),
  /// chart_at(j_T) (sphere_chart.h): sigma^2 times its inverse is the tangent-angle covariance (zero for a window
  /// without motion).
  Eigen::Matrix4d normal_matrix = Eigen::Matrix4d::Zero();
  int residual_rows = 0;  ///< residuals in the cost: samples (Eq. 2) or 3 per sample (Eq. 3)
  /// The accelerometer weight w of the estimate, s/m: accelerometer_weight, or the variance weighting's last w;
  /// 0 without the term, and in a window without motion (the term is not fitted there).
  double accelerometer_weight = 0.0;
  int weight_updates = 0;  ///< refits of the variance weighting (0 without it)
};

/// Inputs of every estimator below: at least one sample, femur and tibia of the same length, every gyroscope
/// component finite and within core/physical_limits.h's range (+-4000 deg/s), R_t unit quaternions; otherwise an
/// InputError naming the series (a window without motion is a result, identifiable false, not an error).
///
/// Paper Eq. (2): no relative orientation needed.
HingeResult estimate_hinge_norm(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                const HingeOptions& options = {});

/// Paper Eq. (3): with the relative orientation R_t = tibia_sensor_from_femur_sensor at each sample.
HingeResult estimate_hinge_rotation(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                    const RotationSeries& tibia_sensor_from_femur_sensor,
                                    const HingeOptions& options = {});

/// Eq. (2) plus the accelerometer term (with options.accelerometer_weight == 0: estimate_hinge_norm, acc unused).
/// The accelerometer's projection residual pairs the axis signs; the reported axes keep Eq. (2)'s canonical signs.
HingeResult estimate_hinge_norm(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                const HingeAccelerometers& acc, const HingeOptions& options);

/// Eq. (3) plus the accelerometer term (with options.accelerometer_weight == 0: estimate_hinge_rotation).
HingeResult estimate_hinge_rotation(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                    const RotationSeries& tibia_sensor_from_femur_sensor,
                                    const HingeAccelerometers& acc, const HingeOptions& options);

/// Residuals and Jacobian (rows per sample: 1 for Eq. 2, 3 for Eq. 3) at x = (theta_F, phi_F, theta_T, phi_T):
/// exposed for the central-difference tests.
void hinge_norm_residuals(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                          const Eigen::Vector4d& x, Eigen::VectorXd& residuals, Eigen::MatrixXd* jacobian,
                          double cross_guard = 1e-9);
void hinge_rotation_residuals(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                              const RotationSeries& tibia_sensor_from_femur_sensor, const Eigen::Vector4d& x,
                              Eigen::VectorXd& residuals, Eigen::MatrixXd* jacobian);

}  // namespace imualign
