#pragma once
// A 1-sigma angular uncertainty for each axis of a least-squares axis model (hinge_norm, hinge_rotation, knee_2dof;
// docs/models.md, "Uncertainty and trust"). With residual variance sigma^2 = 2 cost / (rows - 4) and the Gauss-Newton
// normal matrix J^T J in the tangent angles of the charts at the estimate (sphere_chart.h), the tangent-angle
// covariance is sigma^2 (J^T J)^-1. One axis' 2x2 block of it is sigma^2 S^-1, S the Schur complement of the other
// axis' block (gauss_newton.h, axis_information), and the axis' uncertainty is the RMS angle of that
// distribution, sqrt(trace(sigma^2 S^-1)). The residuals of a window are correlated in time, so this is the
// uncertainty under white residuals: a lower bound, which is why the trust thresholds are calibrated on it.
#include <Eigen/Core>

namespace imualign {

/// No axis is more uncertain than this: two undirected axes are never more than 90 deg apart, and an axis the data
/// do not constrain (a zero eigenvalue of S) gets this value.
constexpr double kMaxAxisSdDeg = 90.0;

/// sigma^2 = 2 cost / (rows - parameters), the residual variance of a least-squares fit with `rows` residuals
/// (NaN when rows <= parameters). Throws InputError for a negative cost.
double residual_variance(double cost, double rows, int parameters = 4);

/// The RMS angle (deg) of one axis' estimate: sqrt(sigma^2 trace(S^-1)), S the information of the femur axis
/// (parameters 0-1 of J^T J) or of the tibia axis (2-3) with the other axis free; capped at kMaxAxisSdDeg.
/// NaN when the variance is NaN; throws InputError for a negative one.
double axis_sd_deg(const Eigen::Matrix4d& normal_matrix, bool femur, double residual_variance);

}  // namespace imualign
