// `imualign simulate OUT [--seed N] [--preset NAME] [--axial-rotation-deg A] [--layout study|is2b] [--duration-s S]
// [--trials ID,...] [--force]`: writes a digital cadaver phantom study (the paper's 18 trials, or those named) with its
// truth.yaml to the folder OUT, as an imualign-study/1 folder (default) or as an IS2B dataset folder
// (docs/formats/is2b.md).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>

#include "commands/command.h"
#include "imualign/core/error.h"
#include "imualign/io/study/is2b_dataset.h"
#include "imualign/io/study/study_writer.h"
#include "imualign/simulation/phantom.h"

namespace imualign::cli {
namespace {

struct SimulateOptions {
  std::string out;
  std::uint64_t seed = 1;
  std::string preset = "paper";
  std::optional<double> axial_rotation_deg;  ///< knee_2dof preset: amplitude of the independent axial rotation
  std::string layout = "study";
  double duration_s = 0.0;          ///< 0: the preset's trial_duration_s
  std::vector<std::string> trials;  ///< empty: every trial of the design
  bool force = false;
};

int simulate(const SimulateOptions& o, const GlobalOptions& global) {
  const auto start = std::chrono::steady_clock::now();
  if (o.axial_rotation_deg && o.preset != "knee_2dof")
    throw InputError(fmt::format("--axial-rotation-deg applies to --preset knee_2dof only (preset is {})", o.preset));
  PhantomConfig config = o.axial_rotation_deg ? knee_2dof_preset(*o.axial_rotation_deg) : phantom_preset(o.preset);
  if (o.duration_s > 0.0) {
    config.trial_duration_s = o.duration_s;
    const long samples = std::lround(o.duration_s * config.sample_rate_hz);
    const long needed = config.windows.offset + static_cast<long>(config.windows.count) * config.windows.length;
    if (samples < needed)
      throw InputError("--duration-s", 0,
                       fmt::format("{} s gives {} samples at {} Hz; the preset's windows need {} ({} x {} from {})",
                                   o.duration_s, samples, config.sample_rate_hz, needed, config.windows.count,
                                   config.windows.length, config.windows.offset));
  }
  std::vector<std::string> known;
  for (const TrialInfo& t : phantom_trial_design(config)) known.push_back(t.id);
  for (const std::string& id : o.trials)
    if (std::find(known.begin(), known.end(), id) == known.end())
      throw InputError("--trials", 0,
                       fmt::format("no trial '{}' in the design of preset {} ({} to {})", id, o.preset, known.front(),
                                   known.back()));
  if (global.verbose) fmt::print(stderr, "simulating preset {} with seed {}\n", o.preset, o.seed);
  const PhantomStudy phantom = simulate_phantom(config, o.seed, [&](const TrialInfo& t) {
    return o.trials.empty() || std::find(o.trials.begin(), o.trials.end(), t.id) != o.trials.end();
  });
  if (o.layout == "is2b") {
    const MatVersion version = mat73_supported() ? MatVersion::mat73 : MatVersion::mat5;
    write_is2b_phantom(phantom, o.out, version, o.force);
    if (!global.quiet) {
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      fmt::print("wrote {} (IS2B layout, MAT {}; {} trials, preset {}, seed {}) in {:.2f} s; truth in {}/truth.yaml\n",
                 o.out, version == MatVersion::mat73 ? "v7.3" : "v5", phantom.study.trials.size(), o.preset, o.seed,
                 seconds, o.out);
      std::fflush(stdout);
    }
    return kSuccess;
  }
  StudyWriteOptions write;
  write.replace_existing = o.force;
  write.comments = {fmt::format("imualign phantom study, preset {}, seed {}; truth in truth.yaml", o.preset, o.seed),
                    fmt::format("regenerate: imualign simulate <folder> --preset {} --seed {}", o.preset, o.seed)};
  write_phantom_study(phantom, o.out, write);
  if (!global.quiet) {
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    fmt::print("wrote {} ({} trials, preset {}, seed {}) in {:.2f} s; truth in {}/truth.yaml\n", o.out,
               phantom.study.trials.size(), o.preset, o.seed, seconds, o.out);
    std::fflush(stdout);
  }
  return kSuccess;
}

const CommandRegistration simulate_registration{
    "simulate",
    "Write a digital cadaver phantom study (3 planes x 3 excitations x 2 RoM, 30 s at 100 Hz) with truth.yaml",
    [](CLI::App& sub, const GlobalOptions& global) {
      auto o = std::make_shared<SimulateOptions>();
      sub.add_option("out", o->out, "study folder to create")->required();
      sub.add_option("--seed", o->seed, "random seed; the same seed gives the same bytes")
          ->default_val(1)
          ->check(integer_from_to(0, UINT64_MAX));
      std::string presets;
      for (const std::string& p : phantom_preset_names()) presets += (presets.empty() ? "" : ", ") + p;
      sub.add_option("--preset", o->preset, "phantom preset: " + presets)
          ->default_val("paper")
          ->check(CLI::IsMember(phantom_preset_names()));
      sub.add_option("--axial-rotation-deg", o->axial_rotation_deg,
                     fmt::format("knee_2dof preset: amplitude of the independent tibial axial rotation, deg "
                                 "(default {}, at most {})",
                                 kKnee2DofAxialRotationDeg, kMaxKnee2DofAxialRotationDeg))
          ->check(CLI::Range(0.0, kMaxKnee2DofAxialRotationDeg));
      sub.add_option("--layout", o->layout,
                     "study: an imualign-study/1 folder; is2b: the IS2B dataset layout (.mat files, ct.mat, align.mat)")
          ->default_val("study")
          ->check(CLI::IsMember({"study", "is2b"}));
      sub.add_option("--duration-s", o->duration_s, "length of every trial in seconds (default: the preset's, 30)")
          ->check(CLI::Range(1.0, 3600.0));
      sub.add_option("--trials", o->trials, "simulate only these trials of the design, e.g. T01,T05 (default: all)")
          ->delimiter(',');
      sub.add_flag("--force", o->force, "replace OUT when it already holds a study (its results/ included)");
      return [o, &global] { return simulate(*o, global); };
    }};

}  // namespace
}  // namespace imualign::cli
