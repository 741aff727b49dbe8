#include "imualign/io/sweep/sweep_output.h"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <charconv>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "imualign/core/error.h"
#include "imualign/geometry/rotation.h"
#include "imualign/io/tables/csv.h"
#include "imualign/io/tables/results_writer.h"

namespace imualign {
namespace fs = std::filesystem;

namespace {

constexpr const char* kJournalFormat = "imualign-sweep-journal/1";
constexpr const char* kOutputFormat = "imualign-sweep-output/1";
constexpr std::size_t kCopyChunk = 1 << 20;  // bytes per read when hashing or copying table ranges

bool carried_by_windows_columns(const std::string& key) {
  return key == "plane" || key == "excitation" || key == "rom_deg";
}

nlohmann::json json_value(const SweepValue& v) {
  if (const auto* d = std::get_if<double>(&v)) return *d;
  return std::get<std::string>(v);
}

std::string journal_header(const SweepPlan& plan, const SweepShard& shard, std::uint64_t header_bytes) {
  return fmt::format("{} plan={} shard={}/{} header={}\n", kJournalFormat, plan_hash(plan), shard.index, shard.count,
                     header_bytes);
}

std::string journal_line(const SweepJournalEntry& e) {
  return fmt::format("unit {} {} {} {:016x}\n", e.unit, e.begin, e.end, e.hash);
}

template <typename T>
bool parse_number(std::string_view s, T& out, int base = 10) {
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out, base);
  return ec == std::errc() && ptr == s.data() + s.size() && !s.empty();
}

std::vector<std::string_view> split(std::string_view line, char sep) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= line.size(); ++i)
    if (i == line.size() || line[i] == sep) {
      parts.push_back(line.substr(start, i - start));
      start = i + 1;
    }
  return parts;
}

// FNV-1a of bytes [begin, end) of an open file; false when the file is shorter.
bool hash_range(std::ifstream& in, std::uint64_t begin, std::uint64_t end, std::uint64_t& hash) {
  hash = 0xcbf29ce484222325ULL;
  std::vector<char> buffer(kCopyChunk);
  in.clear();
  in.seekg(static_cast<std::streamoff>(begin));
  for (std::uint64_t left = end - begin; left > 0;) {
    const auto n = static_cast<std::streamsize>(std::min<std::uint64_t>(left, buffer.size()));
    in.read(buffer.data(), n);
    if (in.gcount() != n) return false;
    hash = fnv1a64(buffer.data(), static_cast<std::size_t>(n), hash);
    left -= static_cast<std::uint64_t>(n);
  }
  return true;
}

void write_all(int fd, const char* data, std::size_t size, const fs::path& path) {
  while (size > 0) {
    const ssize_t n = ::write(fd, data, size);
    if (n < 0) {
      if (errno == EINTR) continue;
      throw RuntimeFailure(fmt::format("{}: write failed: {}", path.string(), std::strerror(errno)));
    }
    data += n;
    size -= static_cast<std::size_t>(n);
  }
}

int open_append(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd < 0)
    throw RuntimeFailure(fmt::format("{}: cannot open for appending: {}", path.string(), std::strerror(errno)));
  return fd;
}

fs::path beside(const fs::path& csv, const char* name) {
  const fs::path folder = csv.parent_path();
  return folder.empty() ? fs::path(name) : folder / name;
}

std::string list_units(const std::vector<std::size_t>& units) {
  constexpr std::size_t kShown = 10;  // enough to see the pattern without flooding the terminal
  std::string out;
  for (std::size_t i = 0; i < std::min(units.size(), kShown); ++i) out += (i ? ", " : "") + std::to_string(units[i]);
  if (units.size() > kShown) out += fmt::format(" and {} more", units.size() - kShown);
  return out;
}

}  // namespace

