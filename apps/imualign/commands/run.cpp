// `imualign run STUDY.yaml`: the whole validation pipeline, then the statistics and the report.
#include <fmt/format.h>

#include <malloc.h>

#include <chrono>
#include <cstdio>
#include <thread>

#include "commands/command.h"
#include "commands/run_outputs.h"
#include "imualign/core/fault_injection.h"
#include "imualign/core/text.h"
#include "imualign/io/study/study_reader.h"
#include "imualign/pipeline/pipeline.h"

namespace imualign::cli {
namespace {

struct RunOptions {
  std::string study;
  int jobs = 0;  // 0: all cores
  std::string output;
  bool no_report = false;
  std::string plan;
  std::string paper_values;
};

double seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

int run(const RunOptions& o, const GlobalOptions& global) {
  // One malloc arena for the whole process (set before any thread starts): the study's stages run on short-lived
  // threads, and with an arena per thread the memory one stage frees (the read buffers, the markers once tracked)
  // is not reused by the next stage's threads, so the resident peak is the sum of all stages. Measured on 180
  // trials: 231 -> 164 MB peak, the same time (BENCHMARKS.md). A sweep keeps glibc's arenas per thread: its two
  // workers allocate all the time, and one shared arena costs it ~4 %.
  mallopt(M_ARENA_MAX, 1);
  const auto t0 = std::chrono::steady_clock::now();
  LoadedStudy loaded = read_study(o.study);
  if (!o.output.empty()) loaded.output_dir = o.output;
  if (global.verbose)
    std::fprintf(stderr, "imualign: read %zu trials of %s (%.3f s)\n", loaded.study.trials.size(),
                 loaded.study_file.c_str(), seconds_since(t0));
  // What the readers of lab files decided (a rate the data overrule, values read as gaps): said, not hidden.
  if (!global.quiet)
    for (const TrialInventory& inv : loaded.inventory)
      for (const FileInventory& f : inv.files)
        for (const std::string& w : f.warnings)
          std::fprintf(stderr, "imualign: warning: %s: %s\n", escape_for_terminal(f.file).c_str(),
                       escape_for_terminal(w).c_str());
  // Every check that does not need the results runs before the pipeline: output location, plan, published values.
  RunOutputs outputs(loaded, {.write_report = !o.no_report,
                              .verbose = global.verbose,
                              .analysis_plan = o.plan,
                              .paper_values = o.paper_values});

  PipelineRunOptions run_options;
  run_options.jobs = o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  run_options.max_trial_alignment_spread_deg = loaded.limits.alignment_spread_deg;
  fault_point("pipeline");
  // Nothing after the pipeline reads the markers (the outputs use the trials' ids and factors): release them as
  // soon as each trial is tracked, for the memory of a large study.
  const PipelineResult result = run_pipeline_releasing_markers(loaded.study, loaded.pipeline, run_options);
  if (global.verbose)
    for (const auto& t : result.timings) std::fprintf(stderr, "imualign: %-24s %.3f s\n", t.stage.c_str(), t.seconds);

  const auto t_write = std::chrono::steady_clock::now();
  outputs.write(result);
  if (global.verbose) std::fprintf(stderr, "imualign: %-24s %.3f s\n", "outputs", seconds_since(t_write));
  const double elapsed = seconds_since(t0);
  if (!global.quiet)
    std::printf("%zu windows x models in %zu trials; %zu flagged; results in %s (%.2f s)\n", result.windows.size(),
                loaded.study.trials.size(), result.flagged.size(), loaded.output_dir.c_str(), elapsed);
  return kSuccess;
}

const CommandRegistration run_registration{
    "run", "Run the validation pipeline, statistics and report on a study",
    [](CLI::App& sub, const GlobalOptions& global) {
      auto o = std::make_shared<RunOptions>();
      sub.add_option("study", o->study, "study.yaml of the study folder")->required();
      sub.add_option("-j,--jobs", o->jobs, "Worker threads (default: all cores); results do not depend on it")
          ->check(integer_from_to(0, kMaxJobs));
      sub.add_option("-o,--output", o->output, "Output folder (default: the study's `output`)");
      sub.add_option("--plan", o->plan, "Analysis plan YAML (default: the study's `analysis:`, else the paper's plan)");
      sub.add_option("--paper-values", o->paper_values,
                     "The paper's published values YAML (default: built in; $IMUALIGN_CONFIG_DIR/paper-values.yaml "
                     "overrides)");
      sub.add_flag("--no-report", o->no_report, "Write tables and statistics only");
      return [o, &global] { return run(*o, global); };
    }};

}  // namespace
}  // namespace imualign::cli
