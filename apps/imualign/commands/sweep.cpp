// imualign sweep sweep.yaml [--out DIR] [--jobs N] [--shard I/N] [--resume]: many phantom studies in memory,
// one tidy table (docs/sweeps.md).
#include <fmt/format.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <set>
#include <thread>

#include "commands/command.h"
#include "imualign/core/error.h"
#include "imualign/io/sweep/sweep_output.h"
#include "imualign/io/sweep/sweep_yaml.h"
#include "imualign/sweep/sweep_parameters.h"
#include "imualign/sweep/sweep_runner.h"
#include "imualign/sweep/sweep_unit.h"

namespace imualign::cli {
namespace {

// Exit code of a sweep stopped by SIGINT/SIGTERM (the shell's 128 + SIGINT); the table holds whole units.
constexpr int kInterrupted = 130;

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the stop flag is set from a signal handler");

extern "C" void on_stop_signal(int) {
  g_stop.store(true);
  // A second Ctrl-C ends the process at once.
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

struct SweepCommandOptions {
  std::string sweep_file;
  std::string out;
  int jobs = 0;
  std::string shard = "1/1";
  bool resume = false;
  bool list_parameters = false;
  bool dry_run = false;
};

std::string kind_text(const SweepParameterSpec& s) {
  switch (s.kind) {
    case SweepValueKind::real:
      return "number";
    case SweepValueKind::integer:
      return "integer";
    case SweepValueKind::boolean:
      return "true|false";
    case SweepValueKind::choice: {
      std::string c;
      for (const auto& x : s.choices) c += (c.empty() ? "" : "|") + x;
      return c;
    }
  }
  return "";
}

int list_parameters() {
  std::string group;
  for (const SweepParameterSpec& s : sweep_parameters()) {
    if (s.group != group) std::printf("%s# %s\n", group.empty() ? "" : "\n", (group = s.group).c_str());
    std::string range;
    if (s.kind == SweepValueKind::real || s.kind == SweepValueKind::integer)
      range = fmt::format(" [{}, {}]{}", to_string(s.min), to_string(s.max),
                          s.unit.empty() || s.unit == "-" ? "" : " " + s.unit);
    std::printf("%-44s %s%s  %s\n", s.key.c_str(), kind_text(s).c_str(), range.c_str(), s.description.c_str());
  }
  return kSuccess;
}

std::string duration_text(double seconds) {
  const auto s = static_cast<long>(seconds + 0.5);
  return s >= 3600 ? fmt::format("{}:{:02d}:{:02d}", s / 3600, (s / 60) % 60, s % 60)
                   : fmt::format("{}:{:02d}", s / 60, s % 60);
}

int run_sweep_command(const SweepCommandOptions& o, const GlobalOptions& global) {
  if (o.list_parameters) return list_parameters();
  if (o.sweep_file.empty()) throw InputError("sweep: give a sweep file (or --list-parameters)");
  const SweepPlan plan = read_sweep_yaml(o.sweep_file);
  const SweepShard shard = parse_shard(o.shard);
  const int jobs = o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const std::filesystem::path out =
      o.out.empty() ? std::filesystem::path(o.sweep_file).stem() : std::filesystem::path(o.out);

  // Every cell is configured and validated before anything runs or is written.
  std::vector<SweepUnitSetup> setups;
  setups.reserve(cell_count(plan));
  for (std::size_t c = 0; c < cell_count(plan); ++c) setups.push_back(sweep_unit_setup(plan, sweep_cell(plan, c)));

  const std::vector<std::size_t> shard_list = shard_units(plan, shard);
  if (o.dry_run || global.verbose) {
    std::fprintf(stderr, "sweep %s: plan %s, %zu cells x %d replicates = %zu units; shard %d/%d: %zu units\n",
                 plan.file.c_str(), plan_hash(plan).c_str(), cell_count(plan), plan.replicates, unit_count(plan),
                 shard.index, shard.count, shard_list.size());
    if (o.dry_run) return kSuccess;
  }

  SweepTableWriter writer =
      o.resume ? SweepTableWriter::resume(out, plan, shard) : SweepTableWriter::create(out, plan, shard);
  const std::set<std::size_t> finished(writer.finished_units().begin(), writer.finished_units().end());
  std::vector<std::size_t> pending;
  for (std::size_t u : shard_list)
    if (!finished.count(u)) pending.push_back(u);
  if (o.resume && !global.quiet)
    std::fprintf(stderr, "sweep: resuming %s: %zu of %zu units done, %zu to run\n", out.string().c_str(),
                 finished.size(), shard_list.size(), pending.size());

  g_stop.store(false);
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);

  const bool progress = !global.quiet && ::isatty(STDERR_FILENO);
  const auto t0 = std::chrono::steady_clock::now();
  auto last_print = t0 - std::chrono::seconds(1);
  std::size_t written = 0;
  std::size_t trials = 0;
  struct UnitText {
    std::string rows;
    int trials = 0;
  };
  auto work = [&](std::size_t p) {
    const SweepUnit unit = sweep_unit(plan, pending[p]);
    try {
      const SweepUnitOutput result = run_sweep_unit(setups[unit.cell], unit);
      return UnitText{sweep_csv_rows(plan, sweep_cell(plan, unit.cell), unit, result.result, result.truth),
                      result.trials};
    } catch (const InputError& e) {
      throw InputError(plan.file, 0,
                       fmt::format("unit {} (cell {}, replicate {}, seed {}): {}", unit.index, unit.cell,
                                   unit.replicate, unit.seed, e.what()));
    }
  };
  auto sink = [&](std::size_t p, UnitText&& text) {
    writer.append(pending[p], text.rows);
    ++written;
    trials += static_cast<std::size_t>(text.trials);
    if (!progress) return;
    const auto now = std::chrono::steady_clock::now();
    constexpr auto kProgressInterval = std::chrono::milliseconds(250);  // readable, not flickering
    if (now - last_print < kProgressInterval && written < pending.size()) return;
    last_print = now;
    const double elapsed = std::chrono::duration<double>(now - t0).count();
    const double rate = written / std::max(elapsed, 1e-9);
    std::fprintf(stderr, "\r\033[Ksweep: %zu/%zu units (%.0f%%), %.2f units/s, %.0f trials/min, ETA %s",
                 finished.size() + written, shard_list.size(),
                 100.0 * static_cast<double>(finished.size() + written) / static_cast<double>(shard_list.size()), rate,
                 60.0 * trials / std::max(elapsed, 1e-9),
                 duration_text(static_cast<double>(pending.size() - written) / std::max(rate, 1e-9)).c_str());
  };

  OrderedRunSummary summary;
  try {
    summary = run_in_order<UnitText>(pending.size(), OrderedRunOptions{jobs, 0, &g_stop}, work, sink);
  } catch (...) {
    if (progress) std::fputc('\n', stderr);
    writer.close(false, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    throw;
  }
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (progress) std::fputc('\n', stderr);
  const bool complete = finished.size() + written == shard_list.size();
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  writer.close(complete, elapsed);
  if (summary.stopped || !complete) {
    std::fprintf(stderr,
                 "imualign: interrupted: %s holds %zu of %zu units of this shard (whole units only); "
                 "continue with --resume\n",
                 (out / kSweepCsv).string().c_str(), finished.size() + written, shard_list.size());
    return kInterrupted;
  }
  if (!global.quiet)
    std::fprintf(stderr, "sweep: %zu units (%zu trials) in %.1f s (%.0f trials/min) -> %s\n", written, trials, elapsed,
                 60.0 * trials / std::max(elapsed, 1e-9), (out / kSweepCsv).string().c_str());
  return kSuccess;
}

const CommandRegistration sweep_registration{
    "sweep", "Run a sweep of phantom studies over parameters (sweep.yaml) into one table",
    [](CLI::App& sub, const GlobalOptions& global) -> std::function<int()> {
      auto options = std::make_shared<SweepCommandOptions>();
      sub.add_option("sweep", options->sweep_file, "Sweep file (format imualign-sweep/1, see docs/sweeps.md)");
      sub.add_option("--out", options->out, "Output folder (default: the sweep file's name without extension)");
      sub.add_option("-j,--jobs", options->jobs, "Worker threads (default: all cores); results do not depend on it")
          ->check(integer_from_to(0, kMaxJobs));
      sub.add_option("--shard", options->shard, "Run only part I of N (I/N, 1-based), e.g. for a Slurm array")
          ->check(CLI::Validator(
              [](std::string& text) -> std::string {
                try {
                  parse_shard(text);
                  return {};
                } catch (const InputError&) {
                  return "expected I/N with 1 <= I <= N, e.g. 3/8, found '" + text + "'";
                }
              },
              "I/N"));
      sub.add_flag("--resume", options->resume, "Continue an interrupted sweep in --out, skipping finished units");
      sub.add_flag("--dry-run", options->dry_run, "Validate the plan and print its size; run nothing");
      sub.add_flag("--list-parameters", options->list_parameters, "Print every sweepable parameter and exit");
      return [options, &global] { return run_sweep_command(*options, global); };
    }};

}  // namespace
}  // namespace imualign::cli
