// libFuzzer harness: study reading + the whole pipeline on a reduced copy of sample_trials/ (2 trials of 250
// samples, windows of 120), with one of its six trial CSVs replaced by the input. The first byte chooses the file
// (byte % 6: T01 imu_femur, imu_tibia, markers, then T07's); the rest is the file's text. After the run the file
// is restored, so each input changes exactly one file.
#include "fuzz_support.h"
#include "imualign/io/study/study_reader.h"
#include "imualign/pipeline/pipeline.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const imualign::fuzz::ReducedStudy study = imualign::fuzz::make_reduced_study(250, 120, 2);
  static const imualign::fuzz::RemoveAtExit cleanup{study.root};
  if (size == 0) return 0;
  const std::size_t file = data[0] % study.csv_files.size();
  imualign::fuzz::write_file(study.csv_files[file], imualign::fuzz::as_text(data + 1, size - 1));
  imualign::fuzz::expect_only_input_errors([&] {
    const imualign::LoadedStudy loaded = imualign::read_study(study.study_yaml);
    (void)imualign::run_pipeline(loaded.study, loaded.pipeline);
  });
  imualign::fuzz::write_file(study.csv_files[file], study.csv_texts[file]);
  return 0;
}
