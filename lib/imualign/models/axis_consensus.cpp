#include "imualign/core/small_decompositions.h"
#include "imualign/models/axis_consensus.h"

#include <Eigen/Geometry>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace imualign {
namespace {

double angle_rad(const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

double percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

}  // namespace

void AxisConsensusOptions::validate() const {
  if (max_iterations < 1)
    throw std::invalid_argument(fmt::format("AxisConsensusOptions: max_iterations must be >= 1, got {}", max_iterations));
  if (!(tolerance_rad > 0.0) || !(min_angle_rad > 0.0))
    throw std::invalid_argument("AxisConsensusOptions: tolerance_rad and min_angle_rad must be positive");
}

AxisConsensusResult axis_consensus(const std::vector<Eigen::Vector3d>& axes, const AxisConsensusOptions& options) {
  options.validate();
  std::vector<Eigen::Vector3d> unit;
  for (const Eigen::Vector3d& a : axes) {
    if (!a.allFinite() || a.cwiseAbs().maxCoeff() == 0.0) continue;
    // An axis whose squared norm overflows (1e200) or underflows (1e-200) is normalised with a prior scaling.
    unit.push_back(std::isnormal(a.squaredNorm()) ? a.normalized() : a.stableNormalized());
  }
  AxisConsensusResult out;
  out.windows_used = static_cast<int>(unit.size());
  if (unit.empty()) return out;

  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Eigen::Vector3d& a : unit) scatter += a * a.transpose();
  Eigen::Vector3d m = symmetric_eigen<3>(scatter).vectors.col(2);  // eigenvalues ascending: the largest is last
  if (m.dot(unit.front()) < 0.0) m = -m;

  for (out.iterations = 0; out.iterations < options.max_iterations;) {
    ++out.iterations;
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& a : unit) {
      const Eigen::Vector3d aligned = a.dot(m) < 0.0 ? Eigen::Vector3d(-a) : a;
      sum += aligned / std::max(angle_rad(aligned, m), options.min_angle_rad);
    }
    const Eigen::Vector3d next = sum.normalized();
    const double moved = angle_rad(next, m);
    m = next;
    if (moved < options.tolerance_rad) break;
  }
  std::vector<double> angles;
  for (const Eigen::Vector3d& a : unit) angles.push_back(angle_rad(a.dot(m) < 0.0 ? Eigen::Vector3d(-a) : a, m));
  out.found = true;
  out.axis = m;
  out.median_angle_deg = percentile(angles, 0.5) * 180.0 / M_PI;
  out.p90_angle_deg = percentile(angles, 0.9) * 180.0 / M_PI;
  return out;
}

}  // namespace imualign
