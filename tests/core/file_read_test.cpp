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
