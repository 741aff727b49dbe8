// CLI usage errors of every subcommand: exit 1 and exactly one stderr line
// `imualign: error: <what> (see 'imualign <sub> --help')`; --help and --version print normally and exit 0.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>

#include "support/command.h"

namespace imualign {
namespace {

using ::testing::EndsWith;
using ::testing::HasSubstr;
using testing::run_imualign;
using ::testing::StartsWith;

struct UsageCase {
  std::string arguments;
  std::string help;      ///< the subcommand whose --help the line names ("" for the top level)
  std::string contains;  ///< part of the message
};

void expect_usage_error(const UsageCase& c) {
  SCOPED_TRACE("imualign " + c.arguments);
  const testing::CommandResult r = run_imualign(c.arguments);
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  EXPECT_THAT(r.err, StartsWith("imualign: error: "));
  const std::string see = c.help.empty() ? "imualign" : "imualign " + c.help;
  EXPECT_THAT(r.err, EndsWith("(see '" + see + " --help')\n"));
  EXPECT_THAT(r.err, HasSubstr(c.contains));
  EXPECT_LT(r.err.size(), 300u) << "a usage error is one short line";
  EXPECT_EQ(r.out, "");
}

TEST(UsageErrors, MissingRequiredArguments) {
  for (const UsageCase& c : std::vector<UsageCase>{{"check", "check", "study is required"},
                                                   {"run", "run", "study is required"},
                                                   {"stats", "stats", "windows is required"},
                                                   {"report", "report", "results_dir is required"},
                                                   {"simulate", "simulate", "out is required"},
                                                   {"merge", "merge", "out is required"},
                                                   {"merge out.csv", "merge", "shards is required"},
                                                   {"sweep --out", "sweep", "--out"},
                                                   {"", "", "subcommand"}})
    expect_usage_error(c);
}

TEST(UsageErrors, UnknownOptions) {
  for (const std::string sub : {"check", "run", "stats", "report", "simulate", "sweep"})
    expect_usage_error({sub + " x.yaml --no-such-option", sub, "--no-such-option"});
  expect_usage_error({"merge out.csv a.csv --no-such-option", "merge", "--no-such-option"});
}

TEST(UsageErrors, BadNumbers) {
  for (const UsageCase& c : std::vector<UsageCase>{
           {"run s.yaml --jobs -1", "run", "--jobs: must be an integer from 0 to 1024, found '-1'"},
           {"run s.yaml --jobs 1025", "run", "from 0 to 1024, found '1025'"},
           {"run s.yaml --jobs abc", "run", "found 'abc'"},
           {"run s.yaml --jobs 2.5", "run", "found '2.5'"},
           {"sweep s.yaml --jobs -1", "sweep", "--jobs: must be an integer from 0 to 1024, found '-1'"},
           {"sweep s.yaml --shard 0/3", "sweep", "--shard: expected I/N with 1 <= I <= N, e.g. 3/8, found '0/3'"},
           {"sweep s.yaml --shard x", "sweep", "found 'x'"},
           {"simulate out --seed -1", "simulate", "--seed: must be an integer from 0 to 18446744073709551615"},
           {"simulate out --seed 99999999999999999999", "simulate", "found '99999999999999999999'"},
           {"simulate out --preset nope", "simulate", "nope"},
           {"report results --group-by nope", "report", "nope"}})
    expect_usage_error(c);
}

TEST(UsageErrors, HelpAndVersionPrintNormally) {
  for (const std::string args : {"--help", "run --help", "check --help", "sweep --help", "--version"}) {
    const testing::CommandResult r = run_imualign(args);
    EXPECT_EQ(r.exit_code, 0) << args << ": " << r.err;
    EXPECT_FALSE(r.out.empty()) << args;
    EXPECT_EQ(r.err, "") << args;
  }
}

}  // namespace
}  // namespace imualign
