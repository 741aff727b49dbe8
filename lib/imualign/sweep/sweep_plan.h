#pragma once
// A sweep plan: a base phantom preset, a grid and/or random draws over sweep parameters (see
// sweep_parameters.h), and replicates. The plan is enumerated deterministically into cells (one combination
// of parameter values) and units (cell x replicate); every unit has a seed derived from the sweep seed.
#include <cstddef>
#include <cstdint>
#include <string>
#include <variant>
#include <vector>

#include "imualign/core/study.h"

namespace imualign {

/// A parameter value: a number (integers are exact doubles) or a name (choices, booleans "true"/"false").
using SweepValue = std::variant<double, std::string>;

/// Canonical text of a value: numbers with 17 significant digits trimmed ("0.3", "500"), names as they are.
std::string to_string(const SweepValue& value);

/// One grid axis: the levels of one parameter, in the order given.
struct GridAxis {
  std::string key;
  std::vector<SweepValue> values;
};

/// One randomly drawn parameter: uniform on [lo, hi] (numbers; integers inclusive) or a uniform choice.
struct RandomAxis {
  enum class Kind { uniform, choice };
  std::string key;
  Kind kind = Kind::uniform;
  double lo = 0.0;
  double hi = 0.0;
  std::vector<SweepValue> choices;
};

/// How unit seeds are derived. per_unit: from (sweep seed, cell, replicate), so every cell gets independent
/// phantom data. common: from (sweep seed, replicate) only, so replicate r of every cell shares one random
/// stream (common random numbers: differences between cells are the factor's effect, not sampling noise).
enum class SweepSeeding { per_unit, common };

struct SweepPlan {
  std::string file;              ///< sweep.yaml as named in messages
  std::string preset = "paper";  ///< base phantom preset (simulation/phantom.h)
  std::uint64_t seed = 1;        ///< sweep seed
  int replicates = 1;            ///< phantom studies per cell
  SweepSeeding seeding = SweepSeeding::per_unit;
  std::vector<ModelKind> models;   ///< models run in every unit; empty: the study default
  std::vector<GridAxis> grid;      ///< crossed; the last axis varies fastest
  int random_count = 0;            ///< draws per grid combination (0: no random section)
  std::vector<RandomAxis> random;  ///< drawn per draw index, crossed with the grid

  /// Checks keys, value kinds and ranges against the parameter registry and that no key appears twice;
  /// throws InputError naming the key.
  void validate() const;
};

/// One cell: a value for every swept key, in column order (grid keys, then random keys).
struct SweepCell {
  std::size_t index = 0;
  std::vector<std::pair<std::string, SweepValue>> values;
};

/// One unit of work: one phantom study of one cell.
struct SweepUnit {
  std::size_t index = 0;  ///< cell * replicates + replicate
  std::size_t cell = 0;
  int replicate = 0;
  std::uint64_t seed = 0;  ///< phantom seed of this unit
};

/// Part I (1-based) of N: the units whose index modulo N equals I - 1 (round robin, so shards get similar mixes
/// of cheap and expensive cells).
struct SweepShard {
  int index = 1;
  int count = 1;
  bool contains(std::size_t unit) const {
    return unit % static_cast<std::size_t>(count) == static_cast<std::size_t>(index - 1);
  }
};

/// "I/N" with 1 <= I <= N; throws InputError otherwise.
SweepShard parse_shard(const std::string& text);

/// Swept keys in column order: grid keys, then random keys.
std::vector<std::string> swept_keys(const SweepPlan& plan);

std::size_t cell_count(const SweepPlan& plan);
std::size_t unit_count(const SweepPlan& plan);

/// Cell `index` (0-based, < cell_count): grid combination index / random_count, draw index % random_count.
SweepCell sweep_cell(const SweepPlan& plan, std::size_t index);

/// Unit `index` (0-based, < unit_count) with its seed.
SweepUnit sweep_unit(const SweepPlan& plan, std::size_t index);

/// The indices of the units in `shard`, ascending.
std::vector<std::size_t> shard_units(const SweepPlan& plan, const SweepShard& shard);

/// splitmix64 (Steele, Lea & Flood 2014): x + 0x9e3779b97f4a7c15, then the two xor-shift-multiply rounds.
std::uint64_t splitmix64(std::uint64_t x);

/// Phantom seed of a unit: splitmix64(splitmix64(splitmix64(seed) ^ cell) ^ replicate); cell = 0 for common seeding.
std::uint64_t unit_seed(std::uint64_t sweep_seed, std::uint64_t cell, std::uint64_t replicate);

/// Uniform double in [0, 1) for random draw `draw` of random axis `axis`:
/// splitmix64(splitmix64(splitmix64(seed ^ 0x52414e444f4d2121) ^ draw) ^ axis), top 53 bits.
double random_unit_interval(std::uint64_t sweep_seed, std::uint64_t draw, std::uint64_t axis);

/// Canonical one-line-per-fact text of the plan (everything that determines the units and their results,
/// not the file name): what the plan hash is taken over.
std::string canonical_text(const SweepPlan& plan);

/// 16 hex digits of FNV-1a 64 over canonical_text: shards of one plan share it.
std::string plan_hash(const SweepPlan& plan);

/// FNV-1a 64 of arbitrary bytes.
std::uint64_t fnv1a64(const void* data, std::size_t size, std::uint64_t hash = 0xcbf29ce484222325ULL);

}  // namespace imualign
