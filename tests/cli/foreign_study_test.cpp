// A study made of lab files: the trials of sample_trials written as Xsens MT Manager exports and OpenSim TRC files
// (the numbers copied as text, so nothing is rounded on the way) give the same windows.csv as the study CSVs, also
// when the femur's export starts at an earlier packet (paired by PacketCounter); and
// markers recorded at 200 Hz with their clock 0.135 s ahead of the IMUs, resampled with `sync: {offset_s: 0.135}`,
// give it too; and with `sync: estimate` an offset of 0.137 s (no whole number of samples) is found from the data.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "support/command.h"
#include "support/matchers.h"
#include "support/study_copy.h"
#include "support/xsens_export.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;

/// Largest difference of any number in windows.csv between the routes, degrees or unitless: the readers parse the
/// same text, so only the unit conversion order (x 1e-3 vs / 1000) can differ, by an ulp, which the fits amplify
/// at most to ~1e-12.
constexpr double kSameResult = 1e-9;
/// The estimate's route resamples twice (100 Hz -> 200 Hz in the test's TRC, then back at an estimated offset)
/// by linear interpolation, which smooths the marker noise a little ([0.12 0.76 0.12] at 0.137 s): the hinge
/// models' errors move by up to 0.03 degrees.
constexpr double kResampledResult = 0.05;
constexpr double kTrueOffsetS = 0.137;
/// A tenth of an IMU sample: the phantom's modulated motion gives a sharp, single correlation peak.
constexpr double kOffsetToleranceS = 0.001;
constexpr double kMinPeakCorrelation = 0.9;  // the same motion seen by both systems, noise aside


/// The five TRC header lines (and the blank line after them) for the markers of a study CSV header.
std::string trc_header(const std::vector<std::string>& csv_header, double rate, std::size_t frames) {
  const std::size_t markers = (csv_header.size() - 1) / 3;
  std::string s = "PathFileType\t4\t(X/Y/Z)\tsynthetic.trc\n"
                  "DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n";
  s += fmt::format("{}\t{}\t{}\t{}\tmm\t{}\t1\t{}\n", rate, rate, frames, markers, rate, frames);
  s += "Frame#\tTime";
  for (std::size_t m = 0; m < markers; ++m) s += "\t" + csv_header[1 + 3 * m].substr(0, csv_header[1 + 3 * m].size() - 2) + "\t\t";
  s += "\n\t";
  for (std::size_t m = 0; m < markers; ++m) s += fmt::format("\tX{0}\tY{0}\tZ{0}", m + 1);
  return s + "\n\n";
}

/// TRC of the marker CSV; with `upsample`, at 200 Hz and `lead_frames` frames ahead: frame j holds sample
/// (j - lead) / 2 when that is whole, else the midpoint of its neighbours (the first sample before the start).
void write_trc(const fs::path& csv, const fs::path& trc, bool upsample, int lead_frames) {
  const auto rows = testing::split_csv_rows(testing::read_text(csv));
  const std::size_t n = rows.size() - 1;
  const std::size_t frames = upsample ? 2 * n + static_cast<std::size_t>(lead_frames) : n;
  const double rate = upsample ? 200.0 : 100.0;
  std::string s = trc_header(rows[0], rate, frames);
  for (std::size_t j = 0; j < frames; ++j) {
    s += fmt::format("{}\t{:.6f}", j + 1, static_cast<double>(j) / rate);
    for (std::size_t c = 1; c < rows[0].size(); ++c) {
      if (!upsample) {
        s += "\t" + rows[j + 1][c];
        continue;
      }
      const long k = static_cast<long>(j) - lead_frames;
      const long i = std::max(0L, k / 2);
      if (k < 0 || k % 2 == 0 || static_cast<std::size_t>(i + 1) >= n) {
        s += "\t" + rows[static_cast<std::size_t>(std::min<long>(i, static_cast<long>(n) - 1)) + 1][c];
      } else {
        const std::string& a = rows[static_cast<std::size_t>(i) + 1][c];
        const std::string& b = rows[static_cast<std::size_t>(i) + 2][c];
        s += a.empty() || b.empty() ? std::string("\t") : fmt::format("\t{:.9g}", 0.5 * (std::stod(a) + std::stod(b)));
      }
    }
    s += "\n";
  }
  std::ofstream(trc) << s;
}