void write_file_atomically(const fs::path& path, const std::string& content) {
  std::error_code ec;
  if (!path.parent_path().empty()) fs::create_directories(path.parent_path(), ec);
  if (ec) throw RuntimeFailure(fmt::format("{}: cannot create folder: {}", path.parent_path().string(), ec.message()));
  const fs::path tmp = beside(path, "") / fmt::format(".{}.partial-{}", path.filename().string(), ::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw RuntimeFailure(fmt::format("{}: cannot open for writing", tmp.string()));
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) throw RuntimeFailure(fmt::format("{}: write failed", tmp.string()));
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw RuntimeFailure(fmt::format("{}: cannot rename into place", path.string()));
  }
}

std::vector<std::string> sweep_csv_parameter_columns(const SweepPlan& plan) {
  std::vector<std::string> columns;
  for (const std::string& key : swept_keys(plan))
    if (!carried_by_windows_columns(key)) columns.push_back(key);
  return columns;
}

std::string sweep_csv_header(const SweepPlan& plan) {
  std::string header;
  for (const std::string& c : sweep_csv_parameter_columns(plan)) header += c + ",";
  return header + "cell,replicate,seed," + kWindowsCsvHeader + ",err_mechanical_deg\n";
}

std::string sweep_csv_rows(const SweepPlan& plan, const SweepCell& cell, const SweepUnit& unit,
                           const PipelineResult& result, const TrueAxes& truth) {
  (void)plan;
  std::string prefix;
  for (const auto& [key, value] : cell.values)
    if (!carried_by_windows_columns(key)) prefix += csv_field(to_string(value)) + ",";
  prefix += fmt::format("{},{},{},", unit.cell, unit.replicate, unit.seed);
  std::string rows;
  rows.reserve(result.windows.size() * (prefix.size() + 240));
  for (const WindowRecord& r : result.windows) {
    rows += prefix;
    rows += windows_csv_row(r);
    const Eigen::Vector3d& true_axis =
        r.axis == AnatomicalAxis::femur_flexion ? truth.femur_in_sensor : truth.tibia_in_sensor;
    // A row without an axis (no motion, not fitted) has an empty error, as in windows.csv.
    const double mechanical = axis_angle_deg(r.axis_in_sensor, true_axis);
    rows += std::isfinite(mechanical) ? fmt::format(",{:.10g}\n", mechanical) : std::string(",\n");
  }
  return rows;
}

nlohmann::json sweep_json(const SweepPlan& plan, const SweepShard& shard, const std::string& status,
                          std::size_t units_done, double elapsed_s) {
  nlohmann::json j;
  j["format"] = kOutputFormat;
  j["plan_hash"] = plan_hash(plan);
  j["sweep_file"] = plan.file;
  j["preset"] = plan.preset;
  j["seed"] = plan.seed;
  j["replicates"] = plan.replicates;
  j["seeding"] = plan.seeding == SweepSeeding::common ? "common" : "per_unit";
  nlohmann::json models = nlohmann::json::array();
  for (ModelKind m : plan.models.empty() ? paper_models() : plan.models) models.push_back(to_string(m));
  j["models"] = models;
  nlohmann::json grid = nlohmann::json::array();
  for (const GridAxis& a : plan.grid) {
    nlohmann::json values = nlohmann::json::array();
    for (const auto& v : a.values) values.push_back(json_value(v));
    grid.push_back({{"key", a.key}, {"values", values}});
  }
  j["grid"] = grid;
  nlohmann::json random = nlohmann::json::array();
  for (const RandomAxis& a : plan.random) {
    if (a.kind == RandomAxis::Kind::uniform) {
      random.push_back({{"key", a.key}, {"uniform", {a.lo, a.hi}}});
    } else {
      nlohmann::json choices = nlohmann::json::array();
      for (const auto& v : a.choices) choices.push_back(json_value(v));
      random.push_back({{"key", a.key}, {"choice", choices}});
    }
  }
  j["random"] = {{"count", plan.random_count}, {"params", random}};
  nlohmann::json cells = nlohmann::json::array();
  for (std::size_t c = 0; c < cell_count(plan); ++c) {
    const SweepCell cell = sweep_cell(plan, c);
    nlohmann::json values = nlohmann::json::object();
    for (const auto& [key, value] : cell.values) values[key] = json_value(value);
    cells.push_back({{"cell", c}, {"values", values}});
  }
  j["cells"] = cells;
  j["cell_count"] = cell_count(plan);
  j["unit_count"] = unit_count(plan);
  j["shard"] = {{"index", shard.index}, {"count", shard.count}};
  j["shard_units"] = shard_units(plan, shard).size();
  j["units_done"] = units_done;
  j["status"] = status;
  j["elapsed_s"] = elapsed_s;
  return j;
}

