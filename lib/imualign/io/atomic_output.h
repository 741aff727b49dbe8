#pragma once
// Outputs that appear whole or not at all: every file is written under a temporary name in its final folder
// and renamed into place only after all files of the batch were written.
#include <filesystem>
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
  /// Renames every temporary to its final name (creating the folder first).
  void commit();

 private:
  std::filesystem::path folder_;
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> staged_;  // temporary, final
  bool committed_ = false;
};

}  // namespace imualign
