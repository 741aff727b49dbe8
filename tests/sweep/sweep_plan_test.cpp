// Sweep plans: enumeration of cells and units, seeds, shards, random draws, the plan hash.
#include "imualign/sweep/sweep_plan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <set>
#include <stdexcept>

#include "imualign/core/error.h"
#include "imualign/sweep/sweep_parameters.h"
#include "imualign/sweep/sweep_runner.h"

namespace imualign {
namespace {

SweepPlan grid_plan() {
  SweepPlan plan;
  plan.file = "sweep.yaml";
  plan.seed = 42;
  plan.replicates = 3;
  plan.grid = {{"windows.length", {250.0, 500.0}},
               {"alignment", {std::string("pooled"), std::string("per_trial")}},
               {"noise.marker_noise_m", {0.0001, 0.0003, 0.001}}};
  return plan;
}

TEST(SplitMix64, MatchesTheReferenceSequence) {
  // Steele, Lea & Flood 2014 / Vigna's splitmix64.c: state 0 gives 0xe220a8397b1dcdaf, then 0x6e789e6aa1b965f4.
  EXPECT_EQ(splitmix64(0), 0xe220a8397b1dcdafULL);
  EXPECT_EQ(splitmix64(0x9e3779b97f4a7c15ULL), 0x6e789e6aa1b965f4ULL);
}

TEST(SweepPlan, CellsAreTheCrossedGridWithTheLastAxisFastest) {
  const SweepPlan plan = grid_plan();
  plan.validate();
  ASSERT_EQ(cell_count(plan), 12u);
  ASSERT_EQ(unit_count(plan), 36u);
  std::set<std::vector<std::string>> combinations;
  for (std::size_t c = 0; c < cell_count(plan); ++c) {
    const SweepCell cell = sweep_cell(plan, c);
    ASSERT_EQ(cell.values.size(), 3u);
    std::vector<std::string> text;
    for (const auto& [key, value] : cell.values) text.push_back(to_string(value));
    combinations.insert(text);
  }
  EXPECT_EQ(combinations.size(), 12u) << "every combination exactly once";
  const SweepCell c7 = sweep_cell(plan, 7);  // 7 = 1 * 6 + 0 * 3 + 1
  EXPECT_EQ(to_string(c7.values[0].second), "500");
  EXPECT_EQ(to_string(c7.values[1].second), "pooled");
  EXPECT_EQ(to_string(c7.values[2].second), "0.0003");
}

TEST(SweepPlan, UnitsAreCellTimesReplicateWithDistinctReproducibleSeeds) {
  const SweepPlan plan = grid_plan();
  std::set<std::uint64_t> seeds;
  for (std::size_t u = 0; u < unit_count(plan); ++u) {
    const SweepUnit unit = sweep_unit(plan, u);
    EXPECT_EQ(unit.cell * 3 + static_cast<std::size_t>(unit.replicate), u);
    EXPECT_EQ(unit.seed, unit_seed(42, unit.cell, static_cast<std::uint64_t>(unit.replicate)));
    EXPECT_EQ(unit.seed, sweep_unit(plan, u).seed);
    seeds.insert(unit.seed);
  }
  EXPECT_EQ(seeds.size(), unit_count(plan));
  SweepPlan other = plan;
  other.seed = 43;
  EXPECT_NE(sweep_unit(other, 5).seed, sweep_unit(plan, 5).seed);
}

TEST(SweepPlan, CommonSeedingSharesOneStreamPerReplicate) {
  SweepPlan plan = grid_plan();
  plan.seeding = SweepSeeding::common;
  for (std::size_t c = 1; c < cell_count(plan); ++c)
    for (int r = 0; r < plan.replicates; ++r)
      EXPECT_EQ(sweep_unit(plan, c * 3 + static_cast<std::size_t>(r)).seed,
                sweep_unit(plan, static_cast<std::size_t>(r)).seed);
  EXPECT_NE(sweep_unit(plan, 0).seed, sweep_unit(plan, 1).seed);
}

TEST(SweepPlan, ShardsPartitionTheUnits) {
  const SweepPlan plan = grid_plan();
  for (int n : {1, 2, 5, 36, 40}) {
    std::vector<int> owner(unit_count(plan), 0);
    for (int i = 1; i <= n; ++i)
      for (std::size_t u : shard_units(plan, SweepShard{i, n})) {
        EXPECT_TRUE((SweepShard{i, n}.contains(u)));
        ++owner[u];
      }
    EXPECT_TRUE(std::all_of(owner.begin(), owner.end(), [](int k) { return k == 1; })) << n << " shards";
  }
}

TEST(SweepPlan, ParseShardAcceptsOnlyIOverN) {
  EXPECT_EQ(parse_shard("3/8").index, 3);
  EXPECT_EQ(parse_shard("3/8").count, 8);
  for (const char* bad : {"0/4", "5/4", "1", "a/b", "1/0", "-1/2", "1/2/3", ""})
    EXPECT_THROW(parse_shard(bad), InputError) << bad;
}

TEST(SweepPlan, RandomDrawsAreInRangeReproducibleAndUniform) {
  SweepPlan plan;
  plan.seed = 7;
  plan.random_count = 2000;
  plan.random = {{"knee.femur_frontal_offset_deg", RandomAxis::Kind::uniform, -5.0, 5.0, {}},
                 {"windows.count", RandomAxis::Kind::uniform, 2.0, 4.0, {}},
                 {"excitation", RandomAxis::Kind::choice, 0, 0, {std::string("slow"), std::string("fast")}}};
  plan.validate();
  double sum = 0.0;
  std::set<double> counts;
  int slow = 0;
  for (std::size_t c = 0; c < cell_count(plan); ++c) {
    const SweepCell cell = sweep_cell(plan, c);
    const double offset = std::get<double>(cell.values[0].second);
    const double count = std::get<double>(cell.values[1].second);
    EXPECT_GE(offset, -5.0);
    EXPECT_LT(offset, 5.0);
    EXPECT_EQ(count, std::floor(count));
    counts.insert(count);
    slow += std::get<std::string>(cell.values[2].second) == "slow";
    sum += offset;
  }
  EXPECT_EQ(counts, (std::set<double>{2.0, 3.0, 4.0})) << "integer draws cover [lo, hi] inclusive";
  // Mean of 2000 uniform draws on [-5, 5]: sd 10/sqrt(12 * 2000) = 0.065; 4 sd.
  constexpr double kMeanTolerance = 0.26;
  EXPECT_NEAR(sum / 2000.0, 0.0, kMeanTolerance);
  // Binomial(2000, 0.5): sd 22.4; 4 sd.
  constexpr int kChoiceTolerance = 90;
  EXPECT_NEAR(slow, 1000, kChoiceTolerance);
  EXPECT_EQ(to_string(sweep_cell(plan, 17).values[0].second), to_string(sweep_cell(plan, 17).values[0].second));
}

TEST(SweepPlan, RandomDrawsAreCrossedWithTheGrid) {
  SweepPlan plan;
  plan.grid = {{"alignment", {std::string("pooled"), std::string("per_trial")}}};
  plan.random_count = 3;
  plan.random = {{"noise.marker_noise_m", RandomAxis::Kind::uniform, 0.0, 0.001, {}}};
  ASSERT_EQ(cell_count(plan), 6u);
  for (std::size_t d = 0; d < 3; ++d)
    EXPECT_EQ(to_string(sweep_cell(plan, d).values[1].second), to_string(sweep_cell(plan, 3 + d).values[1].second));
  EXPECT_NE(to_string(sweep_cell(plan, 0).values[1].second), to_string(sweep_cell(plan, 1).values[1].second));
}

TEST(SweepPlan, HashChangesWithTheContentNotTheFileName) {
  const SweepPlan plan = grid_plan();
  SweepPlan renamed = plan;
  renamed.file = "elsewhere/sweep.yaml";
  EXPECT_EQ(plan_hash(plan), plan_hash(renamed));
  SweepPlan changed = plan;
  std::get<double>(changed.grid[2].values[1]) = 0.0004;
  EXPECT_NE(plan_hash(plan), plan_hash(changed));
  SweepPlan more = plan;
  more.replicates = 4;
  EXPECT_NE(plan_hash(plan), plan_hash(more));
  EXPECT_EQ(plan_hash(plan).size(), 16u);
}

TEST(SweepPlan, ValidateNamesBadKeysAndValues) {
  SweepPlan plan = grid_plan();
  plan.grid.push_back({"noise.marker_mm", {0.1}});
  EXPECT_THROW(plan.validate(), InputError);
  plan = grid_plan();
  // A named value: GCC 12 warns falsely (maybe-uninitialized) on moving a temporary variant into the vector.
  const SweepValue name_value = std::string("long");
  plan.grid[0].values.push_back(name_value);
  try {
    plan.validate();
    FAIL() << "a name for a numeric parameter must be rejected";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("windows.length"), std::string::npos) << e.what();
  }
  plan = grid_plan();
  plan.grid[0].values.assign(1, SweepValue(250.5));
  EXPECT_THROW(plan.validate(), InputError) << "windows.length must be an integer";
}

TEST(SweepParameters, EveryKeyIsUniqueAndAppliesToTheSetup) {
  std::set<std::string> keys;
  for (const SweepParameterSpec& s : sweep_parameters()) {
    EXPECT_TRUE(keys.insert(s.key).second) << s.key;
    EXPECT_TRUE(s.apply) << s.key;
    EXPECT_FALSE(s.description.empty()) << s.key;
  }
  for (const char* k : {"noise.marker_noise_m", "windows.length", "rom_deg", "plane", "excitation", "alignment",
                        "hinge.solver", "two_axes.block_size"})
    EXPECT_NE(find_sweep_parameter(k), nullptr) << k;
  SweepUnitSetup setup;
  find_sweep_parameter("noise.marker_noise_m")->apply(setup, 0.002);
  find_sweep_parameter("rom_deg")->apply(setup, 90.0);
  find_sweep_parameter("plane")->apply(setup, std::string("horizontal"));
  find_sweep_parameter("alignment")->apply(setup, std::string("per_trial"));
  find_sweep_parameter("two_axes.block_size")->apply(setup, 11.0);
  find_sweep_parameter("geometry.femur_length_m")->apply(setup, 0.43);
  EXPECT_EQ(setup.phantom.noise.marker_noise_m, 0.002);
  EXPECT_EQ(setup.phantom.rom_deg, std::vector<double>{90.0});
  EXPECT_EQ(setup.planes, std::vector<MovementPlane>{MovementPlane::horizontal});
  EXPECT_EQ(setup.pipeline.alignment_mode, AlignmentMode::per_trial);
  EXPECT_EQ(setup.pipeline.two_axes.block_size, 11);
  EXPECT_EQ(setup.phantom.geometry.femur_length_m.min, 0.43);
  EXPECT_EQ(setup.phantom.geometry.femur_length_m.max, 0.43);
}

TEST(OrderedRunner, SinksInOrderWhateverTheThreadCount) {
  for (int jobs : {1, 2, 7}) {
    std::vector<std::size_t> order;
    const auto summary = run_in_order<std::size_t>(
        50, OrderedRunOptions{jobs, 3, nullptr},
        [](std::size_t p) {
          // Uneven work so completions arrive out of order.
          volatile double x = 0;
          for (std::size_t i = 0; i < (p % 5) * 20000; ++i) x = x + std::sqrt(static_cast<double>(i));
          return p * p;
        },
        [&](std::size_t p, std::size_t&& v) {
          EXPECT_EQ(v, p * p);
          order.push_back(p);
        });
    EXPECT_EQ(summary.sunk, 50u);
    ASSERT_EQ(order.size(), 50u);
    for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(order[i], i) << jobs << " jobs";
  }
}

TEST(OrderedRunner, StopKeepsAWholePrefix) {
  std::atomic<bool> stop{false};
  std::vector<std::size_t> order;
  const auto summary = run_in_order<int>(
      1000, OrderedRunOptions{2, 0, &stop}, [](std::size_t) { return 1; },
      [&](std::size_t p, int&&) {
        order.push_back(p);
        if (p == 9) stop = true;
      });
  EXPECT_TRUE(summary.stopped);
  EXPECT_GE(summary.sunk, 10u);
  EXPECT_LT(summary.sunk, 1000u);
  for (std::size_t i = 0; i < order.size(); ++i) EXPECT_EQ(order[i], i);
}

TEST(OrderedRunner, RethrowsTheFirstFailureAfterSinkingWhatCameBefore) {
  std::vector<std::size_t> order;
  EXPECT_THROW(run_in_order<int>(
                   100, OrderedRunOptions{2, 0, nullptr},
                   [](std::size_t p) -> int {
                     if (p == 20) throw InputError("unit 20 broken");
                     return 0;
                   },
                   [&](std::size_t p, int&&) { order.push_back(p); }),
               InputError);
  ASSERT_EQ(order.size(), 20u);
  EXPECT_EQ(order.back(), 19u);
}

}  // namespace
}  // namespace imualign
