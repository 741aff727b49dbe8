#include "support/study_copy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include "support/command.h"
#include "support/matchers.h"

namespace imualign::testing {

namespace fs = std::filesystem;

void copy_sample_trials(const fs::path& dir) {
  const fs::path source = source_path("sample_trials");
  fs::create_directories(dir);
  for (auto it = fs::recursive_directory_iterator(source); it != fs::recursive_directory_iterator(); ++it) {
    const fs::directory_entry& e = *it;
    const fs::path target = dir / fs::relative(e.path(), source);
    // The study only: a results folder left by `scripts/run-example` (git-ignored) is not part of it.
    if (e.is_directory() && e.path() == source / "results") {
      it.disable_recursion_pending();
      continue;
    }
    if (e.is_directory()) {
      fs::create_directories(target);
    } else if (e.path().extension() == ".csv") {
      std::error_code ec;
      fs::create_hard_link(e.path(), target, ec);
      if (ec) fs::copy_file(e.path(), target);
    } else {
      fs::copy_file(e.path(), target);
    }
  }
}

void edit_file(const fs::path& dir, const std::string& relative, const std::function<void(std::string&)>& edit) {
  const fs::path p = dir / relative;
  std::string text = read_text(p);
  edit(text);
  fs::remove(p);  // a hard link to the committed file: write a new file, never through the link
  std::ofstream out(p, std::ios::binary);
  out << text;
}

void replace_text(const fs::path& dir, const std::string& relative, const std::string& from, const std::string& to) {
  edit_file(dir, relative, [&](std::string& text) {
    const std::size_t at = text.find(from);
    if (at == std::string::npos) {
      ADD_FAILURE() << relative << ": '" << from << "' not found";
      return;
    }
    text.replace(at, from.size(), to);
  });
}

void set_csv_field(const fs::path& dir, const std::string& relative, long line, int column, const std::string& value) {
  edit_file(dir, relative, [&](std::string& text) {
    std::size_t begin = 0;
    for (long l = 1; l < line; ++l) begin = text.find('\n', begin) + 1;
    const std::size_t end = text.find('\n', begin);
    std::size_t field = begin;
    for (int c = 0; c < column; ++c) field = text.find(',', field) + 1;
    std::size_t field_end = std::min(text.find(',', field), end);
    text.replace(field, field_end - field, value);
  });
}

std::vector<std::vector<std::string>> split_csv_rows(const std::string& text) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      fields.push_back(line.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    rows.push_back(std::move(fields));
  }
  return rows;
}

std::vector<std::string> snapshot_tree(const fs::path& dir) {
  std::vector<std::string> entries;
  for (const auto& e : fs::recursive_directory_iterator(dir)) {
    std::string entry = fs::relative(e.path(), dir).string();
    if (e.is_regular_file()) {
      const std::string content = read_text(e.path());
      entry += " " + std::to_string(content.size()) + " " + std::to_string(std::hash<std::string>{}(content));
    }
    entries.push_back(entry);
  }
  std::sort(entries.begin(), entries.end());
  return entries;
}

}  // namespace imualign::testing
