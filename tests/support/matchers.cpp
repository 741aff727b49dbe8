#include "support/matchers.h"

namespace imualign::testing {

Eigen::Vector3d SeededRng::unit_vector() {
  Eigen::Vector3d v(normal(), normal(), normal());
  while (v.norm() < 1e-9) v = Eigen::Vector3d(normal(), normal(), normal());
  return v.normalized();
}

Eigen::Quaterniond SeededRng::rotation() {
  Eigen::Quaterniond q(normal(), normal(), normal(), normal());
  return q.normalized();
}

std::string source_path(const std::string& relative) { return std::string(IMUALIGN_SOURCE_DIR) + "/" + relative; }

}  // namespace imualign::testing
