#include "imualign/io/yaml/pipeline_options_yaml.h"

#include <fmt/format.h>

#include <functional>
#include <variant>
#include <vector>

#include "imualign/core/butterworth.h"

namespace imualign {
namespace {

template <class E>
struct EnumNames;
template <>
struct EnumNames<GapInterpolation> {
  static constexpr std::pair<GapInterpolation, const char*> values[] = {
      {GapInterpolation::none, "none"}, {GapInterpolation::linear, "linear"}, {GapInterpolation::cubic, "cubic"}};
};
template <>
struct EnumNames<AlignmentMode> {
  static constexpr std::pair<AlignmentMode, const char*> values[] = {{AlignmentMode::pooled, "pooled"},
                                                                      {AlignmentMode::per_trial, "per_trial"}};
};
template <>
struct EnumNames<AccelerometerResiduals> {
  static constexpr std::pair<AccelerometerResiduals, const char*> values[] = {
      {AccelerometerResiduals::joint_centre, "joint_centre"}, {AccelerometerResiduals::raw_projection, "raw_projection"}};
};
template <>
struct EnumNames<HingeSolver> {
  static constexpr std::pair<HingeSolver, const char*> values[] = {{HingeSolver::gauss_newton, "gauss_newton"},
                                                                    {HingeSolver::nlopt, "nlopt"}};
};

template <>
struct EnumNames<Knee2DofSolver> {
  static constexpr std::pair<Knee2DofSolver, const char*> values[] = {
      {Knee2DofSolver::gauss_newton, "gauss_newton"}, {Knee2DofSolver::nlopt_global, "nlopt_global"}};
};

template <class E>
std::string enum_name(E v) {
  for (const auto& [value, name] : EnumNames<E>::values)
    if (value == v) return name;
  return "?";
}
template <class E>
std::vector<std::string> enum_names() {
  std::vector<std::string> names;
  for (const auto& entry : EnumNames<E>::values) names.emplace_back(entry.second);
  return names;
}
template <class E>
E enum_value(const std::string& name) {
  for (const auto& [value, n] : EnumNames<E>::values)
    if (name == n) return value;
  return EnumNames<E>::values[0].first;  // unreachable after get_choice
}

using OptionalVector3 = std::optional<Eigen::Vector3d>;
using FieldRef =
    std::variant<int*, double*, bool*, OptionalVector3*, GapInterpolation*, AlignmentMode*, HingeSolver*,
                 Knee2DofSolver*, AccelerometerResiduals*>;

struct Field {
  const char* section;  ///< "" for a top-level key
  const char* key;
  const char* comment;  ///< meaning, symbol, unit; the default is appended from PipelineOptions{}
  std::function<FieldRef(PipelineOptions&)> ref;
};

const std::vector<Field>& fields() {
  using O = PipelineOptions;
  static const std::vector<Field> table = {
      {"tracking", "max_gap_samples", "longest marker gap bridged by interpolation, samples; 0 disables",
       [](O& o) -> FieldRef { return &o.tracking.max_gap_samples; }},
      {"tracking", "interpolation", "gap filling: none | linear | cubic (natural cubic through 2 samples each side)",
       [](O& o) -> FieldRef { return &o.tracking.interpolation; }},
      {"tracking", "max_fit_rms_mm",
       "a frame whose cluster fit RMS exceeds this, mm, is fitted without its worst marker (4+ markers) or left out; "
       "0 disables",
       [](O& o) -> FieldRef { return &o.tracking.max_fit_rms_mm; }},
      {"", "alignment",
       "pooled: one ct_from_sensor per bone from all trials (bias still per trial) | per_trial: each trial alone",
       [](O& o) -> FieldRef { return &o.alignment_mode; }},
      {"alignment_options", "cutoff_hz",
       "f_c, Hz: zero-phase Butterworth low-pass on gyroscope and optical rates before the fit",
       [](O& o) -> FieldRef { return &o.alignment.low_pass.cutoff_hz; }},
      {"alignment_options", "order", "Butterworth order of one filter pass (applied forward and backward)",
       [](O& o) -> FieldRef { return &o.alignment.low_pass.order; }},
      {"alignment_options", "filter_inputs", "apply the low-pass to both signals before fitting",
       [](O& o) -> FieldRef { return &o.alignment.filter_inputs; }},
      {"alignment_options", "estimate_bias", "estimate a constant gyroscope bias per trial jointly with the rotation",
       [](O& o) -> FieldRef { return &o.alignment.estimate_bias; }},
      {"alignment_options", "max_iterations", "cap on alternations of rotation and bias",
       [](O& o) -> FieldRef { return &o.alignment.max_iterations; }},
      {"alignment_options", "tolerance_rad", "stop when the rotation changes by less than this in one alternation, rad",
       [](O& o) -> FieldRef { return &o.alignment.tolerance_rad; }},
      {"alignment_options", "min_rate_rad_s", "optical rate needed for a sample to identify the rotation, rad/s",
       [](O& o) -> FieldRef { return &o.alignment.min_rate_rad_s; }},
      {"alignment_options", "min_moving_samples", "samples above min_rate_rad_s needed to identify the rotation",
       [](O& o) -> FieldRef { return &o.alignment.min_moving_samples; }},
      {"alignment_options", "min_direction_ratio",
       "sigma_2 / sigma_1 of the rate cross-covariance below which the rotation is not identifiable",
       [](O& o) -> FieldRef { return &o.alignment.min_direction_ratio; }},
      {"", "remove_bias", "subtract the alignment stage's gyroscope bias before the models",
       [](O& o) -> FieldRef { return &o.remove_bias; }},
      {"models", "lowpass_hz",
       "zero-phase Butterworth low-pass of the gyroscope (and accelerometer) as the models see it, Hz; 0 disables; "
       "about 4 for skin-mounted sensors (docs/imu-only.md)",
       [](O& o) -> FieldRef { return &o.models.lowpass_hz; }},
      {"models", "lowpass_order", "Butterworth order of one pass of the models' low-pass (run forward and backward)",
       [](O& o) -> FieldRef { return &o.models.lowpass_order; }},
      {"hinge", "solver", "gauss_newton (analytic Jacobian) | nlopt (LBFGS on the same cost)",
       [](O& o) -> FieldRef { return &o.hinge.solver; }},
      {"hinge", "max_iterations", "cap on Gauss-Newton iterations per start",
       [](O& o) -> FieldRef { return &o.hinge.max_iterations; }},
      {"hinge", "relative_tolerance", "stop when the cost decreases by less than this fraction of itself",
       [](O& o) -> FieldRef { return &o.hinge.relative_tolerance; }},
      {"hinge", "armijo_c1", "sufficient-decrease constant c1 of the backtracking line search",
       [](O& o) -> FieldRef { return &o.hinge.armijo_c1; }},
      {"hinge", "max_backtracks", "halvings of the step before the line search gives up",
       [](O& o) -> FieldRef { return &o.hinge.max_backtracks; }},
      {"hinge", "cross_guard", "|omega x j| below this contributes a zero Jacobian row (Eq. 2), rad/s",
       [](O& o) -> FieldRef { return &o.hinge.cross_guard; }},
      {"hinge", "multi_starts", "deterministic starting points (each also run with its sign flip)",
       [](O& o) -> FieldRef { return &o.hinge.multi_starts; }},
      {"hinge", "min_rate_rad_s", "a window whose relative rate RMS is below this is not identifiable, rad/s",
       [](O& o) -> FieldRef { return &o.hinge.min_rate_rad_s; }},
      {"hinge", "distinct_minimum_deg", "minima whose femur axes differ by more than this are distinct, deg",
       [](O& o) -> FieldRef { return &o.hinge.distinct_minimum_deg; }},
      {"hinge", "min_condition_ratio",
       "lambda_min / lambda_max of J^T J at the minimum below which the window is not identifiable",
       [](O& o) -> FieldRef { return &o.hinge.min_condition_ratio; }},
      {"hinge", "min_excitation_rad_s",
       "sqrt(lambda_min(J^T J) / samples) below which the window is not identifiable, rad/s",
       [](O& o) -> FieldRef { return &o.hinge.min_excitation_rad_s; }},
      {"hinge", "sign_flip", "Eq. (3): re-run every start's minimum from (j_F, -j_T)",
       [](O& o) -> FieldRef { return &o.hinge.sign_flip; }},
      {"hinge", "data_driven_start", "Eq. (3): first start from the principal relative-rate directions",
       [](O& o) -> FieldRef { return &o.hinge.data_driven_start; }},
      {"hinge", "initial_axis_femur", "extra first start [x, y, z] in the femur sensor frame, or ~ (none)",
       [](O& o) -> FieldRef { return &o.hinge.initial_axis_femur; }},
      {"hinge", "initial_axis_tibia", "extra first start [x, y, z] in the tibia sensor frame, or ~ (give both or none)",
       [](O& o) -> FieldRef { return &o.hinge.initial_axis_tibia; }},
      {"hinge", "accelerometer_weight",
       "w, s/m: weight of the accelerometer residuals (joint-centre specific force, Seel 2012 / Olsson 2019) against "
       "the gyroscope ones; > 0 also estimates the joint positions (joint_centre residuals); 0 disables (the paper's models)",
       [](O& o) -> FieldRef { return &o.hinge.accelerometer_weight; }},
      {"hinge", "accelerometer_variance_weighting",
       "true: w from the residual variances of the two groups (refitted until it settles; accelerometer_weight is "
       "the first w)",
       [](O& o) -> FieldRef { return &o.hinge.accelerometer_variance_weighting; }},
      {"hinge", "accelerometer_residuals",
       "joint_centre (projection and norm at the estimated joint centre; gives the joint positions) | raw_projection "
       "(projection on the raw readings, Olsson et al. 2020's code; no joint positions)",
       [](O& o) -> FieldRef { return &o.hinge.accelerometer_residuals; }},
      {"two_axes", "block_size", "samples per axis update (paper: 21)",
       [](O& o) -> FieldRef { return &o.two_axes.block_size; }},
      {"two_axes", "low_pass_gain", "g in (0, 1]: first-order low-pass on the axis estimate, a <- unit(a + g (m - a))",
       [](O& o) -> FieldRef { return &o.two_axes.low_pass_gain; }},
      {"two_axes", "min_rate_rad_s", "relative rate below which a sample is skipped, rad/s",
       [](O& o) -> FieldRef { return &o.two_axes.min_rate_rad_s; }},
      {"two_axes", "min_remainder_rate_rad_s", "remainder rate below which a sample is skipped for k, rad/s",
       [](O& o) -> FieldRef { return &o.two_axes.min_remainder_rate_rad_s; }},
      {"two_axes", "min_blocks", "blocks with motion an axis needs to be identifiable",
       [](O& o) -> FieldRef { return &o.two_axes.min_blocks; }},
      {"two_axes", "max_eigenvalue_ratio",
       "lambda_2 / lambda_1 of an axis scatter above which it has no dominant direction",
       [](O& o) -> FieldRef { return &o.two_axes.max_eigenvalue_ratio; }},
      {"knee_2dof", "solver",
       "gauss_newton (multi-start, analytic Jacobian) | nlopt_global (GN_DIRECT_L over both hemispheres, then "
       "Gauss-Newton)",
       [](O& o) -> FieldRef { return &o.knee_2dof.solver; }},
      {"knee_2dof", "max_iterations", "cap on Gauss-Newton iterations per start",
       [](O& o) -> FieldRef { return &o.knee_2dof.max_iterations; }},
      {"knee_2dof", "relative_tolerance", "stop when the (predicted) decrease is below this fraction of the cost",
       [](O& o) -> FieldRef { return &o.knee_2dof.relative_tolerance; }},
      {"knee_2dof", "armijo_c1", "sufficient-decrease constant c1 of the backtracking line search",
       [](O& o) -> FieldRef { return &o.knee_2dof.armijo_c1; }},
      {"knee_2dof", "max_backtracks", "halvings of the step before the line search gives up",
       [](O& o) -> FieldRef { return &o.knee_2dof.max_backtracks; }},
      {"knee_2dof", "multi_starts", "quasi-random hemisphere-pair starts besides the data-driven one",
       [](O& o) -> FieldRef { return &o.knee_2dof.multi_starts; }},
      {"knee_2dof", "data_driven_start", "first start from the batch two-axes directions",
       [](O& o) -> FieldRef { return &o.knee_2dof.data_driven_start; }},
      {"knee_2dof", "screening_samples",
       "screen the starts on at most this many samples, refine the best two on the window (0: no screening)",
       [](O& o) -> FieldRef { return &o.knee_2dof.screening_samples; }},
      {"knee_2dof", "parallel_guard", "samples with |l x R k| below this contribute no residual",
       [](O& o) -> FieldRef { return &o.knee_2dof.parallel_guard; }},
      {"knee_2dof", "min_rate_rad_s", "a window whose relative rate RMS is below this is not identifiable, rad/s",
       [](O& o) -> FieldRef { return &o.knee_2dof.min_rate_rad_s; }},
      {"knee_2dof", "distinct_minimum_deg", "minima whose l or k differ by more than this are distinct, deg",
       [](O& o) -> FieldRef { return &o.knee_2dof.distinct_minimum_deg; }},
      {"knee_2dof", "min_condition_ratio",
       "per axis: lambda_min of its information (Schur complement of J^T J) / lambda_max(J^T J) below which it is not "
       "identifiable",
       [](O& o) -> FieldRef { return &o.knee_2dof.min_condition_ratio; }},
      {"knee_2dof", "min_excitation_rad_s",
       "per axis: sqrt(lambda_min of its information / samples) below which it is not identifiable, rad/s",
       [](O& o) -> FieldRef { return &o.knee_2dof.min_excitation_rad_s; }},
      {"knee_2dof", "global_max_evaluations", "nlopt_global: cost evaluations of the DIRECT pass",
       [](O& o) -> FieldRef { return &o.knee_2dof.global_max_evaluations; }},
      {"knee_2dof", "initial_axis_femur", "extra first start l [x, y, z] in the femur sensor frame, or ~ (none)",
       [](O& o) -> FieldRef { return &o.knee_2dof.initial_axis_femur; }},
      {"knee_2dof", "initial_axis_tibia", "extra first start k [x, y, z] in the tibia sensor frame, or ~",
       [](O& o) -> FieldRef { return &o.knee_2dof.initial_axis_tibia; }},
      {"trust", "min_relative_rate_rad_s", "window relative rate RMS below which every row is no_motion, rad/s",
       [](O& o) -> FieldRef { return &o.trust.min_relative_rate_rad_s; }},
      {"trust", "gyro_noise_density_rad_s_sqrt_hz",
       "gyroscope white-noise density used when a trial has no still period (sd = density sqrt(rate)), rad/s/sqrt(Hz)",
       [](O& o) -> FieldRef { return &o.trust.gyro_noise_density_rad_s_sqrt_hz; }},
      {"trust", "min_gyro_noise_rad_s", "floor of the gyroscope noise sd in the residual ratio, rad/s",
       [](O& o) -> FieldRef { return &o.trust.min_gyro_noise_rad_s; }},
      {"trust", "bootstrap_replicates", "two-axes models: moving-block bootstrap replicates for axis_sd_deg",
       [](O& o) -> FieldRef { return &o.trust.bootstrap_replicates; }},
      {"trust", "bootstrap_seed", "two-axes models: seed of the bootstrap",
       [](O& o) -> FieldRef { return &o.trust.bootstrap_seed; }},
      {"trust", "ambiguity_min_angle_deg",
       "a second minimum makes a row ambiguous only when the row's axis in it is at least this far away, deg",
       [](O& o) -> FieldRef { return &o.trust.ambiguity_min_angle_deg; }},
      {"trust", "hinge_norm_max_axis_sd_deg", "hinge_norm: axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.hinge_norm.max_axis_sd_deg; }},
      {"trust", "hinge_norm_max_residual_ratio", "hinge_norm: residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.hinge_norm.max_residual_ratio; }},
      {"trust", "hinge_norm_ambiguity_cost_margin",
       "hinge_norm: a second minimum costing less than (1 + this) times the estimate makes a row ambiguous",
       [](O& o) -> FieldRef { return &o.trust.hinge_norm.ambiguity_cost_margin; }},
      {"trust", "hinge_rotation_max_axis_sd_deg", "hinge_rotation: axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.hinge_rotation.max_axis_sd_deg; }},
      {"trust", "hinge_rotation_max_residual_ratio", "hinge_rotation: residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.hinge_rotation.max_residual_ratio; }},
      {"trust", "hinge_rotation_ambiguity_cost_margin",
       "hinge_rotation: a second minimum costing less than (1 + this) times the estimate makes a row ambiguous",
       [](O& o) -> FieldRef { return &o.trust.hinge_rotation.ambiguity_cost_margin; }},
      {"trust", "two_axes_femur_max_axis_sd_deg", "two_axes_femur: axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.two_axes_femur.max_axis_sd_deg; }},
      {"trust", "two_axes_femur_max_residual_ratio", "two_axes_femur: residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.two_axes_femur.max_residual_ratio; }},
      {"trust", "two_axes_tibia_max_axis_sd_deg", "two_axes_tibia: axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.two_axes_tibia.max_axis_sd_deg; }},
      {"trust", "two_axes_tibia_max_residual_ratio", "two_axes_tibia: residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.two_axes_tibia.max_residual_ratio; }},
      {"trust", "two_axes_pca_femur_max_axis_sd_deg", "two_axes_pca_femur: axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.two_axes_pca_femur.max_axis_sd_deg; }},
      {"trust", "two_axes_pca_femur_max_residual_ratio", "two_axes_pca_femur: residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.two_axes_pca_femur.max_residual_ratio; }},
      {"trust", "two_axes_pca_tibia_max_axis_sd_deg", "two_axes_pca_tibia: axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.two_axes_pca_tibia.max_axis_sd_deg; }},
      {"trust", "two_axes_pca_tibia_max_residual_ratio", "two_axes_pca_tibia: residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.two_axes_pca_tibia.max_residual_ratio; }},
      {"trust", "knee_2dof_femur_max_axis_sd_deg", "knee_2dof_femur: axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.knee_2dof_femur.max_axis_sd_deg; }},
      {"trust", "knee_2dof_femur_max_residual_ratio", "knee_2dof_femur: residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.knee_2dof_femur.max_residual_ratio; }},
      {"trust", "knee_2dof_femur_ambiguity_cost_margin",
       "knee_2dof_femur: a second minimum costing less than (1 + this) times the estimate makes a row ambiguous",
       [](O& o) -> FieldRef { return &o.trust.knee_2dof_femur.ambiguity_cost_margin; }},
      {"trust", "knee_2dof_tibia_max_axis_sd_deg", "knee_2dof_tibia: axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.knee_2dof_tibia.max_axis_sd_deg; }},
      {"trust", "knee_2dof_tibia_max_residual_ratio", "knee_2dof_tibia: residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.knee_2dof_tibia.max_residual_ratio; }},
      {"trust", "knee_2dof_tibia_ambiguity_cost_margin",
       "knee_2dof_tibia: a second minimum costing less than (1 + this) times the estimate makes a row ambiguous",
       [](O& o) -> FieldRef { return &o.trust.knee_2dof_tibia.ambiguity_cost_margin; }},
      {"trust", "hinge_norm_require_identifiable",
       "hinge_norm: a row the model calls not identifiable is weak_excitation (false: axis_sd_deg alone judges it)",
       [](O& o) -> FieldRef { return &o.trust.hinge_norm.require_identifiable; }},
      {"trust", "hinge_rotation_require_identifiable",
       "hinge_rotation: a row the model calls not identifiable is weak_excitation (false: axis_sd_deg alone judges it)",
       [](O& o) -> FieldRef { return &o.trust.hinge_rotation.require_identifiable; }},
      {"trust", "two_axes_femur_require_identifiable",
       "two_axes_femur: a row the model calls not identifiable is weak_excitation (false: axis_sd_deg alone judges it)",
       [](O& o) -> FieldRef { return &o.trust.two_axes_femur.require_identifiable; }},
      {"trust", "two_axes_tibia_require_identifiable",
       "two_axes_tibia: a row the model calls not identifiable is weak_excitation (false: axis_sd_deg alone judges it)",
       [](O& o) -> FieldRef { return &o.trust.two_axes_tibia.require_identifiable; }},
      {"trust", "two_axes_pca_femur_require_identifiable",
       "two_axes_pca_femur: a row the model calls not identifiable is weak_excitation (false: axis_sd_deg alone judges it)",
       [](O& o) -> FieldRef { return &o.trust.two_axes_pca_femur.require_identifiable; }},
      {"trust", "two_axes_pca_tibia_require_identifiable",
       "two_axes_pca_tibia: a row the model calls not identifiable is weak_excitation (false: axis_sd_deg alone judges it)",
       [](O& o) -> FieldRef { return &o.trust.two_axes_pca_tibia.require_identifiable; }},
      {"trust", "knee_2dof_femur_require_identifiable",
       "knee_2dof_femur: a row the model calls not identifiable is weak_excitation (false: axis_sd_deg alone judges it)",
       [](O& o) -> FieldRef { return &o.trust.knee_2dof_femur.require_identifiable; }},
      {"trust", "knee_2dof_tibia_require_identifiable",
       "knee_2dof_tibia: a row the model calls not identifiable is weak_excitation (false: axis_sd_deg alone judges it)",
       [](O& o) -> FieldRef { return &o.trust.knee_2dof_tibia.require_identifiable; }},
      {"trust", "min_consensus_rows",
       "identifiable rows of a model and axis the study needs before its rows are checked against their consensus",
       [](O& o) -> FieldRef { return &o.trust.min_consensus_rows; }},
      {"trust", "hinge_norm_max_consensus_angle_deg",
       "hinge_norm: angle to the study's consensus axis above which an ok row is inconsistent, deg (1e9: off)",
       [](O& o) -> FieldRef { return &o.trust.hinge_norm.max_consensus_angle_deg; }},
      {"trust", "hinge_norm_consensus_max_axis_sd_deg",
       "hinge_norm: with a study consensus, axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.hinge_norm.consensus_max_axis_sd_deg; }},
      {"trust", "hinge_norm_consensus_max_residual_ratio",
       "hinge_norm: with a study consensus, residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.hinge_norm.consensus_max_residual_ratio; }},
      {"trust", "hinge_rotation_max_consensus_angle_deg",
       "hinge_rotation: angle to the study's consensus axis above which an ok row is inconsistent, deg (1e9: off)",
       [](O& o) -> FieldRef { return &o.trust.hinge_rotation.max_consensus_angle_deg; }},
      {"trust", "hinge_rotation_consensus_max_axis_sd_deg",
       "hinge_rotation: with a study consensus, axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.hinge_rotation.consensus_max_axis_sd_deg; }},
      {"trust", "hinge_rotation_consensus_max_residual_ratio",
       "hinge_rotation: with a study consensus, residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.hinge_rotation.consensus_max_residual_ratio; }},
      {"trust", "two_axes_femur_max_consensus_angle_deg",
       "two_axes_femur: angle to the study's consensus axis above which an ok row is inconsistent, deg (1e9: off)",
       [](O& o) -> FieldRef { return &o.trust.two_axes_femur.max_consensus_angle_deg; }},
      {"trust", "two_axes_femur_consensus_max_axis_sd_deg",
       "two_axes_femur: with a study consensus, axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.two_axes_femur.consensus_max_axis_sd_deg; }},
      {"trust", "two_axes_femur_consensus_max_residual_ratio",
       "two_axes_femur: with a study consensus, residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.two_axes_femur.consensus_max_residual_ratio; }},
      {"trust", "two_axes_tibia_max_consensus_angle_deg",
       "two_axes_tibia: angle to the study's consensus axis above which an ok row is inconsistent, deg (1e9: off)",
       [](O& o) -> FieldRef { return &o.trust.two_axes_tibia.max_consensus_angle_deg; }},
      {"trust", "two_axes_tibia_consensus_max_axis_sd_deg",
       "two_axes_tibia: with a study consensus, axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.two_axes_tibia.consensus_max_axis_sd_deg; }},
      {"trust", "two_axes_tibia_consensus_max_residual_ratio",
       "two_axes_tibia: with a study consensus, residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.two_axes_tibia.consensus_max_residual_ratio; }},
      {"trust", "two_axes_pca_femur_max_consensus_angle_deg",
       "two_axes_pca_femur: angle to the study's consensus axis above which an ok row is inconsistent, deg (1e9: off)",
       [](O& o) -> FieldRef { return &o.trust.two_axes_pca_femur.max_consensus_angle_deg; }},
      {"trust", "two_axes_pca_femur_consensus_max_axis_sd_deg",
       "two_axes_pca_femur: with a study consensus, axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.two_axes_pca_femur.consensus_max_axis_sd_deg; }},
      {"trust", "two_axes_pca_femur_consensus_max_residual_ratio",
       "two_axes_pca_femur: with a study consensus, residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.two_axes_pca_femur.consensus_max_residual_ratio; }},
      {"trust", "two_axes_pca_tibia_max_consensus_angle_deg",
       "two_axes_pca_tibia: angle to the study's consensus axis above which an ok row is inconsistent, deg (1e9: off)",
       [](O& o) -> FieldRef { return &o.trust.two_axes_pca_tibia.max_consensus_angle_deg; }},
      {"trust", "two_axes_pca_tibia_consensus_max_axis_sd_deg",
       "two_axes_pca_tibia: with a study consensus, axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.two_axes_pca_tibia.consensus_max_axis_sd_deg; }},
      {"trust", "two_axes_pca_tibia_consensus_max_residual_ratio",
       "two_axes_pca_tibia: with a study consensus, residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.two_axes_pca_tibia.consensus_max_residual_ratio; }},
      {"trust", "knee_2dof_femur_max_consensus_angle_deg",
       "knee_2dof_femur: angle to the study's consensus axis above which an ok row is inconsistent, deg (1e9: off)",
       [](O& o) -> FieldRef { return &o.trust.knee_2dof_femur.max_consensus_angle_deg; }},
      {"trust", "knee_2dof_femur_consensus_max_axis_sd_deg",
       "knee_2dof_femur: with a study consensus, axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.knee_2dof_femur.consensus_max_axis_sd_deg; }},
      {"trust", "knee_2dof_femur_consensus_max_residual_ratio",
       "knee_2dof_femur: with a study consensus, residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.knee_2dof_femur.consensus_max_residual_ratio; }},
      {"trust", "knee_2dof_tibia_max_consensus_angle_deg",
       "knee_2dof_tibia: angle to the study's consensus axis above which an ok row is inconsistent, deg (1e9: off)",
       [](O& o) -> FieldRef { return &o.trust.knee_2dof_tibia.max_consensus_angle_deg; }},
      {"trust", "knee_2dof_tibia_consensus_max_axis_sd_deg",
       "knee_2dof_tibia: with a study consensus, axis_sd_deg above which a row is weak_excitation, deg",
       [](O& o) -> FieldRef { return &o.trust.knee_2dof_tibia.consensus_max_axis_sd_deg; }},
      {"trust", "knee_2dof_tibia_consensus_max_residual_ratio",
       "knee_2dof_tibia: with a study consensus, residual_ratio above which a row is model_mismatch",
       [](O& o) -> FieldRef { return &o.trust.knee_2dof_tibia.consensus_max_residual_ratio; }},
      {"angles", "enabled",
       "knee angles per sample (angles.csv): optical Grood & Suntay and IMU-only flexion, compared per trial; sweeps "
       "never compute them",
       [](O& o) -> FieldRef { return &o.angles.enabled; }},
      {"angles", "tibia_sign",
       "IMU-only path: +1 or -1 forces the tibia axis's sign against the femur's; 0: from the data (docs/imu-only.md)",
       [](O& o) -> FieldRef { return &o.angles.tibia_sign; }},
      {"angles", "flexion_sign",
       "IMU-only path: +1 or -1 forces which turn about the femur axis is flexion; 0: from the data (the larger "
       "excursion from the first sample)",
       [](O& o) -> FieldRef { return &o.angles.flexion_sign; }},
  };
  return table;
}

const std::vector<std::string>& sections() {
  static const std::vector<std::string> names = {"tracking", "alignment_options", "models", "hinge",
                                                 "two_axes", "knee_2dof",         "trust",  "angles"};
  return names;
}

std::string value_text(const FieldRef& ref) {
  return std::visit(
      [](auto* p) -> std::string {
        using T = std::remove_pointer_t<decltype(p)>;
        if constexpr (std::is_same_v<T, bool>) return *p ? "true" : "false";
        else if constexpr (std::is_same_v<T, int> || std::is_same_v<T, double>) return fmt::format("{}", *p);
        else if constexpr (std::is_same_v<T, OptionalVector3>)
          return *p ? fmt::format("[{}, {}, {}]", (**p).x(), (**p).y(), (**p).z()) : "~";
        else return enum_name(*p);
      },
      ref);
}

nlohmann::json value_json(const FieldRef& ref) {
  return std::visit(
      [](auto* p) -> nlohmann::json {
        using T = std::remove_pointer_t<decltype(p)>;
        if constexpr (std::is_same_v<T, bool> || std::is_same_v<T, int> || std::is_same_v<T, double>) return *p;
        else if constexpr (std::is_same_v<T, OptionalVector3>)
          return *p ? nlohmann::json::array({(**p).x(), (**p).y(), (**p).z()}) : nlohmann::json(nullptr);
        else return enum_name(*p);
      },
      ref);
}

void parse_value(const YamlDocument& doc, const YAML::Node& node, const std::string& what, const FieldRef& ref) {
  std::visit(
      [&](auto* p) {
        using T = std::remove_pointer_t<decltype(p)>;
        if constexpr (std::is_same_v<T, bool>) *p = doc.get_bool(node, what);
        else if constexpr (std::is_same_v<T, int>) *p = doc.get_int(node, what);
        else if constexpr (std::is_same_v<T, double>) *p = doc.get_double(node, what);
        else if constexpr (std::is_same_v<T, OptionalVector3>)
          *p = node.IsNull() ? OptionalVector3() : OptionalVector3(doc.get_vector3(node, what));
        else *p = enum_value<T>(doc.get_choice(node, what, enum_names<T>()));
      },
      ref);
}

/// Runs a validate() and reports its InputError at `at`.
template <class F>
void validate_at(const YamlDocument& doc, const YAML::Node& at, std::string_view what, F&& check) {
  try {
    check();
  } catch (const InputError& e) {
    doc.fail(at, fmt::format("{}: {}", what, e.message()));
  }
}

}  // namespace

PipelineOptions parse_pipeline_options(const YamlDocument& doc, const YAML::Node& node,
                                       std::optional<double> sample_rate_hz, std::string_view what) {
  PipelineOptions options;
  // Keys of the top level: the sections and the top-level scalars, in table order.
  std::vector<std::string> top = sections();
  for (const Field& f : fields())
    if (*f.section == '\0') top.emplace_back(f.key);
  const bool given = node.IsDefined() && !node.IsNull();
  if (given) {
    doc.check_keys(node, top, what);
    for (const std::string& section : sections()) {
      const auto section_node = doc.optional(node, section);
      if (!section_node) continue;
      std::vector<std::string> keys;
      for (const Field& f : fields())
        if (f.section == section) keys.emplace_back(f.key);
      doc.check_keys(*section_node, keys, yaml_path(what, section));
    }
    for (const Field& f : fields()) {
      const bool top_level = *f.section == '\0';
      const auto parent = top_level ? std::optional<YAML::Node>(node) : doc.optional(node, f.section);
      if (!parent) continue;
      const auto value = doc.optional(*parent, f.key);
      if (!value) continue;
      parse_value(doc, *value, yaml_path(top_level ? std::string(what) : yaml_path(what, f.section), f.key),
                  f.ref(options));
    }
  }

  const auto at = [&](const char* section) {
    const auto n = doc.optional(node, section);
    return n ? *n : node;
  };
  validate_at(doc, at("tracking"), yaml_path(what, "tracking"), [&] { options.tracking.validate(); });
  validate_at(doc, at("alignment_options"), yaml_path(what, "alignment_options"), [&] {
    options.alignment.validate();
    if (sample_rate_hz) options.alignment.low_pass.validate(*sample_rate_hz);
  });
  validate_at(doc, at("models"), yaml_path(what, "models"), [&] {
    options.models.validate();
    if (sample_rate_hz && options.models.lowpass_hz > 0.0)
      LowPassOptions{options.models.lowpass_hz, options.models.lowpass_order}.validate(*sample_rate_hz);
  });
  validate_at(doc, at("hinge"), yaml_path(what, "hinge"), [&] { options.hinge.validate(); });
  validate_at(doc, at("two_axes"), yaml_path(what, "two_axes"), [&] { options.two_axes.validate(); });
  validate_at(doc, at("knee_2dof"), yaml_path(what, "knee_2dof"), [&] { options.knee_2dof.validate(); });
  validate_at(doc, at("trust"), yaml_path(what, "trust"), [&] { options.trust.validate(); });
  validate_at(doc, node, what, [&] { options.validate(); });
  return options;
}

PipelineOptions read_pipeline_options_file(const std::filesystem::path& path, const std::string& display_name) {
  const YamlDocument doc = YamlDocument::load(path, display_name);
  doc.check_keys(doc.root(), {"pipeline"}, "");
  return parse_pipeline_options(doc, doc.required(doc.root(), "pipeline", ""));
}

std::string pipeline_options_to_yaml(const PipelineOptions& options, bool with_comments) {
  PipelineOptions copy = options;
  PipelineOptions defaults;
  constexpr std::size_t kCommentColumn = 40;
  std::string out;
  if (with_comments)
    out +=
        "# imualign pipeline options and their defaults. Paste under `pipeline:` in study.yaml; every key is\n"
        "# optional and unknown keys are errors. See docs/study-format.md.\n";
  out += "pipeline:\n";
  std::string current_section;
  for (const Field& f : fields()) {
    const std::string section = f.section;
    if (!section.empty() && section != current_section) out += fmt::format("  {}:\n", section);
    current_section = section;
    std::string line = fmt::format("{}{}: {}", section.empty() ? "  " : "    ", f.key, value_text(f.ref(copy)));
    if (with_comments) {
      if (line.size() + 1 < kCommentColumn) line.resize(kCommentColumn - 1, ' ');
      line += fmt::format(" # {} (default {})", f.comment, value_text(f.ref(defaults)));
    }
    out += line + "\n";
  }
  return out;
}

nlohmann::json pipeline_options_to_json(const PipelineOptions& options) {
  PipelineOptions copy = options;
  nlohmann::json out = nlohmann::json::object();
  for (const Field& f : fields()) {
    if (*f.section == '\0') out[f.key] = value_json(f.ref(copy));
    else out[f.section][f.key] = value_json(f.ref(copy));
  }
  return out;
}

}  // namespace imualign
