#pragma once
// Rotation conventions of imualign, stated once:
//  * Quaternions are Eigen::Quaterniond: Hamilton product, components (w, x, y, z), unit norm.
//  * Rotations are active and named target_from_source: v_in_target = target_from_source * v_in_source,
//    and they compose right to left: anat_from_sensor = anat_from_ct * ct_from_sensor.
//  * q and -q are the same rotation; functions here never depend on the sign.
//  * Angular velocity omega_in_body is the body-frame rate: d/dt world_from_body = world_from_body * [omega]_x.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace imualign {

constexpr double kPi = 3.14159265358979323846;
constexpr double deg_from_rad(double rad) { return rad * 180.0 / kPi; }
constexpr double rad_from_deg(double deg) { return deg * kPi / 180.0; }

/// [v]_x, so that skew(a) * b == a.cross(b).
Eigen::Matrix3d skew(const Eigen::Vector3d& v);

/// Unit quaternion of the rotation vector phi (axis * angle, rad); exact for small angles.
Eigen::Quaterniond quaternion_from_rotation_vector(const Eigen::Vector3d& phi);
/// Rotation vector (axis * angle in [0, pi]) of q; sign-free in q.
Eigen::Vector3d rotation_vector_from_quaternion(const Eigen::Quaterniond& q);

/// Angle of a^-1 * b in degrees, in [0, 180].
double rotation_angle_between_deg(const Eigen::Quaterniond& a, const Eigen::Quaterniond& b);
/// Angle between two directions in degrees, in [0, 180].
double direction_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);
/// Angle between two sign-free axes (v ~ -v) in degrees, in [0, 90].
double axis_angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

/// Unit vector from spherical coordinates (Seel et al. 2012): (cos(phi) cos(theta), cos(phi) sin(theta), sin(phi)).
Eigen::Vector3d unit_from_spherical(double theta_rad, double phi_rad);
/// Inverse of unit_from_spherical for a non-zero v (normalised first); returns (theta, phi).
Eigen::Vector2d spherical_from_unit(const Eigen::Vector3d& v);

/// Some unit vector orthogonal to v (deterministic).
Eigen::Vector3d any_orthogonal(const Eigen::Vector3d& v);

}  // namespace imualign
