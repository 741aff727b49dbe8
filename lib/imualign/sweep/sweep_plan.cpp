#include "imualign/sweep/sweep_plan.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <set>

#include "imualign/core/error.h"
#include "imualign/sweep/sweep_parameters.h"

namespace imualign {

std::string to_string(const SweepValue& value) {
  if (const auto* s = std::get_if<std::string>(&value)) return *s;
  // Shortest text that reads back to the same double: stable, and "0.3" rather than "0.29999999999999999".
  char buffer[64];
  const auto [end, ec] =
      std::to_chars(buffer, buffer + sizeof buffer, std::get<double>(value), std::chars_format::general);
  return ec == std::errc() ? std::string(buffer, end) : fmt::format("{:.17g}", std::get<double>(value));
}

SweepShard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  auto parse = [&](std::string_view s, int& out) {
    const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
    return ec == std::errc() && ptr == s.data() + s.size() && !s.empty();
  };
  SweepShard shard;
  if (slash == std::string::npos || !parse(std::string_view(text).substr(0, slash), shard.index) ||
      !parse(std::string_view(text).substr(slash + 1), shard.count) || shard.count < 1 || shard.index < 1 ||
      shard.index > shard.count)
    throw InputError(fmt::format("--shard '{}': expected I/N with 1 <= I <= N, e.g. 3/8", text));
  return shard;
}

void SweepPlan::validate() const {
  auto fail = [&](const std::string& message) { throw InputError(file, 0, message); };
  if (replicates < 1) fail(fmt::format("replicates: expected at least 1, found {}", replicates));
  if (random_count < 0) fail("random.count: expected a non-negative count");
  if (random_count == 0 && !random.empty()) fail("random: params given but count is 0");
  std::set<std::string> seen;
  auto check_key = [&](const std::string& key) -> const SweepParameterSpec& {
    const SweepParameterSpec* spec = find_sweep_parameter(key);
    if (!spec) fail(fmt::format("unknown sweep parameter '{}'", key));
    if (!seen.insert(key).second) fail(fmt::format("sweep parameter '{}' is swept twice", key));
    return *spec;
  };
  for (const GridAxis& axis : grid) {
    const SweepParameterSpec& spec = check_key(axis.key);
    if (axis.values.empty()) fail(fmt::format("grid.{}: expected at least one value", axis.key));
    for (const SweepValue& v : axis.values)
      if (const std::string problem = check_sweep_value(spec, v); !problem.empty())
        fail(fmt::format("grid.{}: {}", axis.key, problem));
  }
  for (const RandomAxis& axis : random) {
    const SweepParameterSpec& spec = check_key(axis.key);
    if (axis.kind == RandomAxis::Kind::choice) {
      if (axis.choices.empty()) fail(fmt::format("random.params.{}: choice needs at least one value", axis.key));
      for (const SweepValue& v : axis.choices)
        if (const std::string problem = check_sweep_value(spec, v); !problem.empty())
          fail(fmt::format("random.params.{}: {}", axis.key, problem));
    } else {
      if (spec.kind != SweepValueKind::real && spec.kind != SweepValueKind::integer)
        fail(fmt::format("random.params.{}: uniform needs a numeric parameter; use choice", axis.key));
      if (!(axis.lo <= axis.hi)) fail(fmt::format("random.params.{}: uniform needs lo <= hi", axis.key));
      for (double v : {axis.lo, axis.hi})
        if (const std::string problem = check_sweep_value(spec, v); !problem.empty())
          fail(fmt::format("random.params.{}: {}", axis.key, problem));
    }
  }
}

std::vector<std::string> swept_keys(const SweepPlan& plan) {
  std::vector<std::string> keys;
  for (const auto& a : plan.grid) keys.push_back(a.key);
  for (const auto& a : plan.random) keys.push_back(a.key);
  return keys;
}

namespace {
std::size_t grid_combinations(const SweepPlan& plan) {
  std::size_t n = 1;
  for (const auto& a : plan.grid) n *= a.values.size();
  return n;
}
std::size_t draws(const SweepPlan& plan) {
  return plan.random_count > 0 ? static_cast<std::size_t>(plan.random_count) : 1;
}
}  // namespace

std::size_t cell_count(const SweepPlan& plan) {
  return grid_combinations(plan) * draws(plan);
}

std::size_t unit_count(const SweepPlan& plan) {
  return cell_count(plan) * static_cast<std::size_t>(plan.replicates);
}

