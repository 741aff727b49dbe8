#pragma once
// Tables of the reports, rendered both as XHTML and as Markdown from one in-memory table, so report.html and
// summary.md (and sweep-report.html and sweep-summary.md) carry the same cells.
#include <string>
#include <vector>

namespace imualign::report {

/// One cell: its text and, in HTML, what the number is (data-key).
struct Cell {
  std::string text;
  std::string key;   ///< data-key in HTML: what the number is, for tests and for readers of the source
  std::string note;  ///< small print under the text (HTML) or in brackets (Markdown), e.g. a paper source
  std::string cls;   ///< CSS class: "yes", "no"
};
struct Table {
  std::string id, title, intro;
  std::vector<std::string> header;
  std::vector<std::vector<Cell>> rows;
};

/// XML text/attribute escaping of &, <, > and ".
std::string escape_xml(const std::string& s);
/// Markdown table-cell escaping: | escaped, line breaks as spaces.
std::string escape_md(const std::string& s);
/// <section id=..><h2>..</h2><p>intro</p><table>..</table></section>; "No rows." for an empty table.
std::string html_table(const Table& t);
/// "## title", the intro, then a pipe table; notes in brackets after the text.
std::string md_table(const Table& t);

/// The reports' style sheet (inline in each HTML file, so the file is self-contained).
extern const char* const kReportCss;

}  // namespace imualign::report
