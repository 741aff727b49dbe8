#include "commands/run_outputs.h"

#include <cstdio>

#include "imualign/io/atomic_output.h"
#include "imualign/io/pipeline_options_yaml.h"
#include "imualign/io/results_writer.h"
#include "imualign/io/analysis_plan_yaml.h"
#include "imualign/io/stats_writer.h"
#include "imualign/io/windows_table.h"
#include "imualign/report/report.h"

namespace imualign::cli {
namespace {

nlohmann::json configuration_json(const LoadedStudy& loaded) {
  const Study& s = loaded.study;
  nlohmann::json trials = nlohmann::json::array();
  for (const Trial& t : s.trials)
    trials.push_back({{"id", t.info.id},
                      {"plane", to_string(t.info.plane)},
                      {"excitation", to_string(t.info.excitation)},
                      {"rom_deg", t.info.rom_deg},
                      {"samples", t.imu_femur.gyr_rad_s.rows()}});
  nlohmann::json models = nlohmann::json::array();
  for (ModelKind m : s.models) models.push_back(to_string(m));
  return {{"study", loaded.study_file.string()},
          {"name", s.name},
          {"side", to_string(s.specimen.side)},
          {"sample_rate_hz", s.sample_rate_hz},
          {"windows", {{"length", s.windows.length}, {"count", s.windows.count}, {"offset", s.windows.offset}}},
          {"models", models},
          {"units",
           {{"gyroscope", loaded.units.gyroscope},
            {"accelerometer", loaded.units.accelerometer},
            {"markers", loaded.units.markers},
            {"specimen", loaded.units.specimen}}},
          {"pipeline", pipeline_options_to_json(loaded.pipeline)},
          {"trials", trials}};
}

}  // namespace

void write_run_outputs(const LoadedStudy& loaded, const PipelineResult& result, const RunOutputOptions& options) {
  const stats::AnalysisPlan plan =
      options.analysis_plan.empty() ? loaded.analysis_plan : read_analysis_plan_file(options.analysis_plan);
  const std::string windows_text = windows_csv(result);
  // The statistics read the table exactly as written, so `imualign stats results/windows.csv` gives the same.
  const stats::AnalysisResults analysis =
      stats::run_analysis_plan(parse_windows_table(windows_text, "windows.csv"), plan);

  AtomicOutputBatch batch(loaded.output_dir);
  batch.add("windows.csv", windows_text);
  batch.add("alignment.csv", alignment_csv(result));
  batch.add("run.json", run_json(result, configuration_json(loaded)).dump(2) + "\n");
  batch.add("stats.csv", stats_to_csv(analysis));
  batch.add("descriptives.csv", descriptives_to_csv(analysis));
  batch.add("stats.json", stats_to_json(analysis, plan, "windows.csv").dump(2) + "\n");
  batch.commit();
  if (options.verbose) std::fprintf(stderr, "imualign: wrote tables to %s\n", loaded.output_dir.c_str());
  if (options.write_report) {
    const report::ReportFiles files = report::write_report(loaded.output_dir);
    if (options.verbose) std::fprintf(stderr, "imualign: wrote %s\n", files.report_html.c_str());
  }
}

}  // namespace imualign::cli
