// imualign: validation of inertial-sensor-to-bone alignment of the knee (Weygers et al. 2021).
#include <fmt/format.h>
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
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

namespace {

/// glibc gives freed memory back to the kernel eagerly: blocks over 128 KiB are mmapped and unmapped one by one,
/// and the heap is trimmed whenever 128 KiB are free at its top. A study or sweep allocates and frees the same few
/// MB of trial arrays again and again, so every trial faulted its pages in afresh. Page faults are expensive on
/// virtual machines: a sweep of 144 trials spent 0.9 s of its 3.1 s CPU in them (BENCHMARKS.md). Freed memory is
/// now kept for reuse; the peak resident size does not change, since it is what the largest step needs.
void keep_freed_memory() {
  mallopt(M_MMAP_THRESHOLD, 32 << 20);  // the largest value glibc accepts; bigger blocks are still mmapped
  mallopt(M_TRIM_THRESHOLD, 1 << 30);   // trim the heap only once 1 GiB is free at its top
  mallopt(M_TOP_PAD, 64 << 20);         // grow the heap in 64 MiB steps
}

/// Even memory that is kept costs one page fault per 4 KiB page the first time it is touched, about 12 us each on
/// this kind of virtual machine (against 0.8 us per page when the kernel fills a range in one call): the sample
/// study took 6,500 faults, a quarter of its wall time. Transparent huge pages map 2 MiB per fault. The kernel gives
/// them to memory that asks (the usual `madvise` mode), and glibc asks only under GLIBC_TUNABLES
/// glibc.malloc.hugetlb=1, which cannot be set from inside the process. So the heap's first stretch is asked for
/// here: one allocation grows the heap by the 64 MiB top pad set above, and that range is advised before it is
/// used. The sample study now takes ~900 faults and a quarter less wall time, with 2-4 MB more resident
/// (BENCHMARKS.md, "Round 2, fifth part"). Growth past the first stretch has ordinary pages. Where the kernel has no
/// huge pages, madvise fails and nothing changes.
void advise_huge_pages_for_heap() {
  constexpr std::uintptr_t kHugePage = std::uintptr_t{2} << 20;
  void* probe = std::malloc(1 << 20);  // below the mmap threshold: from the heap, which grows by it and the pad
  if (probe == nullptr) return;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(probe) + kHugePage - 1) & ~(kHugePage - 1);
  const std::uintptr_t end = reinterpret_cast<std::uintptr_t>(sbrk(0)) & ~(kHugePage - 1);
  if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
  std::free(probe);
}

}  // namespace

int main(int argc, char** argv) {
  keep_freed_memory();
  advise_huge_pages_for_heap();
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