/// TRC of the marker CSV at 200 Hz whose clock runs `offset_s` ahead of the IMUs': frame j (time j / 200) shows IMU
/// time j / 200 - offset_s, linearly interpolated between the 100 Hz samples (the first sample before the start).
void write_trc_with_offset(const fs::path& csv, const fs::path& trc, double offset_s) {
  const auto rows = testing::split_csv_rows(testing::read_text(csv));
  const std::size_t n = rows.size() - 1;
  const auto frames = static_cast<std::size_t>(2 * n + static_cast<std::size_t>(std::ceil(200.0 * offset_s)));
  std::string s = trc_header(rows[0], 200.0, frames);
  for (std::size_t j = 0; j < frames; ++j) {
    const double u = std::max(0.0, (static_cast<double>(j) / 200.0 - offset_s) * 100.0);
    const auto i = std::min(static_cast<std::size_t>(u), n - 1);
    const double w = i + 1 < n ? u - static_cast<double>(i) : 0.0;
    s += fmt::format("{}\t{:.6f}", j + 1, static_cast<double>(j) / 200.0);
    for (std::size_t c = 1; c < rows[0].size(); ++c) {
      const std::string& a = rows[i + 1][c];
      const std::string& b = rows[std::min(i + 1, n - 1) + 1][c];
      s += a.empty() || b.empty() ? std::string("\t")
                                  : fmt::format("\t{:.9g}", (1.0 - w) * std::stod(a) + w * std::stod(b));
    }
    s += "\n";
  }
  std::ofstream(trc) << s;
}

double largest_difference(const std::string& a, const std::string& b) {
  const auto ra = testing::split_csv_rows(a), rb = testing::split_csv_rows(b);
  EXPECT_EQ(ra.size(), rb.size());
  double largest = 0.0;
  for (std::size_t r = 1; r < std::min(ra.size(), rb.size()); ++r)
    for (std::size_t c = 0; c < std::min(ra[r].size(), rb[r].size()); ++c) {
      char* end_a = nullptr;
      char* end_b = nullptr;
      const double x = std::strtod(ra[r][c].c_str(), &end_a), y = std::strtod(rb[r][c].c_str(), &end_b);
      if (end_a != ra[r][c].c_str() && end_b != rb[r][c].c_str() && *end_a == '\0' && *end_b == '\0')
        largest = std::max(largest, std::abs(x - y));
      else
        EXPECT_EQ(ra[r][c], rb[r][c]) << "row " << r << " column " << c;
    }
  return largest;
}

/// Largest difference of the axis errors (err_deg and its plane components) between two windows.csv texts, rows
/// matched by position, over the rows of models whose name starts with `model_prefix` that the reference marks
/// identifiable; a window estimated in one and not the other counts as infinite. `compared` counts the rows.
double largest_error_difference(const std::string& a, const std::string& b, const std::string& model_prefix,
                                int& compared) {
  const auto ra = testing::split_csv_rows(a), rb = testing::split_csv_rows(b);
  EXPECT_EQ(ra.size(), rb.size());
  const auto column = [&](const char* name) {
    return static_cast<std::size_t>(std::find(ra[0].begin(), ra[0].end(), name) - ra[0].begin());
  };
  const std::size_t identifiable = column("identifiable"), model = column("model");
  std::vector<bool> use(ra.size(), false);
  compared = 0;
  for (std::size_t r = 1; r < std::min(ra.size(), rb.size()); ++r) {
    use[r] = ra[r][identifiable] == "1" && ra[r][model].rfind(model_prefix, 0) == 0;
    compared += use[r] ? 1 : 0;
  }
  double largest = 0.0;
  for (const char* name : {"err_deg", "err_transverse_deg", "err_frontal_deg", "err_sagittal_deg"}) {
    const std::size_t c = column(name);
    for (std::size_t r = 1; r < std::min(ra.size(), rb.size()); ++r) {
      if (!use[r] || (ra[r][c].empty() && rb[r][c].empty())) continue;
      if (ra[r][c].empty() != rb[r][c].empty()) return INFINITY;
      largest = std::max(largest, std::abs(std::stod(ra[r][c]) - std::stod(rb[r][c])));
    }
  }
  return largest;
}

class ForeignStudyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    for (const fs::path& d : {csv_.path(), lab_.path()}) {
      testing::copy_sample_trials(d);
      testing::edit_file(d, "study.yaml", [](std::string& t) { t = t.substr(0, t.find("  - id: T03")); });
    }
    const auto r = testing::run_imualign("-q run '" + (csv_.path() / "study.yaml").string() + "' --no-report");
    ASSERT_EQ(r.exit_code, 0) << r.err;
    reference_ = testing::read_text(csv_.path() / "results" / "windows.csv");
  }

  /// femur_leading: packets the femur's export has before the tibia's first (its recording started earlier), the
  /// tibia's first packet being `first_packet`.
  void use_lab_files(bool upsample, int lead_frames, double offset_s = -1.0, int femur_leading = 0,
                     long first_packet = 1001) {
    for (const char* trial : {"T01", "T02"}) {
      const fs::path dir = lab_.path() / "trials" / trial;
      testing::write_xsens_export(dir / "imu_femur.csv", dir / "MT_femur_00B4227C.txt", first_packet, femur_leading);
      testing::write_xsens_export(dir / "imu_tibia.csv", dir / "MT_tibia_00B4227D.txt", first_packet);
      if (offset_s >= 0.0)
        write_trc_with_offset(dir / "markers.csv", dir / "markers.trc", offset_s);
      else
        write_trc(dir / "markers.csv", dir / "markers.trc", upsample, lead_frames);
      const std::string t = std::string("trials/") + trial;
      testing::replace_text(lab_.path(), "study.yaml", t + "/imu_femur.csv", t + "/MT_femur_00B4227C.txt");
      testing::replace_text(lab_.path(), "study.yaml", t + "/imu_tibia.csv",
                            "{file: " + t + "/MT_tibia_00B4227D.txt, format: xsens}");
      testing::replace_text(lab_.path(), "study.yaml", t + "/markers.csv", t + "/markers.trc");
    }
  }

  testing::TempDir csv_{"foreign-csv"}, lab_{"foreign-lab"};
  std::string reference_;
};

TEST_F(ForeignStudyTest, XsensAndTrcGiveTheSameWindowsAsTheStudyCsv) {
  use_lab_files(false, 0);
  const auto check = testing::run_imualign("check '" + (lab_.path() / "study.yaml").string() + "'");
  ASSERT_EQ(check.exit_code, 0) << check.err;
  const auto r = testing::run_imualign("-q run '" + (lab_.path() / "study.yaml").string() + "' --no-report");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT(largest_difference(reference_, testing::read_text(lab_.path() / "results" / "windows.csv")), kSameResult);
}

TEST_F(ForeignStudyTest, XsensFilesThatStartAtDifferentPacketsArePairedByPacketCounter) {
  // The femur's export starts 37 packets earlier, and the counter wraps inside the trial: paired by PacketCounter
  // the trial starts at the tibia's first packet, so the windows are those of the study CSVs. Paired from the
  // first samples it would be 0.37 s out.
  use_lab_files(false, 0, -1.0, 37, 65500);
  const auto check = testing::run_imualign("check '" + (lab_.path() / "study.yaml").string() + "'");
  ASSERT_EQ(check.exit_code, 0) << check.err;
  EXPECT_THAT(check.out, ::testing::HasSubstr("IMUs paired by PacketCounter from PacketCounter = 65500"));
  EXPECT_THAT(check.out, ::testing::HasSubstr("femur file drops 37 + 0, tibia file 0 + 0 samples"));
  const auto r = testing::run_imualign("-q run '" + (lab_.path() / "study.yaml").string() + "' --no-report");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT(largest_difference(reference_, testing::read_text(lab_.path() / "results" / "windows.csv")), kSameResult);
  const std::string run_json = testing::read_text(lab_.path() / "results" / "run.json");
  EXPECT_THAT(run_json, ::testing::HasSubstr("\"imu_leading_samples_dropped\": 37"));
}