SweepFolderState read_sweep_table(const fs::path& csv) {
  const fs::path json_path = beside(csv, kSweepJson);
  const fs::path journal_path = beside(csv, kSweepJournal);
  SweepFolderState state;
  {
    const std::string text = read_text_file(json_path, json_path.string());
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text);
      if (j.at("format").get<std::string>() != kOutputFormat) throw InputError("not " + std::string(kOutputFormat));
      state.plan_hash = j.at("plan_hash").get<std::string>();
      state.shard.index = j.at("shard").at("index").get<int>();
      state.shard.count = j.at("shard").at("count").get<int>();
      state.unit_count = j.at("unit_count").get<std::size_t>();
      state.status = j.at("status").get<std::string>();
    } catch (const std::exception& e) {
      throw InputError(json_path.string(), 0, fmt::format("not the sweep.json of a sweep output: {}", e.what()));
    }
  }
  const std::string journal = read_text_file(journal_path, journal_path.string());
  std::error_code ec;
  state.csv_bytes = fs::file_size(csv, ec);
  if (ec) throw InputError(csv.string(), 0, "cannot read the sweep table: " + ec.message());

  std::ifstream in(csv, std::ios::binary);
  std::size_t pos = 0;
  long line_number = 0;
  while (pos < journal.size()) {
    const std::size_t eol = journal.find('\n', pos);
    if (eol == std::string::npos) break;  // torn last line of a killed run
    const std::string_view line(journal.data() + pos, eol - pos);
    pos = eol + 1;
    ++line_number;
    const auto parts = split(line, ' ');
    if (line_number == 1) {
      std::string_view shard_text;
      bool ok = parts.size() == 4 && parts[0] == kJournalFormat && parts[1].substr(0, 5) == "plan=" &&
                parts[2].substr(0, 6) == "shard=" && parts[3].substr(0, 7) == "header=" &&
                parse_number(parts[3].substr(7), state.header_bytes);
      if (ok) shard_text = parts[2].substr(6);
      if (!ok || parts[1].substr(5) != state.plan_hash ||
          shard_text != fmt::format("{}/{}", state.shard.index, state.shard.count))
        throw InputError(journal_path.string(), 1, "not the journal of the sweep described by sweep.json beside it");
      state.good_bytes = state.header_bytes;
      continue;
    }
    SweepJournalEntry e;
    if (parts.size() != 5 || parts[0] != "unit" || !parse_number(parts[1], e.unit) ||
        !parse_number(parts[2], e.begin) || !parse_number(parts[3], e.end) || !parse_number(parts[4], e.hash, 16))
      break;
    std::uint64_t hash = 0;
    const bool previous_ok = state.units.empty() || e.unit > state.units.back().unit;
    if (!previous_ok || e.begin != state.good_bytes || e.end < e.begin || e.end > state.csv_bytes ||
        !hash_range(in, e.begin, e.end, hash) || hash != e.hash)
      break;
    state.units.push_back(e);
    state.good_bytes = e.end;
  }
  if (line_number == 0) throw InputError(journal_path.string(), 1, "empty sweep journal");
  if (state.csv_bytes < state.header_bytes)
    throw InputError(csv.string(), 1, "the sweep table is shorter than its header");
  return state;
}

