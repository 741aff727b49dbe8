// sweep.yaml parsing: the documented format, and every error names the file, the line and what was expected.
#include "imualign/io/sweep/sweep_yaml.h"

#include <gtest/gtest.h>

#include <string>

#include "imualign/core/error.h"

namespace imualign {
namespace {

const char* const kValid = R"(format: imualign-sweep/1
preset: paper
seed: 18446744073709551615
replicates: 4
seeding: common
models: [hinge_norm, two_axes_pca]
grid:
  windows.length: [250, 500]
  noise.marker_noise_m: [0.0001, 0.0003]
  alignment: [pooled, per_trial]
  remove_bias: [true, false]
  plane: horizontal
random:
  count: 5
  params:
    knee.femur_frontal_offset_deg: {uniform: [-5, 5]}
    excitation: {choice: [slow, fast]}
)";

TEST(SweepYaml, ParsesTheDocumentedFormat) {
  const SweepPlan plan = parse_sweep_yaml(kValid, "sweep.yaml");
  EXPECT_EQ(plan.file, "sweep.yaml");
  EXPECT_EQ(plan.preset, "paper");
  EXPECT_EQ(plan.seed, 18446744073709551615ULL);
  EXPECT_EQ(plan.replicates, 4);
  EXPECT_EQ(plan.seeding, SweepSeeding::common);
  EXPECT_EQ(plan.models, (std::vector<ModelKind>{ModelKind::hinge_norm, ModelKind::two_axes_pca}));
  ASSERT_EQ(plan.grid.size(), 5u);
  EXPECT_EQ(plan.grid[0].key, "windows.length");
  EXPECT_EQ(plan.grid[0].values, (std::vector<SweepValue>{250.0, 500.0}));
  EXPECT_EQ(plan.grid[3].values, (std::vector<SweepValue>{std::string("true"), std::string("false")}));
  EXPECT_EQ(plan.grid[4].values, (std::vector<SweepValue>{std::string("horizontal")})) << "a scalar is one level";
  EXPECT_EQ(plan.random_count, 5);
  ASSERT_EQ(plan.random.size(), 2u);
  EXPECT_EQ(plan.random[0].kind, RandomAxis::Kind::uniform);
  EXPECT_EQ(plan.random[0].lo, -5.0);
  EXPECT_EQ(plan.random[1].kind, RandomAxis::Kind::choice);
  EXPECT_EQ(cell_count(plan), 2u * 2 * 2 * 2 * 5);
}

TEST(SweepYaml, DefaultsNeedOnlyTheFormat) {
  const SweepPlan plan = parse_sweep_yaml("format: imualign-sweep/1\n", "s.yaml");
  EXPECT_EQ(plan.preset, "paper");
  EXPECT_EQ(plan.replicates, 1);
  EXPECT_EQ(cell_count(plan), 1u);
}

struct BadCase {
  const char* name;
  std::string yaml;
  long line;
  const char* message_part;
};

class SweepYamlError : public ::testing::TestWithParam<BadCase> {};

TEST_P(SweepYamlError, NamesFileLineAndProblem) {
  const BadCase& c = GetParam();
  try {
    parse_sweep_yaml(c.yaml, "bad.yaml");
    FAIL() << "accepted: " << c.yaml;
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "bad.yaml");
    EXPECT_EQ(e.line(), c.line) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.message_part), std::string::npos) << e.what();
  }
}

const std::string kHead = "format: imualign-sweep/1\n";

INSTANTIATE_TEST_SUITE_P(
    Cases, SweepYamlError,
    ::testing::Values(
        BadCase{"wrong_format", "format: imualign-sweep/2\n", 1, "expected 'imualign-sweep/1'"},
        BadCase{"missing_format", "seed: 3\n", 1, "missing key 'format'"},
        BadCase{"unknown_top_key", kHead + "replicate: 3\n", 2, "did you mean 'replicates'"},
        BadCase{"unknown_parameter", kHead + "grid:\n  noise.marker_mm: [0.1]\n", 3,
                "unknown sweep parameter 'noise.marker_mm'; did you mean 'noise.marker_noise_m'"},
        BadCase{"name_for_number", kHead + "grid:\n  windows.length: [250, long]\n", 3, "expected a number"},
        BadCase{"fraction_for_integer", kHead + "grid:\n  windows.count: [2.5]\n", 3, "expected an integer"},
        BadCase{"out_of_range", kHead + "grid:\n  noise.marker_noise_m: [-0.1]\n", 3, "expected a value in [0, "},
        BadCase{"bad_choice", kHead + "grid:\n  alignment: [pooled, averaged]\n", 3,
                "expected one of pooled, per_trial, found 'averaged'"},
        BadCase{"bad_bool", kHead + "grid:\n  remove_bias: [yes please]\n", 3, "expected true or false"},
        BadCase{"repeated_value", kHead + "grid:\n  rom_deg: [60, 60]\n", 3, "listed twice"},
        BadCase{"duplicate_grid_key", kHead + "grid:\n  rom_deg: [60]\n  rom_deg: [90]\n", 4, "duplicate key"},
        BadCase{"empty_list", kHead + "grid:\n  rom_deg: []\n", 3, "at least one value"},
        BadCase{"nested_list", kHead + "grid:\n  rom_deg: {a: 1}\n", 3, "expected a list of values"},
        BadCase{"random_and_grid",
                kHead + "grid:\n  rom_deg: [60]\nrandom:\n  count: 2\n  params:\n    rom_deg: "
                        "{uniform: [50, 70]}\n",
                7, "already swept in grid"},
        BadCase{"uniform_on_choice", kHead + "random:\n  count: 2\n  params:\n    plane: {uniform: [0, 1]}\n", 5,
                "uniform needs a numeric parameter"},
        BadCase{"uniform_reversed", kHead + "random:\n  count: 2\n  params:\n    rom_deg: {uniform: [90, 60]}\n", 5,
                "lo <= hi"},
        BadCase{"unknown_law", kHead + "random:\n  count: 2\n  params:\n    rom_deg: {normal: [90, 6]}\n", 5,
                "unknown key 'normal'"},
        BadCase{"zero_draws", kHead + "random:\n  count: 0\n  params:\n    rom_deg: {uniform: [60, 90]}\n", 3,
                "at least 1 draw"},
        BadCase{"negative_seed", kHead + "seed: -4\n", 2, "non-negative integer"},
        BadCase{"zero_replicates", kHead + "replicates: 0\n", 2, "at least 1"},
        BadCase{"unknown_preset", kHead + "preset: cadaver\n", 2, "expected one of"},
        BadCase{"unknown_model", kHead + "models: [hinge]\n", 2, "expected one of"},
        BadCase{"syntax", kHead + "grid: [\n", 3, "invalid YAML"}),
    [](const ::testing::TestParamInfo<BadCase>& p) { return std::string(p.param.name); });

}  // namespace
}  // namespace imualign
