// imualign merge OUT shard1.csv ...: joins the sweep tables of the shards of one plan (docs/sweeps.md).
#include <cstdio>
#include <filesystem>

#include "commands/command.h"
#include "imualign/io/sweep/sweep_output.h"

namespace imualign::cli {
namespace {

struct MergeCommandOptions {
  std::string out;
  std::vector<std::string> shards;
};

const CommandRegistration merge_registration{
    "merge", "Join the sweep.csv tables of all shards of one sweep, checking none is missing or duplicated",
    [](CLI::App& sub, const GlobalOptions& global) -> std::function<int()> {
      auto options = std::make_shared<MergeCommandOptions>();
      sub.add_option("out", options->out, "Merged table to write (atomically)")->required();
      sub.add_option("shards", options->shards, "Shard tables (each with its sweep.json and sweep.journal beside it)")
          ->required()
          ->expected(-1);
      return [options, &global] {
        std::vector<std::filesystem::path> inputs(options->shards.begin(), options->shards.end());
        merge_sweep_tables(options->out, inputs);
        if (!global.quiet) std::fprintf(stderr, "merge: %zu shard tables -> %s\n", inputs.size(), options->out.c_str());
        return kSuccess;
      };
    }};

}  // namespace
}  // namespace imualign::cli
