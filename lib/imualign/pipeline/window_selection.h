#pragma once
// Where a trial's analysis windows lie: the paper's consecutive windows, explicit starts, or windows placed only
// where both bones move (`windows: select: active`), for recordings with rests (standing, pauses) between the
// movements.
#include <string>
#include <vector>

#include "imualign/core/series.h"
#include "imualign/core/study.h"

namespace imualign {

struct ActiveWindowOptions {
  int length = 500;  ///< samples per window
  /// A sample is active when the gyroscope rate norm of both bones is at least this (rad/s). 0.3 rad/s (17 deg/s)
  /// is well above the bias and noise of a still MEMS gyroscope (< 0.02 rad/s) and below the slowest knee
  /// movement of the paper's design (a 60 deg swing in about 4 s, ~0.5 rad/s peak).
  double min_rate_rad_s = 0.3;
  /// A window is placed where at least this fraction of its samples are active: "most of the window".
  double min_active_fraction = 0.8;
  int min_gap = 0;    ///< samples between the end of one window and the start of the next
  int max_count = 0;  ///< at most this many windows per trial (the first ones); 0: no limit
  void validate() const;  ///< throws std::invalid_argument
};

/// Per-sample activity: 1 where both rates are finite and their norms reach min_rate_rad_s.
ValidMask active_samples(const Series3& gyr_femur_rad_s, const Series3& gyr_tibia_rad_s, double min_rate_rad_s);

/// First samples of non-overlapping windows placed greedily from the start of the recording: a window is taken at
/// the first position where its active fraction reaches min_active_fraction, the next search starts min_gap samples
/// after its end. Both series must have the same number of rows (std::invalid_argument otherwise).
std::vector<int> select_active_windows(const Series3& gyr_femur_rad_s, const Series3& gyr_tibia_rad_s,
                                       const ActiveWindowOptions& options);

/// The first samples of a trial's windows under the study's placement, in increasing order, the active selection on
/// the recorded rates. Throws InputError for a trial without explicit starts, or a window that does not fit in the
/// trial.
std::vector<int> trial_window_starts(const WindowSpec& spec, const Trial& trial);

/// The same with the active selection on the given rates (the trial's, as the models see them).
std::vector<int> trial_window_starts(const WindowSpec& spec, const Trial& trial, const Series3& gyr_femur_rad_s,
                                     const Series3& gyr_tibia_rad_s);

/// The windows `run` uses for a trial: the active selection on the rates the models see, low-passed when
/// `lowpass_hz` > 0 (pipeline.models; a skin-mounted sensor's wobble would otherwise make a standing period look
/// active), so `check`, the marker-based and the marker-free paths place the same windows.
std::vector<int> model_window_starts(const WindowSpec& spec, const Trial& trial, double sample_rate_hz,
                                     double lowpass_hz, int lowpass_order);

}  // namespace imualign
