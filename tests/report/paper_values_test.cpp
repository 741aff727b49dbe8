// The published values travel inside the binary; a file only overrides them.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "imualign/core/error.h"
#include "imualign/core/file_read.h"
#include "imualign/report/paper_values.h"
#include "support/matchers.h"

namespace imualign::report {
namespace {

namespace fs = std::filesystem;

TEST(PaperValues, BuiltInCopyIsTheConfigFile) {
  const std::string file = imualign::testing::source_path("config/paper-values.yaml");
  EXPECT_EQ(std::string(embedded_paper_values_yaml()), read_text_file(file, file));
  const PaperValues built_in = builtin_paper_values();
  const PaperValues loaded = load_paper_values(file);
  EXPECT_EQ(built_in.source, kBuiltinPaperValues);
  EXPECT_EQ(built_in.citation, loaded.citation);
  ASSERT_EQ(built_in.cells.size(), loaded.cells.size());
  for (const auto& [key, cell] : loaded.cells) {
    ASSERT_NE(built_in.cell(key), nullptr) << key;
    EXPECT_EQ(built_in.cell(key)->mean_deg, cell.mean_deg) << key;
    EXPECT_EQ(built_in.cell(key)->sd_deg, cell.sd_deg) << key;
  }
  EXPECT_EQ(built_in.findings.size(), loaded.findings.size());
}

TEST(PaperValues, ResolutionOrderIsExplicitFileThenConfigDirThenBuiltIn) {
  const fs::path dir = fs::temp_directory_path() / ("imualign-paper-values-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string text = std::string(embedded_paper_values_yaml());
  const std::string marker = "citation: ";
  const std::size_t at = text.find(marker);
  ASSERT_NE(at, std::string::npos);
  {
    std::ofstream(dir / "paper-values.yaml") << "citation: Override\n" << text.substr(text.find('\n', at) + 1);
  }
  ::unsetenv("IMUALIGN_CONFIG_DIR");
  EXPECT_EQ(resolve_paper_values().source, kBuiltinPaperValues);
  ::setenv("IMUALIGN_CONFIG_DIR", dir.c_str(), 1);
  EXPECT_EQ(resolve_paper_values().citation, "Override");
  ::setenv("IMUALIGN_CONFIG_DIR", (dir / "nothing-here").c_str(), 1);
  EXPECT_EQ(resolve_paper_values().source, kBuiltinPaperValues) << "a config dir without the file is not an error";
  ::unsetenv("IMUALIGN_CONFIG_DIR");
  EXPECT_EQ(resolve_paper_values(dir / "paper-values.yaml").citation, "Override");
  EXPECT_THROW(resolve_paper_values(dir / "missing.yaml"), InputError) << "an explicit file must exist";
  fs::remove_all(dir);
}

TEST(PaperValues, ParseErrorsNameTheFileAndLine) {
  try {
    parse_paper_values("citation: x\ncells:\n  - model: hinge_norm\n    mean_deg: [\n", "pv.yaml");
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "pv.yaml");
    EXPECT_GT(e.line(), 0);
  }
}

}  // namespace
}  // namespace imualign::report
