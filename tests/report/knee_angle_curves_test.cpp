// The report's angles.csv reader (parse_knee_angle_curves) against the general RFC 4180 reader (parse_text_csv
// plus std::from_chars per cell): the same trials, in the same order, with the same values bit for bit, on text
// with quoted trial ids (commas, quotes, line breaks), CRLF line ends, blanks around fields and empty cells; and
// its errors name the line and what was expected.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>

#include "imualign/core/error.h"
#include "imualign/io/tables/csv.h"
#include "imualign/report/results_tables.h"

namespace imualign::report {
namespace {

using ::testing::HasSubstr;

const std::vector<std::string> kTrialIds = {"T01", "knee,left", "say \"hi\"", "two\nlines", "T05"};

double reference_cell(const std::string& s) {
  if (s.empty() || s == "NA" || s == "nan" || s == "NaN") return std::numeric_limits<double>::quiet_NaN();
  double v = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  EXPECT_TRUE(ec == std::errc() && end == s.data() + s.size()) << s;
  return v;
}

bool same_bits(double a, double b) {
  if (std::isnan(a) && std::isnan(b)) return true;
  return std::memcmp(&a, &b, sizeof a) == 0;
}

/// An angles.csv in imualign's column order, with the irregularities a hand-edited or foreign file may have.
std::string tricky_angles_csv(unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(-120.0, 120.0);
  std::uniform_int_distribution<int> pick(0, 9);
  std::string text =
      "trial,sample,time_s,flexion_deg,rotation_deg,adduction_deg,optical_flexion_deg,optical_rotation_deg,"
      "optical_adduction_deg\n";
  for (const std::string& id : kTrialIds) {
    for (int k = 0; k < 40; ++k) {
      auto number = [&]() -> std::string {
        switch (pick(rng)) {
          case 0:
            return "";
          case 1:
            return "NA";
          case 2:
            return fmt::format(" {} ", angle(rng));  // blanks around the field
          default:
            return fmt::format("{}", angle(rng));
        }
      };
      text += csv_field(id) + "," + std::to_string(k) + "," + fmt::format("{}", 0.01 * k);
      for (int c = 0; c < 6; ++c) text += "," + number();
      text += pick(rng) == 0 ? "\r\n" : "\n";
    }
  }
  return text;
}

TEST(KneeAngleCurves, MatchesTheGeneralCsvReaderBitForBit) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    const std::string text = tricky_angles_csv(seed);
    const TextTable table = parse_text_csv(text, "angles.csv");
    const std::vector<KneeAngleCurves> curves = parse_knee_angle_curves(text, "angles.csv");
    ASSERT_EQ(curves.size(), kTrialIds.size());
    const int c_trial = table.column("trial"), c_time = table.column("time_s"), c_imu = table.column("flexion_deg"),
              c_opt = table.column("optical_flexion_deg");
    std::size_t row = 0;
    for (std::size_t t = 0; t < curves.size(); ++t) {
      EXPECT_EQ(curves[t].trial, kTrialIds[t]);
      ASSERT_EQ(curves[t].time_s.size(), 40u);
      ASSERT_EQ(curves[t].flexion_deg.size(), 40u);
      ASSERT_EQ(curves[t].optical_flexion_deg.size(), 40u);
      for (std::size_t k = 0; k < 40; ++row, ++k) {
        const auto& cells = table.rows[row];
        EXPECT_EQ(cells[static_cast<std::size_t>(c_trial)], kTrialIds[t]);
        EXPECT_TRUE(same_bits(curves[t].time_s[k], reference_cell(cells[static_cast<std::size_t>(c_time)])));
        EXPECT_TRUE(same_bits(curves[t].flexion_deg[k], reference_cell(cells[static_cast<std::size_t>(c_imu)])));
        EXPECT_TRUE(
            same_bits(curves[t].optical_flexion_deg[k], reference_cell(cells[static_cast<std::size_t>(c_opt)])));
      }
    }
    EXPECT_EQ(row, table.rows.size());
  }
}

TEST(KneeAngleCurves, ColumnsMayComeInAnyOrderAndATrialThatReturnsIsANewEntry) {
  const std::vector<KneeAngleCurves> curves = parse_knee_angle_curves(
      "optical_flexion_deg,time_s,extra,flexion_deg,trial\n1,0,x,2,A\n3,0.5,y,,B\n5,1,z,6,A\n\n\n", "angles.csv");
  ASSERT_EQ(curves.size(), 3u);
  EXPECT_EQ(curves[0].trial, "A");
  EXPECT_EQ(curves[1].trial, "B");
  EXPECT_EQ(curves[2].trial, "A");
  EXPECT_EQ(curves[0].optical_flexion_deg[0], 1.0);
  EXPECT_EQ(curves[0].flexion_deg[0], 2.0);
  EXPECT_TRUE(std::isnan(curves[1].flexion_deg[0]));
  EXPECT_EQ(curves[2].time_s[0], 1.0);
}

/// The InputError of parsing `text`, or a test failure when it parses.
InputError error_of(const std::string& text) {
  try {
    parse_knee_angle_curves(text, "angles.csv");
  } catch (const InputError& e) {
    return e;
  }
  ADD_FAILURE() << "no error for:\n" << text;
  return InputError("none");
}

TEST(KneeAngleCurves, BrokenFilesNameTheLineAndWhatWasExpected) {
  const std::string header = "trial,time_s,flexion_deg,optical_flexion_deg\n";
  {
    const InputError e = error_of(header + "T01,0,1,2\nT01,0.01,abc,2\n");
    EXPECT_EQ(e.file(), "angles.csv");
    EXPECT_EQ(e.line(), 3);
    EXPECT_THAT(e.message(), HasSubstr("column 'flexion_deg': expected a number or an empty cell, got 'abc'"));
  }
  {
    const InputError e = error_of(header + "T01,0,1,2\nT01,0.01,1\n");
    EXPECT_EQ(e.line(), 3);
    EXPECT_THAT(e.message(), HasSubstr("expected 4 fields as in the header, found 3"));
  }
  {
    // A quoted line break moves the next record's line on.
    const InputError e = error_of(header + "\"T\n01\",0,1,2\nT02,0,1,2,3\n");
    EXPECT_EQ(e.line(), 4);
  }
  {
    const InputError e = error_of(header + "T01,0,1,2\n\nT01,0.01,1,2\n");
    EXPECT_EQ(e.line(), 3);
    EXPECT_THAT(e.message(), HasSubstr("blank line between rows"));
  }
  {
    const InputError e = error_of("trial,time_s,flexion_deg\nT01,0,1\n");
    EXPECT_EQ(e.line(), 1);
    EXPECT_THAT(e.message(), HasSubstr("optical_flexion_deg"));
  }
  {
    const InputError e = error_of(header + "T01,0,1,\"2\n");
    EXPECT_EQ(e.line(), 2);
    EXPECT_THAT(e.message(), HasSubstr("unterminated"));
  }
  {
    const InputError e = error_of("");
    EXPECT_EQ(e.line(), 1);
  }
  {
    const InputError e = error_of(header + "T01,0,1,\xC3(\n");
    EXPECT_THAT(e.message(), HasSubstr("invalid UTF-8"));
  }
}

}  // namespace
}  // namespace imualign::report
