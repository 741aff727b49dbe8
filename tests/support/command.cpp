#include "support/command.h"

#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace imualign::testing {

std::string imualign_binary() {
  const char* path = std::getenv("IMUALIGN_BINARY");
  if (path == nullptr || !std::filesystem::exists(path)) {
    ADD_FAILURE() << "IMUALIGN_BINARY is not set to the imualign binary (run the tests through ctest)";
    return "imualign";
  }
  return path;
}

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

CommandResult run_imualign(const std::string& arguments) {
  TempDir capture("capture");
  const auto out_path = capture.path() / "stdout";
  const auto err_path = capture.path() / "stderr";
  const std::string command =
      "'" + imualign_binary() + "' " + arguments + " > '" + out_path.string() + "' 2> '" + err_path.string() + "' < /dev/null";
  const int status = std::system(command.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  r.out = read_text(out_path);
  r.err = read_text(err_path);
  return r;
}

TempDir::TempDir(const std::string& tag) {
  static std::atomic<int> counter{0};
  path_ = std::filesystem::temp_directory_path() /
          ("imualign-test-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
  std::filesystem::remove_all(path_);
  std::filesystem::create_directories(path_);
}

TempDir::~TempDir() {
  std::error_code ec;
  std::filesystem::remove_all(path_, ec);
}

}  // namespace imualign::testing