TEST_F(ForeignStudyTest, WhatAReaderWarnsOfIsPrintedByCheckAndRunAndKeptInRunJson) {
  use_lab_files(false, 0);
  // T01's TRC header claims 10 frames more than the file has: the data win, with a warning.
  testing::edit_file(lab_.path(), "trials/T01/markers.trc", [](std::string& t) {
    const std::size_t line3 = t.find('\n', t.find('\n') + 1) + 1;
    const std::size_t mm = t.find("\tmm\t", line3);
    const std::size_t frames_end = t.rfind('\t', mm - 1);
    const std::size_t frames_begin = t.rfind('\t', frames_end - 1) + 1;
    t.replace(frames_begin, frames_end - frames_begin, std::to_string(std::stol(t.substr(frames_begin)) + 10));
  });
  const std::string warning = "T01/markers.trc: header says NumFrames 3010, the file has 3000 data rows";
  const auto check = testing::run_imualign("check '" + (lab_.path() / "study.yaml").string() + "'");
  ASSERT_EQ(check.exit_code, 0) << check.err;
  EXPECT_THAT(check.out, ::testing::HasSubstr("warning: "));
  EXPECT_THAT(check.out, ::testing::HasSubstr(warning));
  const auto r = testing::run_imualign("run '" + (lab_.path() / "study.yaml").string() + "' --no-report");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(r.err, ::testing::HasSubstr("imualign: warning: "));
  EXPECT_THAT(r.err, ::testing::HasSubstr(warning));
  const std::string run_json = testing::read_text(lab_.path() / "results" / "run.json");
  EXPECT_THAT(run_json, ::testing::HasSubstr("\"reader_warnings\""));
  EXPECT_THAT(run_json, ::testing::HasSubstr("header says NumFrames 3010"));
  // -q: errors only.
  const auto quiet = testing::run_imualign("-q run '" + (lab_.path() / "study.yaml").string() + "' --no-report");
  ASSERT_EQ(quiet.exit_code, 0) << quiet.err;
  EXPECT_THAT(quiet.err, ::testing::Not(::testing::HasSubstr("warning")));
}

TEST_F(ForeignStudyTest, AMarkerBeyondAnyCaptureVolumeInALabFileFollowsTheStudysLimits) {
  use_lab_files(false, 0);
  // T01's first cluster marker at 10^12 mm in one frame (the TRC reader reads it as a gap and says so): the study's
  // default limits make it an error naming the file and the line, `on_implausible: gap` a counted gap.
  testing::edit_file(lab_.path(), "trials/T01/markers.trc", [](std::string& t) {
    std::size_t row = 0;
    for (int line = 0; line < 6 + 20; ++line) row = t.find('\n', row) + 1;  // header, blank line, 20 rows
    const std::size_t x = t.find('\t', t.find('\t', row) + 1) + 1;      // after Frame# and Time
    t.replace(x, t.find('\t', x) - x, "1e12");
  });
  const auto refused = testing::run_imualign("-q run '" + (lab_.path() / "study.yaml").string() + "' --no-report");
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_THAT(refused.err, ::testing::HasSubstr("trials/T01/markers.trc"));
  EXPECT_THAT(refused.err, ::testing::HasSubstr("1 cluster-marker samples with a coordinate beyond 10000 m, the first "
                                                "at line 27"));
  EXPECT_FALSE(fs::exists(lab_.path() / "results"));
  testing::replace_text(lab_.path(), "study.yaml", "trials:\n", "limits: {on_implausible: gap}\ntrials:\n");
  const auto r = testing::run_imualign("-q run '" + (lab_.path() / "study.yaml").string() + "' --no-report");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_THAT(testing::read_text(lab_.path() / "results" / "run.json"),
              ::testing::HasSubstr("\"implausible_marker_samples\": 1"));
}

TEST_F(ForeignStudyTest, XsensFilesThatShareNoPacketAreRefusedNamingTheTrial) {
  use_lab_files(false, 0);
  const fs::path tibia = lab_.path() / "trials" / "T01" / "MT_tibia_00B4227D.txt";
  testing::write_xsens_export(lab_.path() / "trials" / "T01" / "imu_tibia.csv", tibia, 30000);
  const auto r = testing::run_imualign("-q run '" + (lab_.path() / "study.yaml").string() + "' --no-report");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("study.yaml"));
  EXPECT_THAT(r.err, ::testing::HasSubstr("have no sample in common"));
  EXPECT_THAT(r.err, ::testing::HasSubstr("share no PacketCounter value"));
  EXPECT_FALSE(fs::exists(lab_.path() / "results"));
}

TEST_F(ForeignStudyTest, MarkersAt200HzWithAnOffsetAreResampledOntoTheImuClock) {
  use_lab_files(true, 27);  // 27 frames at 200 Hz = 0.135 s
  testing::replace_text(lab_.path(), "study.yaml", "trials:\n", "sync: {offset_s: 0.135}\ntrials:\n");
  const auto r = testing::run_imualign("-q run '" + (lab_.path() / "study.yaml").string() + "' --no-report");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT(largest_difference(reference_, testing::read_text(lab_.path() / "results" / "windows.csv")), kSameResult);
}