SweepTableWriter::SweepTableWriter(fs::path folder, SweepPlan plan, SweepShard shard)
    : folder_(std::move(folder)), plan_(std::move(plan)), shard_(shard) {}

SweepTableWriter::SweepTableWriter(SweepTableWriter&& other) noexcept
    : folder_(std::move(other.folder_)),
      plan_(std::move(other.plan_)),
      shard_(other.shard_),
      csv_fd_(std::exchange(other.csv_fd_, -1)),
      journal_fd_(std::exchange(other.journal_fd_, -1)),
      csv_bytes_(other.csv_bytes_),
      finished_(std::move(other.finished_)),
      previous_elapsed_s_(other.previous_elapsed_s_) {}

SweepTableWriter::~SweepTableWriter() {
  if (csv_fd_ >= 0) ::close(csv_fd_);
  if (journal_fd_ >= 0) ::close(journal_fd_);
}

SweepTableWriter SweepTableWriter::create(const fs::path& folder, const SweepPlan& plan, const SweepShard& shard) {
  const fs::path csv = folder / kSweepCsv;
  if (fs::exists(csv) || fs::exists(folder / kSweepJournal))
    throw InputError(csv.string(), 0,
                     "the output folder already holds a sweep; pass --resume to continue it, or choose another --out");
  SweepTableWriter w(folder, plan, shard);
  const std::string header = sweep_csv_header(plan);
  // sweep.json first: a folder with a table always says which plan it belongs to.
  write_file_atomically(folder / kSweepJson, sweep_json(plan, shard, "running", 0).dump(2) + "\n");
  write_file_atomically(folder / kSweepJournal, journal_header(plan, shard, header.size()));
  write_file_atomically(csv, header);
  w.csv_bytes_ = header.size();
  w.csv_fd_ = open_append(csv);
  w.journal_fd_ = open_append(folder / kSweepJournal);
  return w;
}

SweepTableWriter SweepTableWriter::resume(const fs::path& folder, const SweepPlan& plan, const SweepShard& shard) {
  const fs::path csv = folder / kSweepCsv;
  if (!fs::exists(csv)) {
    // Nothing to resume (a fresh folder, or a run killed before its table existed): a fresh start.
    std::error_code ignored;
    fs::remove(folder / kSweepJournal, ignored);
    return create(folder, plan, shard);
  }
  const SweepFolderState state = read_sweep_table(csv);
  if (state.plan_hash != plan_hash(plan))
    throw InputError(csv.string(), 0,
                     fmt::format("--resume: the folder holds another sweep (plan {}, this file's plan is {}); "
                                 "choose another --out",
                                 state.plan_hash, plan_hash(plan)));
  if (state.shard.index != shard.index || state.shard.count != shard.count)
    throw InputError(csv.string(), 0,
                     fmt::format("--resume: the folder holds shard {}/{}, not {}/{}", state.shard.index,
                                 state.shard.count, shard.index, shard.count));
  const std::string header = sweep_csv_header(plan);
  if (state.header_bytes != header.size())
    throw InputError(csv.string(), 1, "--resume: the table's header does not match this sweep");
  // Cut the torn tail, then make the journal exactly the good prefix.
  std::error_code ec;
  fs::resize_file(csv, state.good_bytes, ec);
  if (ec) throw RuntimeFailure(fmt::format("{}: cannot truncate: {}", csv.string(), ec.message()));
  std::string journal = journal_header(plan, shard, header.size());
  for (const auto& e : state.units) journal += journal_line(e);
  write_file_atomically(folder / kSweepJournal, journal);

  SweepTableWriter w(folder, plan, shard);
  for (const auto& e : state.units) w.finished_.push_back(e.unit);
  try {  // time already spent (absent in tables of older versions: counted as 0)
    const nlohmann::json j = nlohmann::json::parse(read_text_file(folder / kSweepJson, kSweepJson));
    if (j.contains("elapsed_s") && j["elapsed_s"].is_number()) w.previous_elapsed_s_ = j["elapsed_s"].get<double>();
  } catch (const nlohmann::json::exception&) {
    // read_sweep_table above parsed the same file, so this does not happen; the time is informational only
  }
  w.csv_bytes_ = state.good_bytes;
  w.csv_fd_ = open_append(csv);
  w.journal_fd_ = open_append(folder / kSweepJournal);
  return w;
}

