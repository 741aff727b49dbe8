#include "imualign/io/tables/stats_writer.h"

#include <fmt/format.h>

#include <cmath>

#include "imualign/io/yaml/analysis_plan_yaml.h"
#include "imualign/io/tables/atomic_output.h"
#include "imualign/io/tables/csv.h"

namespace imualign {
namespace {

std::string number(double v) {
  return std::isfinite(v) ? fmt::format("{:.12g}", v) : (std::isnan(v) ? "" : (v > 0 ? "Inf" : "-Inf"));
}

std::string cell(const std::string& s) {
  return csv_field(s);
}

nlohmann::json json_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

std::string count(int n) {
  return n > 0 ? std::to_string(n) : "";
}

}  // namespace

std::string stats_to_csv(const stats::AnalysisResults& results) {
  std::string out = std::string(kStatsCsvHeader) + "\n";
  for (const stats::StatRow& r : results.tests) {
    const std::string df = std::isfinite(r.df2) ? number(r.df) + ";" + number(r.df2) : number(r.df);
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n", cell(r.test), cell(r.model), cell(r.axis),
                       cell(r.component), cell(r.factor), cell(r.group_a), cell(r.group_b), count(r.n_a), count(r.n_b),
                       number(r.statistic), df, number(r.p), number(r.p_adjusted), number(r.effect), cell(r.method),
                       r.significant ? "true" : "false");
  }
  return out;
}

std::string descriptives_to_csv(const stats::AnalysisResults& results) {
  std::string out = std::string(kDescriptivesCsvHeader) + "\n";
  for (const stats::DescriptiveRow& d : results.descriptives) {
    const stats::Descriptives& v = d.values;
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{},{},{}\n", cell(d.model), cell(d.axis), cell(d.component),
                       cell(d.factor), cell(d.level), v.n, number(v.mean), number(v.sd), number(v.median), number(v.q1),
                       number(v.q3), number(v.min), number(v.max));
  }
  return out;
}

nlohmann::json stats_to_json(const stats::AnalysisResults& results, const stats::AnalysisPlan& plan,
                             const std::string& input_name) {
  using nlohmann::json;
  json tests = json::array();
  for (const stats::StatRow& r : results.tests) {
    tests.push_back({{"test", r.test},
                     {"model", r.model},
                     {"axis", r.axis},
                     {"component", r.component},
                     {"factor", r.factor},
                     {"group_a", r.group_a},
                     {"group_b", r.group_b},
                     {"n_a", r.n_a},
                     {"n_b", r.n_b},
                     {"statistic", json_or_null(r.statistic)},
                     {"df", json_or_null(r.df)},
                     {"df2", json_or_null(r.df2)},
                     {"p", json_or_null(r.p)},
                     {"p_adjusted", json_or_null(r.p_adjusted)},
                     {"effect", json_or_null(r.effect)},
                     {"method", r.method},
                     {"significant", r.significant},
                     {"computed", r.computed}});
  }
  json descriptives = json::array();
  for (const stats::DescriptiveRow& d : results.descriptives) {
    const stats::Descriptives& v = d.values;
    descriptives.push_back({{"model", d.model},
                            {"axis", d.axis},
                            {"component", d.component},
                            {"factor", d.factor},
                            {"level", d.level},
                            {"n", v.n},
                            {"mean", json_or_null(v.mean)},
                            {"sd", json_or_null(v.sd)},
                            {"median", json_or_null(v.median)},
                            {"q1", json_or_null(v.q1)},
                            {"q3", json_or_null(v.q3)},
                            {"iqr", json_or_null(v.iqr())},
                            {"min", json_or_null(v.min)},
                            {"max", json_or_null(v.max)}});
  }
  return json{{"input",
               {{"file", input_name},
                {"rows", results.rows_total},
                {"rows_unconverged", results.rows_unconverged},
                {"unconverged_included", true},
                {"values_missing", results.values_missing},
                {"models_present", results.models_present},
                {"models_skipped", results.models_skipped}}},
              {"alpha", results.alpha},
              {"plan", analysis_plan_to_json(plan)},
              {"tests", tests},
              {"descriptives", descriptives}};
}

void write_stats(const std::filesystem::path& folder, const stats::AnalysisResults& results,
                 const stats::AnalysisPlan& plan, const std::string& input_name) {
  AtomicOutputBatch batch(folder);
  batch.add("stats.csv", stats_to_csv(results));
  batch.add("descriptives.csv", descriptives_to_csv(results));
  batch.add("stats.json", stats_to_json(results, plan, input_name).dump(2) + "\n");
  batch.commit();
}

}  // namespace imualign
