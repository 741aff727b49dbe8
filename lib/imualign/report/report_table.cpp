#include "imualign/report/report_table.h"

#include <fmt/format.h>

namespace imualign::report {

std::string escape_xml(const std::string& s) {
  std::string out;
  out.reserve(s.size());
  for (char c : s) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      default:
        out += c;
    }
  }
  return out;
}

std::string escape_md(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '|')
      out += "\\|";
    else if (c == '\n')
      out += ' ';
    else
      out += c;
  }
  return out;
}

std::string html_table(const Table& t) {
  std::string h = fmt::format("<section id=\"{}\">\n<h2>{}</h2>\n", escape_xml(t.id), escape_xml(t.title));
  if (!t.intro.empty()) h += "<p>" + escape_xml(t.intro) + "</p>\n";
  if (t.rows.empty()) return h + "<p class=\"empty\">No rows.</p>\n</section>\n";
  h += fmt::format("<table id=\"table-{}\">\n<thead><tr>", escape_xml(t.id));
  for (const std::string& c : t.header) h += "<th>" + escape_xml(c) + "</th>";
  h += "</tr></thead>\n<tbody>\n";
  for (const auto& row : t.rows) {
    h += "<tr>";
    for (const Cell& c : row) {
      h += "<td";
      if (!c.key.empty()) h += " data-key=\"" + escape_xml(c.key) + "\"";
      if (!c.cls.empty()) h += " class=\"" + escape_xml(c.cls) + "\"";
      h += ">" + escape_xml(c.text);
      if (!c.note.empty()) h += "<br/><span class=\"src\">" + escape_xml(c.note) + "</span>";
      h += "</td>";
    }
    h += "</tr>\n";
  }
  return h + "</tbody>\n</table>\n</section>\n";
}

std::string md_table(const Table& t) {
  std::string m = fmt::format("## {}\n\n", t.title);
  if (!t.intro.empty()) m += t.intro + "\n\n";
  if (t.rows.empty()) return m + "No rows.\n\n";
  m += "|";
  for (const std::string& c : t.header) m += " " + escape_md(c) + " |";
  m += "\n|";
  for (std::size_t i = 0; i < t.header.size(); ++i) m += " --- |";
  m += "\n";
  for (const auto& row : t.rows) {
    m += "|";
    for (const Cell& c : row) {
      m += ' ';
      m += escape_md(c.note.empty() ? c.text : c.text + " (" + c.note + ")");
      m += " |";
    }
    m += "\n";
  }
  return m + "\n";
}

const char* const kReportCss = R"(
body { font-family: "DejaVu Sans", Arial, sans-serif; font-size: 14px; color: #111; margin: 1.5em auto;
       max-width: 1200px; padding: 0 1em; line-height: 1.4; }
h1 { font-size: 1.6em; } h2 { font-size: 1.25em; margin-top: 1.8em; border-bottom: 1px solid #bbb; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 3px 7px; text-align: left; vertical-align: top; }
th { background: #eef2f6; }
tbody tr:nth-child(even) { background: #fafafa; }
td.yes { background: #dff3e4; font-weight: bold; } td.no { background: #fbe3e0; font-weight: bold; }
.src { color: #666; font-size: 0.8em; }
.figures { display: flex; flex-wrap: wrap; gap: 1em; }
figure { margin: 0.5em 0; page-break-inside: avoid; flex: 1 1 480px; max-width: 600px; }
figure.wide { flex-basis: 100%; max-width: 1000px; }
figure svg { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: 0.9em; color: #333; max-width: 900px; }
pre { background: #f6f6f6; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
.note { color: #444; }
@media print { body { max-width: none; } h2 { page-break-after: avoid; } }
)";

}  // namespace imualign::report
