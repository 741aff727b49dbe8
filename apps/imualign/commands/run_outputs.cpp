#include "commands/run_outputs.h"

#include <fmt/format.h>

#include <cstdio>
#include <system_error>

#include "imualign/core/fault_injection.h"

#include "imualign/io/tables/atomic_output.h"
#include "imualign/io/yaml/pipeline_options_yaml.h"
#include "imualign/io/tables/results_writer.h"
#include "imualign/io/yaml/analysis_plan_yaml.h"
#include "imualign/io/tables/stats_writer.h"
#include "imualign/io/tables/windows_table.h"
#include "imualign/report/report.h"

namespace imualign::cli {
namespace {

namespace fs = std::filesystem;

/// `path` relative to `base` when it lies inside it (no "..": the label must not depend on where the study is).
std::string relative_label(const fs::path& path, const fs::path& base) {
  std::error_code ec;
  const fs::path abs_path = fs::weakly_canonical(fs::absolute(path, ec), ec);
  const fs::path abs_base = fs::weakly_canonical(fs::absolute(base.empty() ? fs::path(".") : base, ec), ec);
  const fs::path rel = abs_path.lexically_relative(abs_base);
  if (!rel.empty() && *rel.begin() != "..") return rel.generic_string();
  return path.lexically_normal().generic_string();
}

/// True when `inner` is `outer` or lies inside it.
bool is_within(const fs::path& inner, const fs::path& outer) {
  std::error_code ec;
  const fs::path a = fs::weakly_canonical(fs::absolute(inner, ec), ec);
  const fs::path b = fs::weakly_canonical(fs::absolute(outer, ec), ec);
  const fs::path rel = a.lexically_relative(b);
  return !rel.empty() && *rel.begin() != "..";
}

// The placement of the windows; windows.csv gives each window's first sample.
nlohmann::json windows_json(const WindowSpec& w) {
  nlohmann::json j = {{"length", w.length}};
  switch (w.placement) {
    case WindowPlacement::consecutive:
      j["placement"] = "consecutive";
      j["count"] = w.count;
      j["offset"] = w.offset;
      break;
    case WindowPlacement::starts:
      j["placement"] = "starts";
      j["starts"] = w.starts;
      break;
    case WindowPlacement::active:
      j["placement"] = "active";
      j["min_rate_rad_s"] = w.active_min_rate_rad_s;
      j["min_active_fraction"] = w.active_fraction;
      j["min_gap"] = w.min_gap;
      j["max_count"] = w.count;
      j["offset"] = w.offset;
      break;
  }
  return j;
}

nlohmann::json configuration_json(const LoadedStudy& loaded, const std::string& output_label) {
  const Study& s = loaded.study;
  nlohmann::json trials = nlohmann::json::array();
  for (std::size_t i = 0; i < s.trials.size(); ++i) {
    const Trial& t = s.trials[i];
    nlohmann::json trial = {{"id", t.info.id},
                            {"plane", to_string(t.info.plane)},
                            {"excitation", to_string(t.info.excitation)},
                            {"rom_deg", t.info.rom_deg},
                            {"samples", t.imu_femur.gyr_rad_s.rows()}};
    if (i < loaded.inventory.size()) {
      const TrialInventory& inv = loaded.inventory[i];
      nlohmann::json sync = {{"mode", inv.sync_mode}, {"offset_s", inv.sync_offset_s}};
      if (inv.sync_mode == "estimate") {
        sync["peak_correlation"] = inv.sync_peak_correlation;
        sync["second_peak_correlation"] = inv.sync_second_peak_correlation;
      }
      trial["sync"] = sync;
      nlohmann::json warnings = nlohmann::json::array();
      for (const FileInventory& f : inv.files)
        for (const std::string& w : f.warnings) warnings.push_back({{"file", f.file}, {"warning", w}});
      if (!warnings.empty()) trial["reader_warnings"] = warnings;
      const auto figures = [](const std::array<double, 2>& v) {
        nlohmann::json out = nlohmann::json::array();
        for (double x : v) out.push_back(std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr));
        return out;
      };
      trial["plausibility"] = {{"cluster_fit_mm", figures(inv.cluster_fit_mm)},
                               {"acc_median_m_s2", figures(inv.acc_median_m_s2)},
                               {"gyro_tilt_ratio", figures(inv.gyro_tilt_ratio)},
                               {"gyro_gravity_misfit", figures(inv.gyro_gravity_misfit)},
                               {"gyro_gravity_misfit_reversed", figures(inv.gyro_gravity_misfit_reversed)}};
      if (!inv.imu_pairing.empty()) {
        trial["imu_pairing"] = inv.imu_pairing;
        trial["imu_leading_samples_dropped"] = inv.imu_leading_samples_dropped;
      }
    }
    if (i < loaded.inventory.size() && loaded.limits.on_implausible == OnImplausible::gap) {
      trial["implausible_imu_samples"] = loaded.inventory[i].implausible_imu_samples;
      trial["implausible_marker_samples"] = loaded.inventory[i].implausible_marker_samples;
    }
    trials.push_back(std::move(trial));
  }
  const PlausibilityLimits& lim = loaded.limits;
  const nlohmann::json limits = {{"gyroscope_rad_s", lim.gyroscope_rad_s},
                                 {"accelerometer_m_s2", lim.accelerometer_m_s2},
                                 {"markers_m", lim.marker_m},
                                 {"specimen_m", lim.specimen_m},
                                 {"cluster_fit_m", lim.cluster_fit_m},
                                 {"alignment_spread_deg", lim.alignment_spread_deg},
                                 {"rate_tolerance", lim.rate_tolerance},
                                 {"on_implausible", to_string(lim.on_implausible)}};
  nlohmann::json models = nlohmann::json::array();
  for (ModelKind m : s.models) models.push_back(to_string(m));
  return {{"study", loaded.study_file.filename().string()},
          {"output", output_label},
          {"name", s.name},
          {"side", s.optical ? nlohmann::json(to_string(s.specimen.side)) : nlohmann::json(nullptr)},
          {"optical", s.optical},
          {"sample_rate_hz", s.sample_rate_hz},
          {"windows", windows_json(s.windows)},
          {"models", models},
          {"units",
           {{"gyroscope", loaded.units.gyroscope},
            {"accelerometer", loaded.units.accelerometer},
            {"markers", loaded.units.markers},
            {"specimen", loaded.units.specimen}}},
          {"pipeline", pipeline_options_to_json(loaded.pipeline)},
          {"limits", limits},
          {"trials", trials}};
}

}  // namespace