SweepCell sweep_cell(const SweepPlan& plan, std::size_t index) {
  require(index < cell_count(plan), fmt::format("sweep cell {} out of range ({} cells)", index, cell_count(plan)));
  SweepCell cell;
  cell.index = index;
  const std::size_t draw = index % draws(plan);
  std::size_t combination = index / draws(plan);
  cell.values.resize(plan.grid.size());
  for (std::size_t k = plan.grid.size(); k-- > 0;) {
    const auto& axis = plan.grid[k];
    cell.values[k] = {axis.key, axis.values[combination % axis.values.size()]};
    combination /= axis.values.size();
  }
  for (std::size_t a = 0; a < plan.random.size(); ++a) {
    const RandomAxis& axis = plan.random[a];
    const double u = random_unit_interval(plan.seed, draw, a);
    SweepValue v;
    if (axis.kind == RandomAxis::Kind::choice) {
      v = axis.choices[std::min(axis.choices.size() - 1, static_cast<std::size_t>(u * axis.choices.size()))];
    } else if (find_sweep_parameter(axis.key)->kind == SweepValueKind::integer) {
      const double span = std::floor(axis.hi) - std::ceil(axis.lo) + 1.0;
      v = std::ceil(axis.lo) + std::min(span - 1.0, std::floor(u * span));
    } else {
      v = axis.lo + (axis.hi - axis.lo) * u;
    }
    cell.values.emplace_back(axis.key, std::move(v));
  }
  return cell;
}

SweepUnit sweep_unit(const SweepPlan& plan, std::size_t index) {
  require(index < unit_count(plan), fmt::format("sweep unit {} out of range ({} units)", index, unit_count(plan)));
  SweepUnit unit;
  unit.index = index;
  unit.cell = index / static_cast<std::size_t>(plan.replicates);
  unit.replicate = static_cast<int>(index % static_cast<std::size_t>(plan.replicates));
  unit.seed = unit_seed(plan.seed, plan.seeding == SweepSeeding::common ? 0 : unit.cell,
                        static_cast<std::uint64_t>(unit.replicate));
  return unit;
}

std::vector<std::size_t> shard_units(const SweepPlan& plan, const SweepShard& shard) {
  std::vector<std::size_t> units;
  const std::size_t n = unit_count(plan);
  for (std::size_t u = static_cast<std::size_t>(shard.index - 1); u < n; u += static_cast<std::size_t>(shard.count))
    units.push_back(u);
  return units;
}

std::uint64_t splitmix64(std::uint64_t x) {
  std::uint64_t z = x + 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

std::uint64_t unit_seed(std::uint64_t sweep_seed, std::uint64_t cell, std::uint64_t replicate) {
  return splitmix64(splitmix64(splitmix64(sweep_seed) ^ cell) ^ replicate);
}

double random_unit_interval(std::uint64_t sweep_seed, std::uint64_t draw, std::uint64_t axis) {
  constexpr std::uint64_t kRandomDomain = 0x52414e444f4d2121ULL;  // "RANDOM!!": keeps draws apart from unit seeds
  const std::uint64_t bits = splitmix64(splitmix64(splitmix64(sweep_seed ^ kRandomDomain) ^ draw) ^ axis);
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

std::string canonical_text(const SweepPlan& plan) {
  std::string text = "imualign-sweep/1\n";
  text += fmt::format("preset={}\nseed={}\nreplicates={}\nseeding={}\n", plan.preset, plan.seed, plan.replicates,
                      plan.seeding == SweepSeeding::common ? "common" : "per_unit");
  if (!plan.models.empty()) {
    text += "models=";
    for (std::size_t i = 0; i < plan.models.size(); ++i) text += (i ? "|" : "") + to_string(plan.models[i]);
    text += "\n";
  }
  for (const auto& a : plan.grid) {
    text += "grid." + a.key + "=";
    for (std::size_t i = 0; i < a.values.size(); ++i) text += (i ? "|" : "") + to_string(a.values[i]);
    text += "\n";
  }
  text += fmt::format("random.count={}\n", plan.random_count);
  for (const auto& a : plan.random) {
    text += "random." + a.key + "=";
    if (a.kind == RandomAxis::Kind::uniform) {
      text += "uniform:" + to_string(a.lo) + "|" + to_string(a.hi);
    } else {
      text += "choice:";
      for (std::size_t i = 0; i < a.choices.size(); ++i) text += (i ? "|" : "") + to_string(a.choices[i]);
    }
    text += "\n";
  }
  return text;
}

std::uint64_t fnv1a64(const void* data, std::size_t size, std::uint64_t hash) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < size; ++i) {
    hash ^= bytes[i];
    hash *= 0x100000001b3ULL;
  }
  return hash;
}

std::string plan_hash(const SweepPlan& plan) {
  const std::string text = canonical_text(plan);
  return fmt::format("{:016x}", fnv1a64(text.data(), text.size()));
}

}  // namespace imualign
