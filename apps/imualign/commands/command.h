#pragma once
// Subcommand registry: each commands/<name>.cpp registers itself, so adding a subcommand touches one file.
#include <CLI/CLI.hpp>
#include <charconv>
#include <cstdint>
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

/// A check for an integer option: from `lo` to `hi`; the message says so, e.g. "--jobs: must be an integer from 0
/// to 1024, found '-1'" (CLI11's own range checks print doubles of up to 309 digits).
inline CLI::Validator integer_from_to(std::int64_t lo, std::uint64_t hi) {
  return CLI::Validator(
      [lo, hi](std::string& text) -> std::string {
        const char* b = text.data();
        const char* e = b + text.size();
        bool ok = false;
        if (b != e && *b == '-') {
          std::int64_t v = 0;
          const auto [p, ec] = std::from_chars(b, e, v);
          ok = ec == std::errc() && p == e && v >= lo;
        } else {
          if (b != e && *b == '+') ++b;
          std::uint64_t v = 0;
          const auto [p, ec] = std::from_chars(b, e, v);
          ok = b != e && ec == std::errc() && p == e && v <= hi && (lo <= 0 || v >= static_cast<std::uint64_t>(lo));
        }
        if (ok) return {};
        return "must be an integer from " + std::to_string(lo) + " to " + std::to_string(hi) + ", found '" + text + "'";
      },
      "INT in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
}

/// Upper bound of --jobs: far above any machine's cores, low enough that a typo cannot start a million threads.
inline constexpr std::uint64_t kMaxJobs = 1024;

struct CommandRegistration {
  CommandRegistration(std::string name, std::string description, CommandSetup setup);
};

}  // namespace imualign::cli
