#include "imualign/geometry/rotation.h"

#include <algorithm>
#include <cmath>

namespace imualign {

Eigen::Matrix3d skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d m;
  m << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return m;
}

Eigen::Quaterniond quaternion_from_rotation_vector(const Eigen::Vector3d& phi) {
  const double angle = phi.norm();
  const double half = 0.5 * angle;
  // sin(x/2)/x by its series below 1e-8 rad, where the direct quotient loses digits.
  const double k = angle < 1e-8 ? 0.5 - angle * angle / 48.0 : std::sin(half) / angle;
  return Eigen::Quaterniond(std::cos(half), k * phi.x(), k * phi.y(), k * phi.z());
}

Eigen::Vector3d rotation_vector_from_quaternion(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Eigen::Vector3d v = q.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;  // angle ~ 2 s for tiny rotations
  const double angle = 2.0 * std::atan2(s, q.w());
  return v * (angle / s);
}

double rotation_angle_between_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b) {
  return deg_from_rad(rotation_vector_from_quaternion(a.conjugate() * b).norm());
}

double direction_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  // atan2 of |a x b| and a.b is accurate at 0 and 180 degrees, unlike acos.
  return deg_from_rad(std::atan2(a.cross(b).norm(), a.dot(b)));
}

double axis_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return deg_from_rad(std::atan2(a.cross(b).norm(), std::abs(a.dot(b))));
}

Eigen::Vector3d unit_from_spherical(double theta_rad, double phi_rad) {
  return {std::cos(phi_rad) * std::cos(theta_rad), std::cos(phi_rad) * std::sin(theta_rad), std::sin(phi_rad)};
}

Eigen::Vector2d spherical_from_unit(const Eigen::Vector3d& v_in) {
  const Eigen::Vector3d v = v_in.normalized();
  return {std::atan2(v.y(), v.x()), std::asin(std::clamp(v.z(), -1.0, 1.0))};
}

Eigen::Vector3d any_orthogonal(const Eigen::Vector3d& v) {
  const Eigen::Vector3d n = v.normalized();
  const Eigen::Vector3d helper = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  return n.cross(helper).normalized();
}

}  // namespace imualign
