#include "imualign/report/sweep_results.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <map>
#include <set>

#include "imualign/core/error.h"
#include "imualign/core/file_read.h"
#include "imualign/io/tables/csv.h"
#include "imualign/report/descriptives.h"
#include "imualign/core/numeric_constants.h"

namespace imualign::report {
namespace fs = std::filesystem;
namespace {

// windows.csv columns (rom_deg among them) carry 10 significant digits (io/tables/results_writer.cpp).
constexpr double kPrintedDigitsRelTol = 1e-9;
constexpr const char* kSweepOutputFormat = "imualign-sweep-output/1";  // io/sweep/sweep_output.cpp writes it

// 1-based line of the first occurrence of "key" in a JSON text, or 0.
long line_of_key(const std::string& text, const std::string& key) {
  const std::size_t pos = text.find("\"" + key + "\"");
  if (pos == std::string::npos) return 0;
  return 1 + static_cast<long>(std::count(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(pos), '\n'));
}

class JsonReader {
 public:
  JsonReader(std::string file, const std::string& text) : file_(std::move(file)), text_(text) {}
  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    throw InputError(file_, line_of_key(text_, key), message);
  }
  const nlohmann::json& at(const nlohmann::json& j, const std::string& key) const {
    if (!j.is_object() || !j.contains(key)) fail(key, fmt::format("missing \"{}\"", key));
    return j[key];
  }
  std::string string(const nlohmann::json& j, const std::string& key) const {
    const auto& v = at(j, key);
    if (!v.is_string()) fail(key, fmt::format("\"{}\" must be a string", key));
    return v.get<std::string>();
  }
  template <typename T>
  T integer(const nlohmann::json& j, const std::string& key) const {
    const auto& v = at(j, key);
    if (!v.is_number_integer() && !v.is_number_unsigned())
      fail(key, fmt::format("\"{}\" must be a non-negative integer", key));
    if (v.is_number_integer() && v.get<long long>() < 0)
      fail(key, fmt::format("\"{}\" must be a non-negative integer", key));
    return v.get<T>();
  }
  const nlohmann::json& array(const nlohmann::json& j, const std::string& key) const {
    const auto& v = at(j, key);
    if (!v.is_array()) fail(key, fmt::format("\"{}\" must be an array", key));
    return v;
  }

