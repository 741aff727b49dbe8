#include "imualign/io/tables/atomic_output.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <stdio.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>

#include "imualign/core/error.h"
#include "imualign/core/fault_injection.h"

namespace imualign {

AtomicOutputBatch::AtomicOutputBatch(std::filesystem::path folder) : folder_(std::move(folder)) {}

AtomicOutputBatch::~AtomicOutputBatch() {
  if (committed_) return;
  std::error_code ec;
  for (const auto& [tmp, final_path] : staged_) std::filesystem::remove(tmp, ec);
}

void AtomicOutputBatch::add(const std::string& relative_name, const std::string& content) {
  add(relative_name, [&](std::ostream& out) { out.write(content.data(), static_cast<std::streamsize>(content.size())); });
}

void AtomicOutputBatch::add(const std::string& relative_name, const std::function<void(std::ostream&)>& write) {
  const std::filesystem::path final_path = folder_ / relative_name;
  std::error_code ec;
  std::filesystem::create_directories(final_path.parent_path(), ec);
  if (ec) throw RuntimeFailure(fmt::format("{}: cannot create folder: {}", final_path.parent_path().string(), ec.message()));
  const std::filesystem::path tmp =
      final_path.parent_path() / fmt::format(".{}.partial-{}", final_path.filename().string(), ::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw RuntimeFailure(fmt::format("{}: cannot open for writing", tmp.string()));
    write(out);
    out.flush();
    if (!out) throw RuntimeFailure(fmt::format("{}: write failed", tmp.string()));
  }
  staged_.emplace_back(tmp, final_path);
}

void AtomicOutputBatch::commit() {
  for (const auto& [tmp, final_path] : staged_) {
    std::error_code ec;
    std::filesystem::rename(tmp, final_path, ec);
    if (ec) throw RuntimeFailure(fmt::format("{}: cannot rename into place: {}", final_path.string(), ec.message()));
  }
  committed_ = true;
}

namespace {

namespace fs = std::filesystem;

/// A sibling of `final_dir` that no other run uses: .<name>.<tag>-<pid>-<random>.
fs::path sibling(const fs::path& final_dir, const char* tag) {
  static std::mt19937_64 rng{std::random_device{}()};
  const fs::path parent = final_dir.parent_path().empty() ? fs::path(".") : final_dir.parent_path();
  return parent / fmt::format(".{}.{}-{}-{:x}", final_dir.filename().string(), tag, ::getpid(), rng() & 0xffffffu);
}

fs::path without_trailing_separator(fs::path p) {
  p = p.lexically_normal();
  if (p.filename().empty() && p.has_parent_path()) p = p.parent_path();
  return p;
}

void rename_or_throw(const fs::path& from, const fs::path& to, std::string_view fault) {
  if (fault_injected(fault)) throw RuntimeFailure(fmt::format("injected failure at {}", fault));
  if (std::rename(from.c_str(), to.c_str()) != 0)
    throw RuntimeFailure(
        fmt::format("{}: cannot rename {} into place: {}", to.string(), from.string(), std::strerror(errno)));
}

}  // namespace

StagedFolder::StagedFolder(fs::path final_dir) : final_(without_trailing_separator(std::move(final_dir))) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(final_, ec);
  if (fs::exists(st) && !fs::is_directory(st))
    throw InputError(final_.string(), 0, "output exists and is not a folder");
  const fs::path parent = final_.parent_path().empty() ? fs::path(".") : final_.parent_path();
  fs::create_directories(parent, ec);
  if (ec) throw RuntimeFailure(fmt::format("{}: cannot create folder: {}", parent.string(), ec.message()));
  staging_ = sibling(final_, "staging");
  if (!fs::create_directory(staging_, ec) || ec)
    throw RuntimeFailure(fmt::format("{}: cannot create the results folder here: {}", parent.string(),
                                     ec ? ec.message() : "it exists"));
}

StagedFolder::~StagedFolder() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void StagedFolder::commit() {
  fault_point("commit");
  std::error_code ec;
  if (!fs::exists(fs::symlink_status(final_, ec))) {
    rename_or_throw(staging_, final_, "commit.rename");
    committed_ = true;
    return;
  }
  // Exchange: one system call, atomic; afterwards staging_ names the previous results.
  bool exchanged = false;
  if (!fault_injected("commit.no_exchange")) {
    if (fault_injected("commit.exchange")) throw RuntimeFailure("injected failure at commit.exchange");
    if (::renameat2(AT_FDCWD, staging_.c_str(), AT_FDCWD, final_.c_str(), RENAME_EXCHANGE) == 0) {
      exchanged = true;
    } else if (errno != EINVAL && errno != ENOSYS && errno != ENOTSUP) {
      throw RuntimeFailure(
          fmt::format("{}: cannot swap the new results into place: {}", final_.string(), std::strerror(errno)));
    }
  }
  if (exchanged) {
    committed_ = true;
    fs::remove_all(staging_, ec);  // the previous results; a failure to remove them leaves a hidden folder only
    return;
  }
  // No exchange on this file system: old aside, new in, old back if that fails.
  const fs::path aside = sibling(final_, "previous");
  rename_or_throw(final_, aside, "commit.aside");
  try {
    rename_or_throw(staging_, final_, "commit.fallback");
  } catch (...) {
    if (std::rename(aside.c_str(), final_.c_str()) != 0)
      throw RuntimeFailure(fmt::format("{}: the new results could not be renamed into place and the previous results "
                                       "could not be restored; they are in {}",
                                       final_.string(), aside.string()));
    throw;
  }
  committed_ = true;
  fs::remove_all(aside, ec);
}

}  // namespace imualign
