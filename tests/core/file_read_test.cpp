#include "imualign/core/file_read.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "imualign/core/error.h"
#include "support/command.h"

namespace imualign {
namespace {

TEST(ReadTextHead, ReturnsTheFirstBytesOrTheWholeShorterFile) {
  testing::TempDir dir("file-head");
  const auto path = dir.path() / "a.csv";
  std::ofstream(path) << "Format=7,SI-000,Lumbar\n1,2,3\n";
  EXPECT_EQ(read_text_head(path, "a.csv", 8), "Format=7");
  EXPECT_EQ(read_text_head(path, "a.csv", 1 << 16), "Format=7,SI-000,Lumbar\n1,2,3\n");
  EXPECT_EQ(read_text_head(path, "a.csv", 0), "");
}

TEST(ReadFileBytes, ReadsAWholeFileOfExactlyItsStatSize) {
  testing::TempDir dir("file-bytes");
  const auto path = dir.path() / "t.csv";
  std::string text(100000, 'x');
  text[4096] = '\n';
  std::ofstream(path) << text;
  const FileBytes bytes = read_file_bytes(path, "t.csv");
  EXPECT_EQ(bytes.view(), text);
  std::ofstream(dir.path() / "empty.csv").flush();
  EXPECT_EQ(read_file_bytes(dir.path() / "empty.csv", "empty.csv").size(), 0u);
}

TEST(ReadFileBytes, ReadsOnWhenAFileHoldsMoreThanItsStatSize) {
  // Files under /proc report size 0 and still have content: the path a file that grows while read takes.
  if (!std::filesystem::is_regular_file("/proc/self/status")) GTEST_SKIP() << "no /proc";
  const FileBytes bytes = read_file_bytes("/proc/self/status", "status");
  EXPECT_EQ(bytes.view().substr(0, 5), "Name:");
  EXPECT_EQ(read_text_file("/proc/self/status", "status").substr(0, 5), "Name:");
  EXPECT_THROW(read_file_bytes("/proc/self/status", "status", 16), InputError);  // more than the cap
}

TEST(ReadTextHead, RefusesWhatReadTextFileRefuses) {
  testing::TempDir dir("file-head");
  EXPECT_THROW(
      {
        try {
          read_text_head(dir.path(), "folder", 16);
        } catch (const InputError& e) {
          EXPECT_THAT(e.message(), ::testing::HasSubstr("is a directory"));
          throw;
        }
      },
      InputError);
  EXPECT_THROW(read_text_head(dir.path() / "missing.csv", "missing.csv", 16), InputError);
}

}  // namespace
}  // namespace imualign
