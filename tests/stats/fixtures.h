#pragma once
// Reads the R reference values in tests/stats/fixtures (written by make_fixtures.R).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "support/matchers.h"

namespace imualign::testing {

using FixtureRow = std::map<std::string, std::string>;

/// Rows of a fixture CSV (no quoting; empty cells kept as "").
inline std::vector<FixtureRow> read_fixture(const std::string& name) {
  const std::string path = source_path("tests/stats/fixtures/" + name);
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open fixture " + path);
  auto split = [](const std::string& line) {
    std::vector<std::string> cells;
    std::string cell;
    std::stringstream ss(line);
    while (std::getline(ss, cell, ',')) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.emplace_back();
    return cells;
  };
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = split(line);
  std::vector<FixtureRow> rows;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const std::vector<std::string> cells = split(line);
    FixtureRow row;
    for (std::size_t i = 0; i < header.size(); ++i) row[header[i]] = i < cells.size() ? cells[i] : "";
    rows.push_back(row);
  }
  return rows;
}

/// A number of a fixture cell; R's Inf/-Inf accepted.
inline double num(const FixtureRow& row, const std::string& column) {
  const std::string& s = row.at(column);
  if (s == "Inf") return std::numeric_limits<double>::infinity();
  if (s == "-Inf") return -std::numeric_limits<double>::infinity();
  return std::strtod(s.c_str(), nullptr);
}

/// Data sets of data.csv: dataset -> groups in file order.
inline std::map<std::string, std::vector<std::vector<double>>> read_datasets() {
  static const std::map<std::string, std::vector<std::vector<double>>> cache = [] {
    std::map<std::string, std::vector<std::vector<double>>> out;
    std::map<std::string, std::vector<std::string>> group_names;
    for (const FixtureRow& row : read_fixture("data.csv")) {
      auto& names = group_names[row.at("dataset")];
      auto& groups = out[row.at("dataset")];
      const std::string& g = row.at("group");
      std::size_t index = 0;
      while (index < names.size() && names[index] != g) ++index;
      if (index == names.size()) {
        names.push_back(g);
        groups.emplace_back();
      }
      groups[index].push_back(num(row, "value"));
    }
    return out;
  }();
  return cache;
}

/// |actual - expected| <= rel |expected| (or <= rel when expected is 0).
inline ::testing::AssertionResult near_relative(double actual, double expected, double rel) {
  if (std::isinf(expected) && actual == expected) return ::testing::AssertionSuccess();
  const double scale = expected == 0.0 ? 1.0 : std::abs(expected);
  if (std::abs(actual - expected) <= rel * scale) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "actual " << ::testing::PrintToString(actual) << " vs R "
                                       << ::testing::PrintToString(expected) << ", relative difference "
                                       << std::abs(actual - expected) / scale << " > " << rel;
}

/// Tracks the largest relative difference from R over a fixture file, printed at the end of a test.
class WorstRelative {
 public:
  explicit WorstRelative(std::string label) : label_(std::move(label)) {}
  ~WorstRelative() { std::printf("[ measured ] %s: max relative difference from R %.3g\n", label_.c_str(), worst_); }
  void add(double actual, double expected) {
    if (std::isinf(expected) && actual == expected) return;
    const double scale = expected == 0.0 ? 1.0 : std::abs(expected);
    worst_ = std::max(worst_, std::abs(actual - expected) / scale);
  }

 private:
  std::string label_;
  double worst_ = 0.0;
};

}  // namespace imualign::testing
