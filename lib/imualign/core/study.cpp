#include "imualign/core/study.h"

#include "imualign/core/error.h"

namespace imualign {

std::string to_string(Side v) { return v == Side::left ? "left" : "right"; }
std::string to_string(MovementPlane v) {
  switch (v) {
    case MovementPlane::vertical: return "vertical";
    case MovementPlane::horizontal: return "horizontal";
    case MovementPlane::mixed: return "mixed";
  }
  return "?";
}
std::string to_string(Excitation v) {
  switch (v) {
    case Excitation::slow: return "slow";
    case Excitation::fast: return "fast";
    case Excitation::mixed: return "mixed";
  }
  return "?";
}
std::string to_string(Bone v) { return v == Bone::femur ? "femur" : "tibia"; }
std::string to_string(ModelKind v) {
  switch (v) {
    case ModelKind::hinge_norm: return "hinge_norm";
    case ModelKind::hinge_rotation: return "hinge_rotation";
    case ModelKind::two_axes: return "two_axes";
    case ModelKind::two_axes_pca: return "two_axes_pca";
    case ModelKind::knee_2dof: return "knee_2dof";
  }
  return "?";
}

std::optional<Side> parse_side(const std::string& s) {
  if (s == "left") return Side::left;
  if (s == "right") return Side::right;
  return std::nullopt;
}
std::optional<MovementPlane> parse_plane(const std::string& s) {
  for (auto v : {MovementPlane::vertical, MovementPlane::horizontal, MovementPlane::mixed})
    if (to_string(v) == s) return v;
  return std::nullopt;
}
std::optional<Excitation> parse_excitation(const std::string& s) {
  for (auto v : {Excitation::slow, Excitation::fast, Excitation::mixed})
    if (to_string(v) == s) return v;
  return std::nullopt;
}
std::optional<ModelKind> parse_model(const std::string& s) {
  for (auto v : {ModelKind::hinge_norm, ModelKind::hinge_rotation, ModelKind::two_axes, ModelKind::two_axes_pca,
                 ModelKind::knee_2dof})
    if (to_string(v) == s) return v;
  return std::nullopt;
}
std::vector<ModelKind> paper_models() {
  return {ModelKind::hinge_norm, ModelKind::hinge_rotation, ModelKind::two_axes};
}

bool is_paper_model(ModelKind v) { return v != ModelKind::knee_2dof; }

const Eigen::Vector3d& BoneSpecimen::landmark(const std::string& name) const {
  for (const auto& p : landmarks)
    if (p.name == name) return p.position_in_ct;
  throw InputError("specimen has no landmark '" + name + "'");
}

int MarkerRecording::index_of(const std::string& name) const {
  for (std::size_t i = 0; i < names.size(); ++i)
    if (names[i] == name) return static_cast<int>(i);
  return -1;
}

}  // namespace imualign