TEST_F(ForeignStudyTest, AnEstimatedOffsetIsFoundToASmallFractionOfASampleAndReported) {
  use_lab_files(true, 0, kTrueOffsetS);
  testing::replace_text(lab_.path(), "study.yaml", "trials:\n", "sync: estimate\ntrials:\n");
  const auto check = testing::run_imualign("check '" + (lab_.path() / "study.yaml").string() + "'");
  ASSERT_EQ(check.exit_code, 0) << check.err;
  EXPECT_THAT(check.out, ::testing::HasSubstr("sync estimated offset 0.13"));
  const auto r = testing::run_imualign("-q run '" + (lab_.path() / "study.yaml").string() + "' --no-report");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto alignment = testing::split_csv_rows(testing::read_text(lab_.path() / "results" / "alignment.csv"));
  const auto column = [&](const std::string& name) {
    return static_cast<std::size_t>(std::find(alignment[0].begin(), alignment[0].end(), name) - alignment[0].begin());
  };
  int trials = 0;
  for (std::size_t row = 1; row < alignment.size(); ++row) {
    if (alignment[row][column("trial")] == "pooled") {
      EXPECT_EQ(alignment[row][column("sync")], "");
      continue;
    }
    ++trials;
    EXPECT_EQ(alignment[row][column("sync")], "estimate");
    EXPECT_NEAR(std::stod(alignment[row][column("sync_offset_s")]), kTrueOffsetS, kOffsetToleranceS);
    EXPECT_GT(std::stod(alignment[row][column("sync_peak")]), kMinPeakCorrelation);
  }
  EXPECT_EQ(trials, 4);  // two trials x two bones
  const std::string run_json = testing::read_text(lab_.path() / "results" / "run.json");
  EXPECT_THAT(run_json, ::testing::HasSubstr("\"mode\": \"estimate\""));
  EXPECT_THAT(run_json, ::testing::HasSubstr("\"peak_correlation\""));
  // The hinge models' least-squares axes move by hundredths of a degree with the micrometres of resampling. The
  // two-axes models' tibia axis moves by up to a degree (it is ill-conditioned on this knee; issue 11), and the
  // iteration counts and identifiability ratios move too, so they are not compared.
  const std::string windows = testing::read_text(lab_.path() / "results" / "windows.csv");
  int compared = 0;
  EXPECT_LT(largest_error_difference(reference_, windows, "hinge", compared), kResampledResult);
  EXPECT_GE(compared, 16);  // 2 trials x 4 windows x 2 hinge models
}

TEST_F(ForeignStudyTest, AnEstimateThatCannotBeTrustedIsRefusedNamingTheTrial) {
  use_lab_files(true, 0, kTrueOffsetS);
  // The true offset lies outside a 0.05 s search: the best lag is on the range's edge.
  testing::replace_text(lab_.path(), "study.yaml", "trials:\n", "sync: {estimate: {max_offset_s: 0.05}}\ntrials:\n");
  const auto r = testing::run_imualign("-q run '" + (lab_.path() / "study.yaml").string() + "' --no-report");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("study.yaml"));
  EXPECT_THAT(r.err, ::testing::HasSubstr("T01: sync: estimate: "));
  EXPECT_THAT(r.err, ::testing::HasSubstr("edge of the searched range"));
  EXPECT_FALSE(fs::exists(lab_.path() / "results"));
}

TEST_F(ForeignStudyTest, ClusterNamesMapToFileLabelsAndAMissingOneListsTheLabels) {
  use_lab_files(false, 0);
  for (const char* trial : {"T01", "T02"})
    testing::replace_text(lab_.path() / "trials" / trial, "markers.trc", "\tF1\t", "\tLFEM_PIN1\t");
  auto r = testing::run_imualign("-q run '" + (lab_.path() / "study.yaml").string() + "' --no-report");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_THAT(r.err, ::testing::HasSubstr("markers.trc: no marker 'F1' for cluster marker F1"));
  EXPECT_THAT(r.err, ::testing::HasSubstr("the file's labels: LFEM_PIN1, F2, F3"));
  testing::replace_text(lab_.path(), "specimen.yaml", "tibia:\n", "marker_names: {F1: LFEM_PIN1}\ntibia:\n");
  r = testing::run_imualign("-q run '" + (lab_.path() / "study.yaml").string() + "' --no-report");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_LT(largest_difference(reference_, testing::read_text(lab_.path() / "results" / "windows.csv")), kSameResult);
}

}  // namespace
}  // namespace imualign
