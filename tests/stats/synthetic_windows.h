#pragma once
// A synthetic per-window error table with the paper's design (18 trials = 3 planes x 3 excitations x 2 RoM,
// 4 windows each) and planted effects, as a WindowsTable and as windows.csv text.
#include <fmt/format.h>

#include <cmath>
#include <string>
#include <vector>

#include "imualign/stats/windows_table.h"
#include "support/matchers.h"

namespace imualign::testing {

struct SyntheticWindowsOptions {
  std::vector<std::string> models = {"hinge_norm", "hinge_rotation", "two_axes", "two_axes_pca"};
  double plane_effect_deg = 4.0;  ///< added to hinge_norm errors in the horizontal plane (Kruskal-Wallis must see it)
  int unconverged_every = 17;     ///< every k-th row has converged = false (0: none)
  std::uint64_t seed = 20211;
};

inline stats::WindowsTable synthetic_windows(const SyntheticWindowsOptions& o = {}) {
  SeededRng rng(o.seed);
  stats::WindowsTable table;
  table.source = "synthetic";
  const std::vector<std::string> planes = {"vertical", "horizontal", "mixed"};
  const std::vector<std::string> excitations = {"slow", "fast", "mixed"};
  const std::vector<double> roms = {30.0, 60.0};
  int trial_no = 0, row_no = 0;
  for (const auto& plane : planes)
    for (const auto& excitation : excitations)
      for (double rom : roms) {
        ++trial_no;
        for (int window = 0; window < 4; ++window)
          for (const auto& model : o.models) {
            std::vector<std::string> axes = {"femur_flexion"};
            if (model == "two_axes" || model == "two_axes_pca") axes.push_back("tibia_rotation");
            const double model_shift = model == "hinge_rotation" ? 1.5 : (model == "two_axes" ? 3.0 : 0.0);
            for (const auto& axis : axes) {
              stats::WindowsRow r;
              r.trial = fmt::format("T{:02d}", trial_no);
              r.plane = plane;
              r.excitation = excitation;
              r.rom_deg = rom;
              r.window = window;
              r.model = model;
              r.axis = axis;
              const double effect = (model == "hinge_norm" && plane == "horizontal") ? o.plane_effect_deg : 0.0;
              const double nan = std::nan("");
              const double a = 0.5 + model_shift + effect + std::abs(rng.normal(1.0));
              const double b = (axis == "tibia_rotation" ? 4.0 : 0.3) + std::abs(rng.normal(0.8));
              if (axis == "femur_flexion") {
                r.err_transverse_deg = rng.uniform(0, 1) < 0.5 ? -a : a;  // signed; the plan uses |.|
                r.err_frontal_deg = rng.uniform(0, 1) < 0.5 ? -b : b;
                r.err_sagittal_deg = nan;
                r.err_deg = std::hypot(a, b);
              } else {
                r.err_transverse_deg = nan;
                r.err_sagittal_deg = -a;
                r.err_frontal_deg = b;
                r.err_deg = std::hypot(a, b);
              }
              ++row_no;
              r.converged = o.unconverged_every == 0 || row_no % o.unconverged_every != 0;
              r.line = row_no + 1;
              table.rows.push_back(r);
            }
          }
      }
  return table;
}

/// The table as the pipeline writes windows.csv (unused columns filled with plausible values).
inline std::string to_windows_csv(const stats::WindowsTable& t) {
  auto cell = [](double v) { return std::isnan(v) ? std::string() : fmt::format("{:.17g}", v); };
  std::string out =
      "trial,plane,excitation,rom_deg,window,start,model,axis,x,y,z,err_deg,err_transverse_deg,err_frontal_deg,"
      "err_sagittal_deg,sensor_x,sensor_y,sensor_z,cost,iterations,converged,extra_column\n";
  for (const auto& r : t.rows)
    out += fmt::format("{},{},{},{},{},{},{},{},1,0,0,{},{},{},{},0,0,1,0.25,12,{},x\n", r.trial, r.plane, r.excitation,
                       cell(r.rom_deg), r.window, r.window * 500, r.model, r.axis, cell(r.err_deg),
                       cell(r.err_transverse_deg), cell(r.err_frontal_deg), cell(r.err_sagittal_deg),
                       r.converged ? (r.line % 2 ? "1" : "true") : (r.line % 2 ? "0" : "false"));
  return out;
}

}  // namespace imualign::testing