 private:
  std::string file_;
  const std::string& text_;
};

// A value of sweep.json as the text sweep.csv holds (shortest round-trip for numbers, as io/sweep writes both).
std::string value_text(const nlohmann::json& v) {
  if (v.is_string()) return v.get<std::string>();
  if (v.is_boolean()) return v.get<bool>() ? "true" : "false";
  char buffer[64];  // shortest round-trip text, as sweep.csv writes a parameter value (sweep_plan.h to_string)
  const auto [end, ec] = std::to_chars(buffer, buffer + sizeof buffer, v.get<double>(), std::chars_format::general);
  return ec == std::errc() ? std::string(buffer, end) : fmt::format("{:.17g}", v.get<double>());
}

bool parse_double(std::string_view s, double& out) {
  if (s.empty()) return false;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size();
}

template <typename T>
bool parse_integer(std::string_view s, T& out) {
  if (s.empty()) return false;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && p == s.data() + s.size();
}

double median_of(std::vector<double>& v) {
  if (v.empty()) return kNaN;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct UnitAccumulator {
  std::size_t cell = 0;
  int replicate = 0;
  std::uint64_t seed = 0;
  std::size_t rows = 0, unconverged = 0;
  std::set<std::string> trials;
};

}  // namespace

std::string to_string(SweepParameterKind kind) {
  switch (kind) {
    case SweepParameterKind::grid:
      return "grid";
    case SweepParameterKind::random_numeric:
      return "random_numeric";
    case SweepParameterKind::random_choice:
      return "random_choice";
  }
  return "grid";
}

bool is_sweep_folder(const fs::path& dir) {
  std::error_code ec;
  return fs::is_regular_file(dir / "sweep.json", ec) && fs::is_regular_file(dir / "sweep.csv", ec);
}

bool is_sweep_table(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::string header;
  if (!in || !std::getline(in, header)) return false;
  if (!header.empty() && header.back() == '\r') header.pop_back();
  const std::string marker = "cell,replicate,seed,trial,";
  return header.rfind(marker, 0) == 0 || header.find("," + marker) != std::string::npos;
}

SweepResults read_sweep_results(const fs::path& dir) {
  const fs::path json_path = dir / "sweep.json";
  const fs::path csv_path = dir / "sweep.csv";
  const std::string json_text = read_text_file(json_path, json_path.string());
  const std::string csv_text = read_text_file(csv_path, csv_path.string());
  SweepResults r = parse_sweep_results(json_text, json_path.string(), csv_text, csv_path.string());
  r.dir = dir;
  return r;
}

SweepResults parse_sweep_results(const std::string& json_text, const std::string& json_name, std::string_view text,
                                 const std::string& csv_name) {
  SweepResults r;
  // ---- sweep.json ----
  try {
    r.plan = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::parse_error& e) {
    const std::size_t byte = std::min<std::size_t>(e.byte, json_text.size());
    const long line = 1 + static_cast<long>(std::count(json_text.begin(),
                                                       json_text.begin() + static_cast<std::ptrdiff_t>(byte), '\n'));
    throw InputError(json_name, line, fmt::format("not valid JSON: {}", e.what()));
  } catch (const nlohmann::json::exception& e) {  // e.g. a number beyond double's range (out_of_range.406)
    throw InputError(json_name, 0, fmt::format("not valid JSON: {}", e.what()));
  }
  const JsonReader jr(json_name, json_text);
  const nlohmann::json& j = r.plan;
  if (!j.is_object()) throw InputError(json_name, 1, "not a sweep.json: the top level is not an object");
  if (jr.string(j, "format") != kSweepOutputFormat)
    jr.fail("format", fmt::format("not a sweep.json: format is not {}", kSweepOutputFormat));
  r.plan_hash = jr.string(j, "plan_hash");
  r.sweep_file = jr.string(j, "sweep_file");
  r.preset = jr.string(j, "preset");
  r.seeding = jr.string(j, "seeding");
  r.status = jr.string(j, "status");
  r.seed = jr.integer<std::uint64_t>(j, "seed");
  r.replicates = jr.integer<int>(j, "replicates");
  if (r.replicates < 1) jr.fail("replicates", "\"replicates\" must be at least 1");
  r.cell_count = jr.integer<std::size_t>(j, "cell_count");
  r.unit_count = jr.integer<std::size_t>(j, "unit_count");
  if (r.unit_count != r.cell_count * static_cast<std::size_t>(r.replicates))
    jr.fail("unit_count", "\"unit_count\" is not cell_count x replicates");
  const nlohmann::json& shard = jr.at(j, "shard");
  r.shard_index = jr.integer<int>(shard, "index");
  r.shard_count = jr.integer<int>(shard, "count");
  if (j.contains("elapsed_s") && j["elapsed_s"].is_number()) r.elapsed_s = j["elapsed_s"].get<double>();
  for (const auto& m : jr.array(j, "models")) {
    if (!m.is_string()) jr.fail("models", "\"models\" must hold names");
    r.models.push_back(m.get<std::string>());
  }

  for (const auto& axis : jr.array(j, "grid")) {
    const std::string key = jr.string(axis, "key");
    const nlohmann::json& values = jr.array(axis, "values");
    if (values.empty()) jr.fail(key, fmt::format("grid key {} has no values", key));
    if (values.size() == 1) {
      r.fixed.emplace_back(key, value_text(values[0]));
      continue;
    }
    SweepParameter p;
    p.key = key;
    p.kind = SweepParameterKind::grid;
    p.numeric = std::all_of(values.begin(), values.end(), [](const auto& v) { return v.is_number(); });
    for (const auto& v : values) {
      if (!v.is_number() && !v.is_string() && !v.is_boolean())
        jr.fail(key, fmt::format("grid key {}: a value is neither a number nor a name", key));
      p.levels.push_back(value_text(v));
      p.level_values.push_back(v.is_number() ? v.get<double>() : kNaN);
    }
    r.parameters.push_back(std::move(p));
  }
  const nlohmann::json& random = jr.at(j, "random");
  r.random_count = jr.integer<int>(random, "count");
  for (const auto& axis : jr.array(random, "params")) {
    SweepParameter p;
    p.key = jr.string(axis, "key");
    if (axis.contains("uniform")) {
      const auto& u = jr.array(axis, "uniform");
      if (u.size() != 2 || !u[0].is_number() || !u[1].is_number())
        jr.fail("uniform", fmt::format("random key {}: \"uniform\" must be [lo, hi]", p.key));
      p.kind = SweepParameterKind::random_numeric;
      p.numeric = true;
      p.lo = u[0].get<double>();
      p.hi = u[1].get<double>();
    } else {
      const auto& c = jr.array(axis, "choice");
      if (c.empty()) jr.fail("choice", fmt::format("random key {}: \"choice\" is empty", p.key));
      p.kind = SweepParameterKind::random_choice;
      for (const auto& v : c) {
        p.levels.push_back(value_text(v));
        p.level_values.push_back(v.is_number() ? v.get<double>() : kNaN);
      }
      p.numeric = std::all_of(c.begin(), c.end(), [](const auto& v) { return v.is_number(); });
    }
    r.parameters.push_back(std::move(p));
  }

  const nlohmann::json& cells = jr.array(j, "cells");
  if (cells.size() != r.cell_count)
    jr.fail("cells", fmt::format("{} cells listed, cell_count is {}", cells.size(), r.cell_count));
  r.cells.resize(r.cell_count);
  for (std::size_t c = 0; c < cells.size(); ++c) {
    const nlohmann::json& values = jr.at(cells[c], "values");
    if (jr.integer<std::size_t>(cells[c], "cell") != c) jr.fail("cells", fmt::format("cells[{}] is not cell {}", c, c));
    for (const SweepParameter& p : r.parameters) {
      const nlohmann::json& v = jr.at(values, p.key);
      SweepCellValue cv;
      if (p.kind == SweepParameterKind::random_numeric) {
        if (!v.is_number()) jr.fail(p.key, fmt::format("cell {}: {} must be a number", c, p.key));
        cv.value = v.get<double>();
      } else {
        const auto it = std::find(p.levels.begin(), p.levels.end(), value_text(v));
        if (it == p.levels.end())
          jr.fail(p.key, fmt::format("cell {}: {} = {} is not one of its levels", c, p.key, value_text(v)));
        cv.level = static_cast<int>(it - p.levels.begin());
        cv.value = p.level_values[static_cast<std::size_t>(cv.level)];
      }
      r.cells[c].push_back(cv);
    }
  }

  // ---- sweep.csv ----
  std::size_t pos = 0;
  long line = 1;
  if (text.empty()) throw InputError(csv_name, 1, "empty file: no header");
  const std::vector<std::string> header = read_csv_record(text, pos, line, csv_name);
  auto column = [&](const std::string& name) {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw InputError(csv_name, 1, fmt::format("missing column {}", name));
    return static_cast<std::size_t>(it - header.begin());
  };
  const std::size_t c_cell = column("cell"), c_rep = column("replicate"), c_seed = column("seed"),
                    c_trial = column("trial"), c_model = column("model"), c_axis = column("axis"),
                    c_conv = column("converged");
  const std::array<std::size_t, 4> c_err{column("err_deg"), column("err_transverse_deg"), column("err_frontal_deg"),
                                         column("err_sagittal_deg")};
  // Parameter columns, and the per-trial columns that carry plane / excitation / rom_deg when they are swept.
  std::vector<std::pair<std::size_t, std::size_t>> param_columns;  // (parameter, column)
  for (std::size_t p = 0; p < r.parameters.size(); ++p) param_columns.emplace_back(p, column(r.parameters[p].key));
  std::vector<std::pair<std::size_t, std::size_t>> fixed_columns;  // (fixed setting, column)
  for (std::size_t k = 0; k < r.fixed.size(); ++k) fixed_columns.emplace_back(k, column(r.fixed[k].first));

  std::map<std::pair<std::string, std::string>, std::size_t> model_axis_index;
  std::vector<std::pair<std::string, std::string>> model_axis_seen;
  std::map<std::size_t, UnitAccumulator> units;
  const std::array<Component, 4> components{Component::total, Component::transverse, Component::frontal,
                                            Component::sagittal};
  // First pass: collect per model-axis and unit the absolute errors of each component (index by component).
  std::map<std::size_t, std::vector<std::array<std::vector<double>, 4>>> errors;  // unit -> [model-axis][component]

  while (pos < text.size()) {
    const long row_line = line;
    const std::size_t before = pos;
    std::vector<std::string> f = read_csv_record(text, pos, line, csv_name);
    if (f.size() == 1 && f[0].empty()) {  // blank line: only allowed at the end
      const bool rest_blank = text.find_first_not_of("\r\n", before) == std::string::npos;
      if (rest_blank) break;
      throw InputError(csv_name, row_line, "blank line inside the table");
    }
    if (f.size() != header.size())
      throw InputError(csv_name, row_line,
                       fmt::format("{} fields, the header has {} columns", f.size(), header.size()));
    std::size_t cell = 0;
    int replicate = 0;
    std::uint64_t seed = 0;
    if (!parse_integer(f[c_cell], cell) || cell >= r.cell_count)
      throw InputError(csv_name, row_line,
                       fmt::format("column cell: expected a cell index below {}, found '{}'", r.cell_count, f[c_cell]));
    if (!parse_integer(f[c_rep], replicate) || replicate < 0 || replicate >= r.replicates)
      throw InputError(csv_name, row_line,
                       fmt::format("column replicate: expected 0 to {}, found '{}'", r.replicates - 1, f[c_rep]));
    if (!parse_integer(f[c_seed], seed))
      throw InputError(csv_name, row_line, fmt::format("column seed: expected an integer, found '{}'", f[c_seed]));
    for (const auto& [p, col] : param_columns) {
      const SweepParameter& param = r.parameters[p];
      const SweepCellValue& cv = r.cells[cell][p];
      const std::string& cell_text = f[col];
      bool same = false;
      if (param.numeric) {
        double v = 0;
        const double want = param.kind == SweepParameterKind::random_numeric
                                ? cv.value
                                : param.level_values[static_cast<std::size_t>(cv.level)];
        same = parse_double(cell_text, v) && v == want;
      } else {
        same = cell_text == param.levels[static_cast<std::size_t>(cv.level)];
      }
      if (!same && param.key == "rom_deg") {
        double v = 0;  // the per-trial rom_deg column of windows.csv has 10 significant digits
        same = parse_double(cell_text, v) &&
               std::abs(v - cv.value) <= kPrintedDigitsRelTol * std::max(1.0, std::abs(cv.value));
      }
      if (!same)
        throw InputError(csv_name, row_line,
                         fmt::format("column {} is '{}', but cell {} of sweep.json has {}", param.key, cell_text, cell,
                                     param.kind == SweepParameterKind::random_numeric
                                         ? fmt::format("{}", cv.value)
                                         : param.levels[static_cast<std::size_t>(cv.level)]));
    }
    for (const auto& [k, col] : fixed_columns) {
      const auto& [key, want] = r.fixed[k];
      double a = 0, b = 0;
      const bool same = f[col] == want || (parse_double(f[col], a) && parse_double(want, b) &&
                                           std::abs(a - b) <= kPrintedDigitsRelTol * std::max(1.0, std::abs(b)));
      if (!same)
        throw InputError(csv_name, row_line,
                         fmt::format("column {} is '{}', but sweep.json fixes it at {}", key, f[col], want));
    }
    const std::pair<std::string, std::string> ma{f[c_model], f[c_axis]};
    if (ma.first.empty() || ma.second.empty()) throw InputError(csv_name, row_line, "empty model or axis");
    auto [it, inserted] = model_axis_index.emplace(ma, model_axis_seen.size());
    if (inserted) model_axis_seen.push_back(ma);
    const std::size_t unit = cell * static_cast<std::size_t>(r.replicates) + static_cast<std::size_t>(replicate);
    UnitAccumulator& u = units[unit];
    if (u.rows == 0) {
      u.cell = cell;
      u.replicate = replicate;
      u.seed = seed;
    } else if (u.seed != seed) {
      throw InputError(csv_name, row_line, fmt::format("unit {} has seed {} here and {} above", unit, seed, u.seed));
    }
    ++u.rows;
    u.trials.insert(f[c_trial]);
    if (f[c_conv] == "0" || f[c_conv] == "false") {
      ++u.unconverged;
      ++r.unconverged_rows;
    } else if (f[c_conv] != "1" && f[c_conv] != "true") {
      throw InputError(csv_name, row_line, fmt::format("column converged: expected 0 or 1, found '{}'", f[c_conv]));
    }
    auto& per_unit = errors[unit];
    if (per_unit.size() <= it->second) per_unit.resize(it->second + 1);
    for (std::size_t k = 0; k < 4; ++k) {
      const std::string& cell_text = f[c_err[k]];
      if (cell_text.empty()) continue;  // a component that does not apply to the axis, or no estimate
      double v = 0;
      if (!parse_double(cell_text, v) || !std::isfinite(v))
        throw InputError(csv_name, row_line,
                         fmt::format("column {}: expected a number, found '{}'", header[c_err[k]], cell_text));
      per_unit[it->second][k].push_back(std::abs(v));
    }
    ++r.rows;
  }
  if (units.empty()) throw InputError(csv_name, 2, "the sweep table holds no units (no data rows)");

  // Series: model x axis in the study report's order, then total and the axis's plane components.
  std::vector<WindowRow> probe;
  for (const auto& [model, axis] : model_axis_seen) {
    WindowRow w;
    w.model = model;
    w.axis = axis;
    probe.push_back(w);
  }
  std::vector<std::pair<std::size_t, std::size_t>> series_source;  // (model-axis index, component index)
  for (const auto& ma : model_axes(probe)) {
    const std::size_t mi = model_axis_index.at(ma);
    std::vector<Component> comps{Component::total};
    for (Component c : plane_components(ma.second)) comps.push_back(c);
    for (Component c : comps) {
      r.series.push_back({ma.first, ma.second, c});
      series_source.emplace_back(
          mi, static_cast<std::size_t>(std::find(components.begin(), components.end(), c) - components.begin()));
    }
  }
  for (auto& [unit, acc] : units) {
    SweepUnitResult u;
    u.unit = unit;
    u.cell = acc.cell;
    u.replicate = acc.replicate;
    u.seed = acc.seed;
    u.rows = acc.rows;
    u.trials = acc.trials.size();
    u.unconverged = acc.unconverged;
    auto& per_unit = errors[unit];
    for (const auto& [mi, k] : series_source)
      u.median_abs_deg.push_back(mi < per_unit.size() ? median_of(per_unit[mi][k]) : kNaN);
    r.units.push_back(std::move(u));
  }
  return r;
}

}  // namespace imualign::report
