// imualign: validation of inertial-sensor-to-bone alignment of the knee (Weygers et al. 2021).
#include <fmt/format.h>

#include <cstdio>
#include <exception>
#include <map>
#include <memory>

#include "commands/command.h"
#include "imualign/core/error.h"

namespace imualign::cli {
namespace {
struct Entry {
  std::string description;
  CommandSetup setup;
};
std::map<std::string, Entry>& registry() {
  static std::map<std::string, Entry> commands;
  return commands;
}
}  // namespace

CommandRegistration::CommandRegistration(std::string name, std::string description, CommandSetup setup) {
  registry().emplace(std::move(name), Entry{std::move(description), std::move(setup)});
}

}  // namespace imualign::cli

int main(int argc, char** argv) {
  using namespace imualign;
  using namespace imualign::cli;
  CLI::App app{"imualign: validation of inertial-sensor-to-bone alignment models of the knee"};
  app.set_version_flag("--version", "imualign 0.1.0");
  app.require_subcommand(1);
  GlobalOptions global;
  app.add_flag("-q,--quiet", global.quiet, "Print only errors");
  app.add_flag("-v,--verbose", global.verbose, "Print progress of every stage");

  std::map<std::string, std::function<int()>> actions;
  for (auto& [name, entry] : registry()) {
    CLI::App* sub = app.add_subcommand(name, entry.description);
    sub->fallthrough();
    actions[name] = entry.setup(*sub, global);
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kSuccess : kUsage;
  }

  try {
    for (auto& [name, action] : actions)
      if (app.got_subcommand(name)) return action();
  } catch (const InputError& e) {
    std::fprintf(stderr, "imualign: error: %s\n", e.what());
    return kInvalidInput;
  } catch (const RuntimeFailure& e) {
    std::fprintf(stderr, "imualign: error: %s\n", e.what());
    return kRuntimeFailure;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "imualign: error: internal: %s\n", e.what());
    return kRuntimeFailure;
  }
  return kUsage;
}
