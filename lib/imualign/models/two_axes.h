#pragma once
// Two-dominant-axes model of the knee (Norden et al. 2018, as described in Weygers et al. 2021, Sect. 2.5, Eq. 4):
//   omega_r^{S_F} = -omega_F + R^{S_F S_T} omega_T = alpha l^{S_F} + beta J^{S_F} + gamma R^{S_F S_T} k^{S_T}.
// l (femur flexion axis) is the dominant direction of omega_r in the femur sensor frame; k (tibia rotation
// axis) the dominant direction, in the tibia sensor frame, of what remains after removing the l component.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "imualign/core/series.h"

namespace imualign {

struct TwoAxesOptions {
  int block_size = 21;          ///< samples per update (paper: every 21 samples)
  double low_pass_gain = 0.2;   ///< first-order low-pass on the axis estimate: a <- unit(a + g (m - a)), g in (0, 1]
  double min_rate_rad_s = 0.1;  ///< relative rate (rad/s) below which a sample is skipped
  double min_remainder_rate_rad_s = 0.02;  ///< remainder rate (rad/s) below which a sample is skipped for k
  /// An axis needs this many blocks with motion (iterative: updates; PCA: block_size/2 samples each) to be
  /// identifiable.
  int min_blocks = 3;
  /// An axis whose scatter has lambda_2 / lambda_1 above this has no dominant direction: not identifiable.
  double max_eigenvalue_ratio = 0.5;
  void validate() const;
};

struct TwoAxesResult {
  Eigen::Vector3d axis_femur_in_sensor = Eigen::Vector3d::UnitX();  ///< l^{S_F}, unit, femur sensor frame
  Eigen::Vector3d axis_tibia_in_sensor = Eigen::Vector3d::UnitZ();  ///< k^{S_T}, unit, tibia sensor frame
  bool converged = false;                ///< both axes received updates (and, for PCA, eigenvalues are separated)
  bool identifiable = false;             ///< both axes identifiable
  bool femur_axis_identifiable = false;  ///< l alone (a pure hinge motion identifies l but not k)
  bool tibia_axis_identifiable = false;  ///< k alone
  std::string termination;
  int iterations = 0;         ///< blocks used for updates
  double final_cost = 0.0;    ///< mean squared relative rate not explained by l (rad^2/s^2)
  double residual_rms = 0.0;  ///< sqrt of final_cost
  int samples_used = 0;
  double eigenvalue_ratio = 0.0;  ///< second / first eigenvalue of the l scatter (iterative: of the unit vectors)
  double remainder_eigenvalue_ratio = 0.0;  ///< the same for the k scatter of the remainder
  int tibia_iterations = 0;                 ///< iterative: blocks used for k updates (iterations counts l updates)
  int remainder_samples_used = 0;           ///< samples above min_remainder_rate_rad_s used for k
};

/// The per-sample quantities both estimators work on, computed (and the inputs checked) once per window: a
/// resampled window (two_axes_uncertainty.h's bootstrap) indexes into them (estimate_two_axes_resampled) instead of
/// recomputing them, with bit-identical axes and flags.
struct TwoAxesRates {
  Series3 relative_in_femur;                      ///< omega_r^{S_F} = -omega_F + R^{S_F S_T} omega_T, rad/s
  Eigen::VectorXd relative_rate;                  ///< |omega_r|, rad/s
  Series3 relative_unit;                          ///< omega_r / |omega_r| (zero where |omega_r| = 0)
  std::vector<Eigen::Matrix3d> tibia_from_femur;  ///< R_t^{S_T S_F}
  double femur_rate_rms = 0.0;                    ///< RMS of omega_F over the window (the "no motion" message)
  double tibia_rate_rms = 0.0;                    ///< RMS of omega_T
};

/// Checks the inputs (sizes, finite rates within core/physical_limits.h's +-4000 deg/s, unit quaternions; an
/// InputError naming the series otherwise) and computes the rates.
TwoAxesRates two_axes_rates(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                            const RotationSeries& tibia_sensor_from_femur_sensor);

/// Iterative, block-wise estimate (Norden et al. 2018).
TwoAxesResult estimate_two_axes(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                const RotationSeries& tibia_sensor_from_femur_sensor,
                                const TwoAxesOptions& options = {});

/// Batch optimum of the same criterion: principal eigenvector of sum omega_r omega_r^T in the femur sensor
/// frame, then of the remainder's scatter in the tibia sensor frame.
TwoAxesResult estimate_two_axes_pca(const Series3& omega_femur_in_sensor, const Series3& omega_tibia_in_sensor,
                                    const RotationSeries& tibia_sensor_from_femur_sensor,
                                    const TwoAxesOptions& options = {});

/// The same two estimators on rates computed once (two_axes_rates).
TwoAxesResult estimate_two_axes(const TwoAxesRates& rates, const TwoAxesOptions& options = {});
TwoAxesResult estimate_two_axes_pca(const TwoAxesRates& rates, const TwoAxesOptions& options = {});

/// A bootstrap replicate: estimate_two_axes (batch false) or estimate_two_axes_pca (batch true) on the samples
/// idx[0], idx[1], ... of `rates`, without copying them. The axes, block counts, eigenvalue ratios and flags are
/// those of the estimator on the inputs resampled at idx, to the bit; final_cost, residual_rms, samples_used and
/// termination are not computed (left at their defaults).
TwoAxesResult estimate_two_axes_resampled(const TwoAxesRates& rates, const std::vector<Eigen::Index>& idx, bool batch,
                                          const TwoAxesOptions& options = {});

}  // namespace imualign
