#pragma once
// The real recordings of other labs in ../shared/real-data (beside the source tree, never copied into it).
// Tests that use them skip cleanly when the folder is absent.
#include <gtest/gtest.h>

#include <filesystem>
#include <optional>
#include <string>

namespace imualign::testing {

/// The real-data folder: $IMUALIGN_REAL_DATA if set, else <source>/../shared/real-data; nullopt when absent.
std::optional<std::filesystem::path> real_data_dir();

/// Path of a file under the real-data folder, or nullopt when the folder or the file is absent.
std::optional<std::filesystem::path> real_data_file(const std::string& relative);

}  // namespace imualign::testing

/// Declares `var` as the path of a real-data file, or skips the test when it is not there.
#define IMUALIGN_REAL_DATA_OR_SKIP(var, relative)                                              \
  const auto var##_opt = ::imualign::testing::real_data_file(relative);                           \
  if (!var##_opt) GTEST_SKIP() << "real-data file not present: " << (relative);                \
  const std::filesystem::path var = *var##_opt
