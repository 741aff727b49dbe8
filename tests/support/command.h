#pragma once
// Running the imualign binary from tests (its path comes from CTest's IMUALIGN_BINARY).
#include <filesystem>
#include <string>

namespace imualign::testing {

struct CommandResult {
  int exit_code = -1;
  std::string out;  ///< standard output
  std::string err;  ///< standard error
};

/// Path of the imualign binary under test; fails the test when CTest did not provide it.
std::string imualign_binary();

/// Runs `imualign <arguments>` through the shell (arguments are passed as written) and captures both streams.
CommandResult run_imualign(const std::string& arguments);

/// A fresh empty folder under the system temp dir, removed when the object goes away.
class TempDir {
 public:
  explicit TempDir(const std::string& tag);
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

/// Whole file as a string (empty when missing).
std::string read_text(const std::filesystem::path& path);

}  // namespace imualign::testing