RunOutputs::RunOutputs(const LoadedStudy& loaded, const RunOutputOptions& options)
    : loaded_(loaded), options_(options) {
  const fs::path& out = loaded.output_dir;
  const std::string shown = out.string();
  std::error_code ec;
  if (is_within(loaded.root.empty() ? fs::path(".") : loaded.root, out))
    throw InputError(shown, 0, "output: the results folder would replace the study folder (or a folder holding it); "
                               "choose a folder inside or beside the study");
  const fs::file_status st = fs::symlink_status(out, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(st)) throw InputError(shown, 0, "output exists and is not a folder");
    // Only a folder imualign wrote is replaced: a run must never delete a user's other files.
    const bool empty = fs::is_empty(out, ec);
    if (!empty && !fs::is_regular_file(out / "run.json", ec))
      throw InputError(shown, 0,
                       "output is a folder that imualign did not write (no run.json): refusing to replace it; choose "
                       "another output folder or remove it");
  }
  output_label_ = relative_label(out, loaded.root);
  plan_ = options.analysis_plan.empty() ? loaded.analysis_plan : read_analysis_plan_file(options.analysis_plan);
  if (options.write_report) (void)report::resolve_paper_values(options.paper_values);  // fails now, not after the run
  staged_ = std::make_unique<StagedFolder>(out);
}

