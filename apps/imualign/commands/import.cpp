// `imualign import is2b DATASET_DIR OUT [--side left|right] [--name NAME] [--window-length N] [--window-count N]
// [--window-offset N] [--force]`: converts a foreign dataset into an imualign-study/1 folder (docs/formats/is2b.md).
#include <fmt/format.h>

#include <cstdio>
#include <memory>

#include "commands/command.h"
#include "imualign/io/study/is2b_dataset.h"

namespace imualign::cli {
namespace {

struct ImportIs2bOptions {
  std::string dataset;
  std::string out;
  std::string side = "left";
  std::string name;
  WindowSpec windows;
  bool force = false;
};

int import_is2b_command(const ImportIs2bOptions& o, const GlobalOptions& global) {
  Is2bImportOptions options;
  options.side = *parse_side(o.side);
  options.name = o.name;
  options.windows = o.windows;
  options.replace_existing = o.force;
  if (global.verbose) fmt::print(stderr, "reading IS2B dataset {}\n", o.dataset);
  const Is2bImportSummary s = import_is2b(o.dataset, o.out, options);
  if (!global.quiet) {
    fmt::print("wrote {} ({} trials from {}); run it with: imualign run {}/study.yaml\n", o.out, s.study.trials.size(),
               o.dataset, o.out);
    fmt::print("reference kinematics - imualign Grood & Suntay angles (RMS, deg; details in {}/import-report.md):\n",
               o.out);
    for (const Is2bKinematicsComparison& c : s.comparison)
      fmt::print("  {:<12} flexion {:8.4f}  rotation {:8.4f}  abduction {:8.4f}  ({} of {} samples)\n", c.trial,
                 c.flexion.rms_deg, c.rotation.rms_deg, c.abduction.rms_deg, c.compared, c.samples);
    for (const std::string& w : s.warnings) fmt::print("  note: {}\n", w);
    std::fflush(stdout);
  }
  return kSuccess;
}

const CommandRegistration import_registration{
    "import", "Convert a foreign dataset into an imualign-study/1 folder (import is2b DATASET_DIR OUT)",
    [](CLI::App& sub, const GlobalOptions& global) {
      sub.require_subcommand(1);
      CLI::App* is2b = sub.add_subcommand(
          "is2b", "IS2B dataset (Weygers et al. 2021): trial .mat files, ct.mat, align.mat -> study folder");
      auto o = std::make_shared<ImportIs2bOptions>();
      is2b->add_option("dataset", o->dataset, "folder holding the trial .mat files, ct.mat and align.mat")->required();
      is2b->add_option("out", o->out, "study folder to create")->required();
      is2b->add_option("--side", o->side, "specimen side (not stored in IS2B; the IS2B limb is a left leg)")
          ->default_val("left")
          ->check(CLI::IsMember({"left", "right"}));
      is2b->add_option("--name", o->name, "study name (default: the dataset folder's name)");
      is2b->add_option("--window-length", o->windows.length, "samples per window")
          ->default_val(500)
          ->check(CLI::PositiveNumber);
      is2b->add_option("--window-count", o->windows.count, "windows per trial")
          ->default_val(4)
          ->check(CLI::PositiveNumber);
      is2b->add_option("--window-offset", o->windows.offset, "first sample of the first window")
          ->default_val(0)
          ->check(CLI::NonNegativeNumber);
      is2b->add_flag("--force", o->force, "replace OUT when it already holds a study");
      return [o, &global] { return import_is2b_command(*o, global); };
    }};

}  // namespace
}  // namespace imualign::cli
