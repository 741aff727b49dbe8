// libFuzzer harness: every YAML reader of io/ on the same text: study.yaml (in a reduced copy of sample_trials/,
// so that a valid study reads its specimen and two short trials), the specimen file, an analysis plan file, a
// pipeline options file and a sweep file. A text meant for one reader is a wrong input for the others, which
// must say so with an InputError.
#include "fuzz_support.h"
#include "imualign/io/yaml/analysis_plan_yaml.h"
#include "imualign/io/yaml/pipeline_options_yaml.h"
#include "imualign/io/study/study_reader.h"
#include "imualign/io/sweep/sweep_yaml.h"
#include "imualign/io/yaml/yaml_util.h"

namespace {

// The file-level wrappers of read_analysis_plan_file / read_pipeline_options_file, on text.
imualign::stats::AnalysisPlan analysis_plan_from_text(const std::string& text) {
  const imualign::YamlDocument doc = imualign::YamlDocument::parse(text, "analysis.yaml");
  doc.require_map(doc.root(), "", true);
  doc.check_keys(doc.root(), {"analysis"}, "");
  const auto node = doc.optional(doc.root(), "analysis");
  return imualign::parse_analysis_plan(doc, node ? *node : YAML::Node(), "analysis");
}

imualign::PipelineOptions pipeline_options_from_text(const std::string& text) {
  const imualign::YamlDocument doc = imualign::YamlDocument::parse(text, "pipeline.yaml");
  doc.check_keys(doc.root(), {"pipeline"}, "");
  return imualign::parse_pipeline_options(doc, doc.required(doc.root(), "pipeline", ""), 100.0);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using imualign::fuzz::expect_only_input_errors;
  // 50 samples: the study reads in well under a millisecond; windows of 20 let a valid study.yaml pass.
  static const imualign::fuzz::ReducedStudy study = imualign::fuzz::make_reduced_study(50, 20, 2);
  static const imualign::fuzz::RemoveAtExit cleanup{study.root};
  const std::string text(imualign::fuzz::as_text(data, size));
  expect_only_input_errors([&] { (void)imualign::parse_study(text, study.study_yaml); });
  expect_only_input_errors([&] { (void)imualign::parse_specimen(text, "specimen.yaml"); });
  expect_only_input_errors([&] { (void)analysis_plan_from_text(text); });
  expect_only_input_errors([&] { (void)pipeline_options_from_text(text); });
  expect_only_input_errors([&] { (void)imualign::parse_sweep_yaml(text, "sweep.yaml"); });
  return 0;
}
