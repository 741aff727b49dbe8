#pragma once
// A fresh copy of sample_trials for tests that break one input: CSV files are hard links (cheap), and every edit
// replaces the link by a new file first, so the committed sample_trials is never modified.
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace imualign::testing {

/// Copies <source>/sample_trials into `dir` (YAML files copied, CSV files hard-linked, falling back to copies).
void copy_sample_trials(const std::filesystem::path& dir);

/// Replaces `relative` under `dir` by `edit(old content)`, breaking a hard link first.
void edit_file(const std::filesystem::path& dir, const std::string& relative,
               const std::function<void(std::string&)>& edit);

/// Replaces the first occurrence of `from` by `to` in the file; fails the test when `from` is absent.
void replace_text(const std::filesystem::path& dir, const std::string& relative, const std::string& from,
                  const std::string& to);

/// Sets field `column` (0-based) of CSV line `line` (1-based, the header is line 1) to `value`.
void set_csv_field(const std::filesystem::path& dir, const std::string& relative, long line, int column,
                   const std::string& value);

/// The fields of each line of a CSV text split at commas, empty fields kept (no quoting: the tables written by
/// tests and by imualign's numeric writers).
std::vector<std::vector<std::string>> split_csv_rows(const std::string& text);

/// Every path under `dir`, relative and sorted, with each regular file's size and content hash: equal snapshots
/// mean nothing was written, renamed or left behind.
std::vector<std::string> snapshot_tree(const std::filesystem::path& dir);

}  // namespace imualign::testing
