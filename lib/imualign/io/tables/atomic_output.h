#pragma once
// Outputs that appear whole or not at all: every file is written under a temporary name in its final folder
// and renamed into place only after all files of the batch were written.
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>
#include <vector>

namespace imualign {

class AtomicOutputBatch {
 public:
  explicit AtomicOutputBatch(std::filesystem::path folder);
  ~AtomicOutputBatch();  ///< removes temporaries of an uncommitted batch
  AtomicOutputBatch(const AtomicOutputBatch&) = delete;
  AtomicOutputBatch& operator=(const AtomicOutputBatch&) = delete;

  /// Writes `content` to a temporary beside folder/relative_name; throws RuntimeFailure on an I/O error.
  void add(const std::string& relative_name, const std::string& content);
  /// The same, the content written by `write` piece by piece (a large table need not be held whole in memory).
  void add(const std::string& relative_name, const std::function<void(std::ostream&)>& write);
  /// Renames every temporary to its final name (creating the folder first).
  void commit();

 private:
  std::filesystem::path folder_;
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> staged_;  // temporary, final
  bool committed_ = false;
};

}  // namespace imualign

namespace imualign {

/// A results folder built whole beside its final place and swapped in with one rename, so that a failure at any
/// point (a stage, the report, the swap itself) leaves the previous folder byte-identical, and readers never see
/// new and old files side by side.
///
/// The staging folder is a hidden sibling of the final folder (same file system, so the swap is a rename): the
/// constructor creates it, which also proves before any work is done that the location is writable. commit()
/// exchanges it with the existing folder atomically (renameat2 RENAME_EXCHANGE) or, on a file system without
/// exchange, renames the old folder aside, renames the new one in and restores the old one if that fails; the
/// previous folder is removed only after the new one is in place. An uncommitted staging folder is removed by the
/// destructor.
class StagedFolder {
 public:
  /// Throws InputError when `final_dir` exists and is not a folder, and RuntimeFailure when the staging folder
  /// cannot be created.
  explicit StagedFolder(std::filesystem::path final_dir);
  ~StagedFolder();
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;

  /// Where the new folder's files are written.
  const std::filesystem::path& path() const { return staging_; }
  const std::filesystem::path& final_path() const { return final_; }
  /// Swaps the staging folder into place; throws RuntimeFailure (and leaves the previous folder as it was) when
  /// that is not possible.
  void commit();

 private:
  std::filesystem::path final_;
  std::filesystem::path staging_;
  bool committed_ = false;
};

}  // namespace imualign
