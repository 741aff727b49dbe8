#pragma once
// The study report's knee-angle figure (issue 12): per trial, the optical Grood & Suntay flexion and the IMU-only
// flexion over time, read from results/angles.csv.
#include <optional>

#include "imualign/report/figures.h"
#include "imualign/report/results_tables.h"

namespace imualign::report {

/// Nothing when angles.csv has no trial with both an IMU-only and an optical flexion sample.
/// Throws InputError for an angles.csv without the columns trial, time_s, flexion_deg, optical_flexion_deg.
std::optional<Figure> knee_angles_figure(const TextTable& angles);

}  // namespace imualign::report
