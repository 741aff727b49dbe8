#pragma once
// The study report's knee-angle figure (issue 12): per trial, the optical Grood & Suntay flexion and the IMU-only
// flexion over time, read from results/angles.csv.
#include <optional>
#include <vector>

#include "imualign/report/figures.h"
#include "imualign/report/results_tables.h"

namespace imualign::report {

/// Nothing when no trial has a finite IMU-only flexion sample. The curves come from parse_knee_angle_curves, which
/// checks angles.csv's columns.
std::optional<Figure> knee_angles_figure(const std::vector<KneeAngleCurves>& trials);

}  // namespace imualign::report
