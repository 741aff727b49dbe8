#pragma once
// Figures of the sweep report (PLplot svg device, like the study report's figures.h):
//   sweep_level_<parameter>_<model>_<axis>.svg  a grid or choice parameter: per level, the unit medians (grey dots),
//        their median (line on a numeric axis, dots for categories), IQR (band) and mean ± SD (black whiskers),
//        one panel per component; numeric levels on a numeric axis (log10 when all are positive and span a
//        factor of 10 or more), names as categories;
//   sweep_scatter_<parameter>_<model>_<axis>.svg  a random numeric parameter: unit medians against the drawn
//        value with a running median, one panel per component;
//   sweep_heat_<a>_<b>_<model>_<axis>.svg  a pair of grid parameters: median unit error (total angle) per level pair.
#include <vector>

#include "imualign/report/figures.h"
#include "imualign/report/sweep_effects.h"
#include "imualign/report/sweep_results.h"

namespace imualign::report {

/// Units in the running median of a scatter figure: a centred window over the units sorted by drawn value, of
/// max(kRunningMedianMinUnits, n / kRunningMedianFraction) units, so the line follows the trend without
/// following single specimens.
inline constexpr std::size_t kRunningMedianMinUnits = 5;
inline constexpr std::size_t kRunningMedianFraction = 10;

/// Running median of y over x: for each unit in ascending x, the median of the y of the `window` units centred on
/// it (truncated at the ends). Returns (x sorted, running median) pairs.
std::vector<std::pair<double, double>> running_median(const std::vector<double>& x, const std::vector<double>& y,
                                                      std::size_t window);

/// Level and scatter figures: one per parameter x model x axis (panels: total and the plane components).
std::vector<Figure> sweep_parameter_figures(const SweepResults& results, const std::vector<SweepEffect>& effects);
/// Heat maps: one per pair of grid parameters x model x axis, total error.
std::vector<Figure> sweep_heat_maps(const SweepResults& results);

/// A safe file/id fragment of a parameter key: letters, digits and '_' kept, '.' and others as '-'.
std::string file_fragment(const std::string& key);

}  // namespace imualign::report