void SweepTableWriter::append(std::size_t unit, const std::string& rows) {
  require(finished_.empty() || unit > finished_.back(), "sweep units must be appended in ascending order");
  SweepJournalEntry e{unit, csv_bytes_, csv_bytes_ + rows.size(), fnv1a64(rows.data(), rows.size())};
  write_all(csv_fd_, rows.data(), rows.size(), folder_ / kSweepCsv);
  const std::string line = journal_line(e);
  write_all(journal_fd_, line.data(), line.size(), folder_ / kSweepJournal);
  csv_bytes_ = e.end;
  finished_.push_back(unit);
}

void SweepTableWriter::close(bool complete, double run_seconds) {
  if (csv_fd_ >= 0 && ::fsync(csv_fd_) != 0)
    throw RuntimeFailure(fmt::format("{}: fsync failed: {}", (folder_ / kSweepCsv).string(), std::strerror(errno)));
  if (journal_fd_ >= 0) ::fsync(journal_fd_);
  write_file_atomically(folder_ / kSweepJson,
                        sweep_json(plan_, shard_, complete ? "complete" : "partial", finished_.size(),
                                   previous_elapsed_s_ + run_seconds)
                            .dump(2) +
                            "\n");
}

void merge_sweep_tables(const fs::path& out, const std::vector<fs::path>& shard_csvs) {
  if (shard_csvs.empty()) throw InputError("merge: no shard tables given");
  std::vector<SweepFolderState> states;
  for (const fs::path& csv : shard_csvs) {
    SweepFolderState s = read_sweep_table(csv);
    if (s.good_bytes != s.csv_bytes)
      throw InputError(csv.string(), 0,
                       fmt::format("{} bytes after its last finished unit (an interrupted run); finish it with "
                                   "`imualign sweep ... --resume` first",
                                   s.csv_bytes - s.good_bytes));
    if (!states.empty() && s.plan_hash != states.front().plan_hash)
      throw InputError(csv.string(), 0,
                       fmt::format("belongs to another sweep (plan {}) than {} (plan {})", s.plan_hash,
                                   shard_csvs.front().string(), states.front().plan_hash));
    states.push_back(std::move(s));
  }
  const std::size_t units = states.front().unit_count;

  // Where every unit is: (shard, entry); overlapping units are named with both files.
  constexpr std::size_t kNowhere = static_cast<std::size_t>(-1);
  std::vector<std::pair<std::size_t, std::size_t>> where(units, {kNowhere, 0});
  std::map<std::pair<std::size_t, std::size_t>, std::vector<std::size_t>> overlaps;
  for (std::size_t s = 0; s < states.size(); ++s) {
    for (std::size_t k = 0; k < states[s].units.size(); ++k) {
      const std::size_t u = states[s].units[k].unit;
      if (u >= units) throw InputError(shard_csvs[s].string(), 0, fmt::format("unit {} is not part of the plan", u));
      if (where[u].first != kNowhere)
        overlaps[{where[u].first, s}].push_back(u);
      else
        where[u] = {s, k};
    }
  }
  if (!overlaps.empty()) {
    const auto& [files, list] = *overlaps.begin();
    throw InputError(fmt::format("merge: {} and {} overlap: both hold unit{} {}; give each unit's shard once",
                                 shard_csvs[files.first].string(), shard_csvs[files.second].string(),
                                 list.size() == 1 ? "" : "s", list_units(list)));
  }
  std::vector<std::size_t> missing;
  for (std::size_t u = 0; u < units; ++u)
    if (where[u].first == kNowhere) missing.push_back(u);
  if (!missing.empty()) {
    const int n = states.front().shard.count;
    std::vector<int> shards;
    for (std::size_t u : missing) {
      const int shard = static_cast<int>(u % static_cast<std::size_t>(n)) + 1;
      if (std::find(shards.begin(), shards.end(), shard) == shards.end()) shards.push_back(shard);
    }
    std::sort(shards.begin(), shards.end());
    std::string names;
    for (int s : shards) names += fmt::format("{}{}/{}", names.empty() ? "" : ", ", s, n);
    throw InputError(fmt::format("merge: {} of {} units are missing: {} (in shard{} {}, not given or not finished)",
                                 missing.size(), units, list_units(missing), shards.size() == 1 ? "" : "s", names));
  }

  std::vector<std::ifstream> inputs;
  std::string header;
  for (std::size_t s = 0; s < states.size(); ++s) {
    inputs.emplace_back(shard_csvs[s], std::ios::binary);
    std::string h(states[s].header_bytes, '\0');
    inputs.back().read(h.data(), static_cast<std::streamsize>(h.size()));
    if (s == 0)
      header = h;
    else if (h != header)
      throw InputError(shard_csvs[s].string(), 1, "header differs from " + shard_csvs.front().string());
  }

  std::error_code ec;
  if (!out.parent_path().empty()) fs::create_directories(out.parent_path(), ec);
  const fs::path tmp = beside(out, "") / fmt::format(".{}.partial-{}", out.filename().string(), ::getpid());
  {
    std::ofstream o(tmp, std::ios::binary | std::ios::trunc);
    if (!o) throw RuntimeFailure(fmt::format("{}: cannot open for writing", tmp.string()));
    o.write(header.data(), static_cast<std::streamsize>(header.size()));
    std::vector<char> buffer(kCopyChunk);
    for (std::size_t u = 0; u < units; ++u) {
      const auto [s, k] = where[u];
      const SweepJournalEntry& e = states[s].units[k];
      std::ifstream& in = inputs[s];
      in.clear();
      in.seekg(static_cast<std::streamoff>(e.begin));
      for (std::uint64_t left = e.end - e.begin; left > 0;) {
        const auto n = static_cast<std::streamsize>(std::min<std::uint64_t>(left, buffer.size()));
        in.read(buffer.data(), n);
        if (in.gcount() != n) throw RuntimeFailure(fmt::format("{}: read failed", shard_csvs[s].string()));
        o.write(buffer.data(), n);
        left -= static_cast<std::uint64_t>(n);
      }
    }
    o.flush();
    if (!o) {
      fs::remove(tmp, ec);
      throw RuntimeFailure(fmt::format("{}: write failed", tmp.string()));
    }
  }
  fs::rename(tmp, out, ec);
  if (ec) throw RuntimeFailure(fmt::format("{}: cannot rename into place: {}", out.string(), ec.message()));

  // A merged sweep.csv gets the sweep.json of the whole plan beside it, so `imualign report` reads it like an
  // unsharded sweep: the shards' plan with shard 1/1, every unit done, and their times summed.
  if (out.filename() != kSweepCsv) return;
  nlohmann::json merged;
  double elapsed_s = 0.0;
  for (std::size_t s = 0; s < shard_csvs.size(); ++s) {
    const fs::path json_path = beside(shard_csvs[s], kSweepJson);
    nlohmann::json j = nlohmann::json::parse(read_text_file(json_path, json_path.string()));  // read_sweep_table parsed it
    if (j.contains("elapsed_s") && j["elapsed_s"].is_number()) elapsed_s += j["elapsed_s"].get<double>();
    if (s == 0) merged = std::move(j);
  }
  merged["shard"] = {{"index", 1}, {"count", 1}};
  merged["shard_units"] = units;
  merged["units_done"] = units;
  merged["status"] = "complete";
  merged["elapsed_s"] = elapsed_s;
  merged["merged_shards"] = shard_csvs.size();
  write_file_atomically(beside(out, kSweepJson), merged.dump(2) + "\n");
}

}  // namespace imualign
