#pragma once
// Charts on the unit sphere for the least-squares axis models (hinge_norm, hinge_rotation, knee_2dof).
// Global spherical coordinates j = (cos phi cos theta, cos phi sin theta, sin phi) are singular at phi = +-pi/2,
// so the solvers work in a local chart re-centred at the current estimate:
//   j(a, b) = C * unit_from_spherical(a, b),  C = [j t1 t2] a rotation,
// (a, b) = (0, 0) is j, on the chart's equator, 90 deg from its poles at +-t2; (a, b) are tangent angles in rad.
#include <Eigen/Core>
#include <cmath>

#include "imualign/core/small_decompositions.h"
#include "imualign/geometry/rotation.h"

namespace imualign {

struct SphereChart {
  Eigen::Vector3d j;   ///< the chart centre, unit
  Eigen::Vector3d t1;  ///< d j / d a at the centre
  Eigen::Vector3d t2;  ///< d j / d b at the centre (t2 = j x t1)
};

inline SphereChart chart_at(const Eigen::Vector3d& j) {
  SphereChart c;
  c.j = j.normalized();
  c.t1 = any_orthogonal(c.j);
  c.t2 = c.j.cross(c.t1);
  return c;
}

/// The point (a, b) of the chart: a step along the tangent plane retracted onto the sphere.
inline Eigen::Vector3d retract(const SphereChart& c, double a, double b) {
  return (std::cos(b) * std::cos(a)) * c.j + (std::cos(b) * std::sin(a)) * c.t1 + std::sin(b) * c.t2;
}

/// C = [j t1 t2]: chart frame to sensor frame.
inline Eigen::Matrix3d chart_matrix(const SphereChart& c) {
  Eigen::Matrix3d m;
  m.col(0) = c.j;
  m.col(1) = c.t1;
  m.col(2) = c.t2;
  return m;
}

/// d j / d theta of the global spherical coordinates.
inline Eigen::Vector3d spherical_d_theta(double theta, double phi) {
  return {-std::cos(phi) * std::sin(theta), std::cos(phi) * std::cos(theta), 0.0};
}
/// d j / d phi of the global spherical coordinates.
inline Eigen::Vector3d spherical_d_phi(double theta, double phi) {
  return {-std::sin(phi) * std::cos(theta), -std::sin(phi) * std::sin(theta), std::cos(phi)};
}

/// Van der Corput radical inverse of i in the given base, in [0, 1): the Halton sequence's coordinates.
inline double radical_inverse(int i, int base) {
  double result = 0.0;
  double f = 1.0 / base;
  while (i > 0) {
    result += f * (i % base);
    i /= base;
    f /= base;
  }
  return result;
}

/// Uniform on the upper hemisphere (axes are sign-free) from two numbers in [0, 1).
inline Eigen::Vector3d hemisphere(double u, double v) {
  const double z = u;
  const double r = std::sqrt(std::max(0.0, 1.0 - z * z));
  return {r * std::cos(2.0 * kPi * v), r * std::sin(2.0 * kPi * v), z};
}

/// Principal eigenvector of a scatter matrix sum v v^T (sign arbitrary).
inline Eigen::Vector3d principal_direction(const Eigen::Matrix3d& scatter) {
  return symmetric_eigen<3>(scatter).vectors.col(2);
}

/// Canonical sign: +1 or -1 so that the largest-magnitude component of sign * v is positive.
inline double canonical_sign(const Eigen::Vector3d& v) {
  Eigen::Index k = 0;
  v.cwiseAbs().maxCoeff(&k);
  return v(k) < 0.0 ? -1.0 : 1.0;
}

}  // namespace imualign
