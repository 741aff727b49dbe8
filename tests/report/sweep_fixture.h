#pragma once
// A tiny sweep run with the real binary (IMUALIGN_BINARY) for the sweep report tests: on the noise-free "hinge"
// preset (a pure hinge about the anatomical flexion axis), a near-perfect estimator's femur error against the
// anatomical axis equals the femur's frontal offset, so knee.femur_frontal_offset_deg: [0, 8] moves the error by
// 8°, while windows.length: [450, 500] changes it by thousandths of a degree. A random tibia offset adds a
// random numeric parameter. 2 x 2 grid x 2 draws x 5 replicates = 40 units of one 7-s trial: well under a second.
#include <filesystem>
#include <fstream>
#include <string>

#include "support/command.h"

namespace imualign::testing {

inline constexpr const char* kTinySweepYaml = R"(format: imualign-sweep/1
preset: hinge
seed: 14
replicates: 5
models: [hinge_norm, two_axes]
grid:
  trial_duration_s: 7
  windows.offset: 150
  windows.count: 1
  plane: vertical
  excitation: slow
  rom_deg: 60
  knee.femur_frontal_offset_deg: [0, 8]
  windows.length: [450, 500]
random:
  count: 2
  params:
    knee.tibia_frontal_offset_deg: {uniform: [-3, 3]}
)";
inline constexpr std::size_t kTinySweepUnits = 40;

/// Runs the tiny sweep into `dir` (sweep.yaml, sweep.csv, sweep.json, sweep.journal); "" on success, else the
/// command's stderr.
inline std::string run_tiny_sweep(const std::filesystem::path& dir) {
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "sweep.yaml") << kTinySweepYaml;
  const CommandResult r = run_imualign("--quiet sweep '" + (dir / "sweep.yaml").string() + "' --out '" +
                                       (dir / "out").string() + "' --jobs 2");
  return r.exit_code == 0 ? std::string() : r.err + " (exit " + std::to_string(r.exit_code) + ")";
}

}  // namespace imualign::testing
