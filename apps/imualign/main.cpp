// imualign: validation of inertial-sensor-to-bone alignment of the knee (Weygers et al. 2021).
#include <fmt/format.h>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <map>
#include <memory>

#include "commands/command.h"
#include "imualign/core/error.h"
#include "imualign/core/text.h"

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

/// One stderr line `imualign: error: <message>`, control bytes and invalid UTF-8 of input files escaped.
void print_error(const std::string& message) {
  std::fprintf(stderr, "imualign: error: %s\n", escape_for_terminal(message).c_str());
}

/// A CLI11 usage error as one line naming the help of the subcommand it concerns.
void print_usage_error(const CLI::App& app, const CLI::ParseError& e) {
  std::string help = "imualign";
  for (const CLI::App* sub = &app; !sub->get_subcommands().empty();) {
    sub = sub->get_subcommands().back();
    help += " " + sub->get_name();
  }
  std::string message = e.what();
  std::replace(message.begin(), message.end(), '\n', ' ');
  print_error(fmt::format("{} (see '{} --help')", message, help));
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
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    print_usage_error(app, e);
    return kUsage;
  }

  try {
    for (auto& [name, action] : actions)
      if (app.got_subcommand(name)) return action();
  } catch (const InputError& e) {
    print_error(e.what());
    return kInvalidInput;
  } catch (const RuntimeFailure& e) {
    print_error(e.what());
    return kRuntimeFailure;
  } catch (const std::exception& e) {
    print_error(std::string("internal: ") + e.what());
    return kRuntimeFailure;
  }
  return kUsage;
}