// angles.csv is the largest table (54,000 rows and 3.5 MB on the sample study, a quarter of the output stage's
// CPU): it is formatted and written on a thread of its own while this one writes the other tables, computes the
// statistics and draws the report's other figures. The report waits for it before reading angles.csv
// (ReportOptions::wait_for_angles), and finish() before the folder is swapped in; an error writing it is raised
// there. No thread to be had: written here, at once.
std::future<void> RunOutputs::start_angles_csv(const PipelineResult& result) {
  if (result.knee_angles.empty()) return {};
  const auto write = [this, &result] {
    AtomicOutputBatch batch(staged_->path());
    batch.add("angles.csv", [&](std::ostream& out) { write_angles_csv(out, result); });
    batch.commit();
  };
  try {
    return std::async(std::launch::async, write);
  } catch (const std::system_error&) {
    write();
    return {};
  }
}

void RunOutputs::write(const PipelineResult& result) {
  if (!result.truth) return write_marker_free(result);
  fault_point("tables");
  std::future<void> angles = start_angles_csv(result);
  const std::string windows_text = windows_csv(result);
  // The statistics read the table exactly as written, so `imualign stats results/windows.csv` gives the same.
  fault_point("statistics");
  const stats::AnalysisResults analysis =
      stats::run_analysis_plan(parse_windows_table(windows_text, "windows.csv"), plan_);

  AtomicOutputBatch batch(staged_->path());
  batch.add("windows.csv", windows_text);
  std::vector<TrialSyncRecord> sync;
  for (std::size_t i = 0; i < loaded_.inventory.size() && i < loaded_.study.trials.size(); ++i) {
    const TrialInventory& inv = loaded_.inventory[i];
    sync.push_back({loaded_.study.trials[i].info.id, inv.sync_mode, inv.sync_offset_s, inv.sync_peak_correlation});
  }
  batch.add("alignment.csv", alignment_csv(result, sync));
  batch.add("run.json", run_json(result, configuration_json(loaded_, output_label_)).dump(2) + "\n");
  batch.add("stats.csv", stats_to_csv(analysis));
  batch.add("descriptives.csv", descriptives_to_csv(analysis));
  batch.add("stats.json", stats_to_json(analysis, plan_, "windows.csv").dump(2) + "\n");
  batch.commit();
  finish(angles);
}

// The report (unless disabled) from the tables in the staging folder, then the one rename. `angles` is the
// writing of angles.csv (start_angles_csv), or nothing to wait for.
void RunOutputs::finish(std::future<void>& angles) {
  const auto wait_for_angles = [&angles] {
    if (angles.valid()) angles.get();  // rethrows the writer's error
  };
  if (options_.write_report) {
    fault_point("report");
    report::ReportOptions report_options;
    report_options.paper_values = options_.paper_values;
    report_options.results_label = output_label_;
    report_options.wait_for_angles = wait_for_angles;
    report::write_report(staged_->path(), report_options);
  }
  wait_for_angles();
  staged_->commit();
  if (options_.verbose) std::fprintf(stderr, "imualign: wrote %s\n", loaded_.output_dir.c_str());
}

// A marker-free study has no truth: windows.csv carries the axes without errors, consensus.csv the trials'
// consensus axes, and the statistics on errors are skipped with the reason in stats.json (no stats.csv or
// descriptives.csv, so nothing downstream reads tables of placeholders).
void RunOutputs::write_marker_free(const PipelineResult& result) {
  fault_point("tables");
  std::future<void> angles = start_angles_csv(result);
  AtomicOutputBatch batch(staged_->path());
  batch.add("windows.csv", windows_csv(result));
  batch.add("consensus.csv", consensus_csv(result));
  batch.add("run.json", run_json(result, configuration_json(loaded_, output_label_)).dump(2) + "\n");
  const nlohmann::json stats = {
      {"skipped", true},
      {"reason",
       "no truth available: the study has no markers or CT landmarks, so the axes have no errors and the tests of "
       "the analysis plan (which compare errors) are not computed"},
      {"windows_file", "windows.csv"}};
  fault_point("statistics");
  batch.add("stats.json", stats.dump(2) + "\n");
  batch.commit();
  finish(angles);
}

}  // namespace imualign::cli
