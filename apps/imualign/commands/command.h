#pragma once
// Subcommand registry: each commands/<name>.cpp registers itself, so adding a subcommand touches one file.
#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace imualign::cli {

struct GlobalOptions {
  bool quiet = false;    ///< only errors on stderr
  bool verbose = false;  ///< stage-by-stage progress on stderr
};

/// Exit codes of every subcommand.
enum ExitCode : int { kSuccess = 0, kUsage = 1, kInvalidInput = 2, kRuntimeFailure = 3 };

/// A subcommand's setup: declare options on `sub` and return the action run after parsing.
using CommandSetup = std::function<std::function<int()>(CLI::App& sub, const GlobalOptions& global)>;

struct CommandRegistration {
  CommandRegistration(std::string name, std::string description, CommandSetup setup);
};

}  // namespace imualign::cli
