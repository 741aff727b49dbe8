#pragma once
// Two-degree-of-freedom knee (beyond the paper; the 2-DoF joint constraint of Laidig, Mueller & Seel 2017, i.e.
// Weygers et al. 2021 Eq. (4) without its floating-axis term): flexion about a femur-fixed axis l (S_F) and axial
// rotation about a tibia-fixed axis k (S_T), negligible ab/adduction, so the relative rate lies in
// span{l, R k} and
//   e_t = omega_r,t . n_t,  n_t = (l x R_t k) / |l x R_t k|,  omega_r,t = -omega_F + R_t omega_T,
// with R_t = R^{S_F S_T} (femur_sensor_from_tibia_sensor, the inverse of the pipeline's relative orientation).
// (l, k) minimise 1/2 sum e_t^2 by Gauss-Newton over local sphere charts (gauss_newton.h). e is invariant to
// flipping l or k alone, so starts are drawn on the pair of upper hemispheres.
#include <optional>
#include <string>

#include "imualign/core/series.h"

namespace imualign {

enum class Knee2DofSolver {
  gauss_newton,  ///< multi-start Gauss-Newton (analytic Jacobian)
  nlopt_global,  ///< NLopt GN_DIRECT_L over both hemispheres, then the same Gauss-Newton from its best point
};

struct Knee2DofOptions {
  Knee2DofSolver solver = Knee2DofSolver::gauss_newton;  ///< solver; default gauss_newton
  int max_iterations = 100;                              ///< Gauss-Newton iteration cap per start; 100
  double relative_tolerance = 1e-10;  ///< stop when the (predicted) decrease is below this fraction of the cost
  double armijo_c1 = 1e-4;            ///< sufficient-decrease constant of the line search; 1e-4
  int max_backtracks = 30;            ///< step halvings before the line search gives up; 30
  int multi_starts = 2;               ///< quasi-random hemisphere-pair starts besides the data-driven one; 2
  bool data_driven_start = true;      ///< first start: the batch two-axes directions (PCA of omega_r, remainder)
  /// Starts are screened on every k-th sample (at most this many remain), the best two refined on the window;
  /// 0: every start on the full window; 100
  int screening_samples = 100;
  /// Samples with |l x R_t k| (the sine of the angle between l and R_t k) below this have no defined n_t and
  /// contribute neither residual nor Jacobian row; -; 1e-6
  double parallel_guard = 1e-6;
  double min_rate_rad_s = 0.1;        ///< a window with relative rate RMS below this is not identifiable; rad/s
  double distinct_minimum_deg = 1.0;  ///< minima whose l or k differ by more than this are distinct; deg; 1
  /// Per axis: lambda_min of that axis' information (Schur complement of J^T J) over lambda_max(J^T J) below this
  /// means the axis is not identifiable (pure flexion leaves k free, no flexion leaves l free); 1e-4
  double min_condition_ratio = 1e-4;
  double min_excitation_rad_s = 0.02;  ///< per axis: sqrt(lambda_min / samples) below this: not identifiable; rad/s
  int global_max_evaluations = 3000;   ///< nlopt_global: cost evaluations of the DIRECT pass; 3000
  std::optional<Eigen::Vector3d> initial_axis_femur;  ///< extra first start l (both initial axes must be given)
  std::optional<Eigen::Vector3d> initial_axis_tibia;  ///< extra first start k
  void validate() const;
};

struct Knee2DofResult {
  Eigen::Vector3d axis_femur_in_sensor = Eigen::Vector3d::UnitX();  ///< l, unit, femur sensor frame
  Eigen::Vector3d axis_tibia_in_sensor = Eigen::Vector3d::UnitZ();  ///< k, unit, tibia sensor frame
  bool converged = false;
  bool identifiable = false;             ///< both axes
  bool femur_axis_identifiable = false;  ///< l (pure hinge motion identifies l only)
  bool tibia_axis_identifiable = false;  ///< k (no flexion identifies k only)
  std::string termination;
  int iterations = 0;         ///< Gauss-Newton iterations of the winning run (nlopt_global: + DIRECT evaluations)
  double final_cost = 0.0;    ///< 1/2 sum e^2, rad^2/s^2
  double residual_rms = 0.0;  ///< sqrt(2 final_cost / samples_used), rad/s
  int samples_used = 0;
  int distinct_minima = 0;
  double second_minimum_cost = 0.0;             ///< NaN when there is one minimum
  double second_minimum_angle_deg = 0.0;        ///< l of the second minimum to l (sign-free); NaN if none
  double second_minimum_tibia_angle_deg = 0.0;  ///< the same for k
  int starts = 0;
  double femur_condition_ratio = 0.0;   ///< lambda_min(information of l) / lambda_max(J^T J)
  double tibia_condition_ratio = 0.0;   ///< the same for k
  double femur_excitation_rad_s = 0.0;  ///< sqrt(lambda_min(information of l) / samples)
  double tibia_excitation_rad_s = 0.0;
  /// J^T J at the estimate in the tangent angles (a_l, b_l, a_k, b_k) (rad) of the charts chart_at(l), chart_at(k)
  /// (sphere_chart.h): sigma^2 times its inverse is the tangent-angle covariance.
  Eigen::Matrix4d normal_matrix = Eigen::Matrix4d::Zero();
};

/// Throws InputError on an empty window, lengths that differ, a gyroscope component not finite or beyond
/// core/physical_limits.h's +-4000 deg/s, or an R_t that is not a unit quaternion.
Knee2DofResult estimate_knee_2dof(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                  const RotationSeries& tibia_sensor_from_femur_sensor,
                                  const Knee2DofOptions& options = {});

/// Residuals e_t and the analytic Jacobian (N x 4) at x = (theta_l, phi_l, theta_k, phi_k), global spherical
/// coordinates: a direct per-sample implementation, independent of the solver's, for the central-difference tests.
void knee_2dof_residuals(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                         const RotationSeries& tibia_sensor_from_femur_sensor, const Eigen::Vector4d& x,
                         Eigen::VectorXd& residuals, Eigen::MatrixXd* jacobian, double parallel_guard = 1e-6);

/// The solver's linearisation at (l, k): returns 1/2 sum e^2 and fills J^T J, J^T e with J w.r.t. the tangent
/// angles of chart_at(l), chart_at(k) (sphere_chart.h).
double knee_2dof_normal_equations(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                  const RotationSeries& tibia_sensor_from_femur_sensor, const Eigen::Vector3d& l,
                                  const Eigen::Vector3d& k, Eigen::Matrix4d& jtj, Eigen::Vector4d& jte,
                                  double parallel_guard = 1e-6);

}  // namespace imualign
