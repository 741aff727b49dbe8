#include "imualign/formats/text_lines.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <limits>
#include <system_error>
#include <utility>

#include "imualign/core/error.h"
#include "imualign/core/text.h"

namespace imualign::text {
namespace {

/// Length of the valid UTF-8 sequence starting at s[i], or 0 when it is invalid (RFC 3629: no overlong forms, no
/// surrogates, nothing above U+10FFFF).
std::size_t utf8_sequence_length(std::string_view s, std::size_t i) {
  const auto b0 = static_cast<unsigned char>(s[i]);
  if (b0 < 0x80) return 1;
  std::size_t n = 0;
  unsigned lo = 0x80, hi = 0xBF;  // allowed range of the second byte
  if (b0 >= 0xC2 && b0 <= 0xDF)
    n = 2;
  else if (b0 == 0xE0)
    n = 3, lo = 0xA0;
  else if (b0 >= 0xE1 && b0 <= 0xEC)
    n = 3;
  else if (b0 == 0xED)
    n = 3, hi = 0x9F;
  else if (b0 >= 0xEE && b0 <= 0xEF)
    n = 3;
  else if (b0 == 0xF0)
    n = 4, lo = 0x90;
  else if (b0 >= 0xF1 && b0 <= 0xF3)
    n = 4;
  else if (b0 == 0xF4)
    n = 4, hi = 0x8F;
  else
    return 0;
  if (i + n > s.size()) return 0;
  const auto b1 = static_cast<unsigned char>(s[i + 1]);
  if (b1 < lo || b1 > hi) return 0;
  for (std::size_t k = 2; k < n; ++k) {
    const auto b = static_cast<unsigned char>(s[i + k]);
    if (b < 0x80 || b > 0xBF) return 0;
  }
  return n;
}

}  // namespace

LineReader::LineReader(std::string_view text, std::string file) : text_(text), file_(std::move(file)) {
  if (text_.substr(0, 3) == "\xEF\xBB\xBF") pos_ = 3;
}

Utf16 utf16_byte_order(std::string_view text) {
  if (text.size() < 2) return Utf16::none;
  const auto b0 = static_cast<unsigned char>(text[0]), b1 = static_cast<unsigned char>(text[1]);
  if (b0 == 0xFF && b1 == 0xFE) return Utf16::little_endian;
  if (b0 == 0xFE && b1 == 0xFF) return Utf16::big_endian;
  if (b0 != 0 && b0 < 0x80 && b1 == 0) return Utf16::little_endian;
  if (b0 == 0 && b1 != 0 && b1 < 0x80) return Utf16::big_endian;
  return Utf16::none;
}

std::string utf16_to_utf8(std::string_view text, Utf16 order, const std::string& file) {
  const auto unit = [&](std::size_t i) {
    const auto a = static_cast<unsigned char>(text[i]), b = static_cast<unsigned char>(text[i + 1]);
    return order == Utf16::little_endian ? static_cast<unsigned>(a | (b << 8)) : static_cast<unsigned>((a << 8) | b);
  };
  std::string out;
  out.reserve(text.size() / 2);
  long line = 1;
  std::size_t i = 0;
  if (text.size() >= 2 && unit(0) == 0xFEFF) i = 2;
  for (; i + 1 < text.size(); i += 2) {
    unsigned cp = unit(i);
    if (cp >= 0xD800 && cp <= 0xDBFF) {
      const unsigned low = i + 3 < text.size() ? unit(i + 2) : 0;
      if (low < 0xDC00 || low > 0xDFFF)
        throw InputError(file, line,
                         fmt::format("UTF-16 file: unpaired surrogate 0x{:04X} at byte {} (a damaged file?)", cp, i));
      cp = 0x10000 + ((cp - 0xD800) << 10) + (low - 0xDC00);
      i += 2;
    } else if (cp >= 0xDC00 && cp <= 0xDFFF) {
      throw InputError(file, line,
                       fmt::format("UTF-16 file: unpaired surrogate 0x{:04X} at byte {} (a damaged file?)", cp, i));
    }
    if (cp == '\n') ++line;
    append_utf8(out, static_cast<char32_t>(cp));
  }
  if (text.size() % 2 != 0)
    throw InputError(file, line,
                     fmt::format("UTF-16 file with an odd number of bytes ({}): it ends inside a character "
                                 "(truncated?)",
                                 text.size()));
  return out;
}

std::string_view utf8_text(std::string_view text, std::string& storage, bool& converted, const std::string& file) {
  converted = false;
  if (const Utf16 order = utf16_byte_order(text); order != Utf16::none) {
    storage = utf16_to_utf8(text, order, file);
    return storage;
  }
  converted = find_invalid_utf8(text) != std::string_view::npos;
  if (!converted) return text;
  storage = latin1_to_utf8(text);
  return storage;
}

bool LineReader::next(Line& line) {
  if (pos_ >= text_.size()) return false;
  ++line_;
  const std::size_t start = pos_;
  std::size_t i = start;
  bool ascii = true;
  while (i < text_.size() && text_[i] != '\n' && text_[i] != '\r') {
    if (static_cast<unsigned char>(text_[i]) >= 0x80) ascii = false;
    ++i;
    if (i - start > kMaxLineBytes)
      throw InputError(file_, line_,
                       fmt::format("line longer than {} bytes (not a text export, or a corrupt file)", kMaxLineBytes));
  }
  line.text = text_.substr(start, i - start);
  line.number = line_;
  if (i < text_.size()) {
    if (text_[i] == '\r' && i + 1 < text_.size() && text_[i + 1] == '\n') ++i;
    ++i;
  }
  pos_ = i;
  if (!ascii) {
    for (std::size_t k = 0; k < line.text.size();) {
      const std::size_t n = utf8_sequence_length(line.text, k);
      if (n == 0)
        throw InputError(file_, line_,
                         fmt::format("invalid UTF-8 at byte {} of the line (near '{}')", k + 1,
                                     escaped(line.text.substr(k, 8), 16)));
      k += n;
    }
  }
  return true;
}

bool LineReader::next_nonblank(Line& line) {
  while (next(line))
    if (!is_blank_line(line.text)) return true;
  return false;
}

Delimiter detect_delimiter(std::string_view header_line) {
  if (header_line.find('\t') != std::string_view::npos) return Delimiter::tab;
  if (header_line.find(',') != std::string_view::npos) return Delimiter::comma;
  if (header_line.find(';') != std::string_view::npos) return Delimiter::semicolon;
  return Delimiter::whitespace;
}

const char* delimiter_name(Delimiter delimiter) {
  switch (delimiter) {
    case Delimiter::tab:
      return "tab";
    case Delimiter::comma:
      return "comma";
    case Delimiter::semicolon:
      return "semicolon";
    case Delimiter::space:
      return "space";
    case Delimiter::whitespace:
      return "whitespace";
  }
  return "?";
}

void split_fields(std::string_view line, Delimiter delimiter, std::vector<std::string_view>& fields,
                  const std::string& file, long line_number) {
  fields.clear();
  const auto too_many = [&] {
    throw InputError(file, line_number, fmt::format("more than {} fields on one line", kMaxColumns));
  };
  if (delimiter == Delimiter::whitespace) {
    std::size_t i = 0;
    while (true) {
      while (i < line.size() && is_blank(line[i])) ++i;
      if (i >= line.size()) break;
      const std::size_t start = i;
      while (i < line.size() && !is_blank(line[i])) ++i;
      if (fields.size() >= kMaxColumns) too_many();
      fields.push_back(line.substr(start, i - start));
    }
    return;
  }
  const char d = delimiter == Delimiter::tab     ? '\t'
                 : delimiter == Delimiter::comma ? ','
                 : delimiter == Delimiter::space ? ' '
                                                 : ';';
  std::size_t start = 0;
  while (true) {
    const std::size_t at = line.find(d, start);
    if (fields.size() >= kMaxColumns) too_many();
    if (at == std::string_view::npos) {
      fields.push_back(line.substr(start));
      break;
    }
    fields.push_back(line.substr(start, at - start));
    start = at + 1;
  }
}

bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && is_blank(s.front())) s.remove_prefix(1);
  while (!s.empty() && is_blank(s.back())) s.remove_suffix(1);
  return s;
}

bool is_blank_line(std::string_view s) {
  return trim(s).empty();
}

std::string escaped(std::string_view s, std::size_t max_chars) {
  std::string out;
  const bool cut = s.size() > max_chars;
  if (cut) s = s.substr(0, max_chars);
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u >= 0x7F || c == '\\')
      out += fmt::format("\\x{:02X}", u);
    else
      out += c;
  }
  if (cut) out += "...";
  return out;
}

NumberParse try_parse_number(std::string_view field) {
  NumberParse r;
  if (field.empty()) return r;
  std::string_view f = field;
  // from_chars takes no leading '+'; "+-1" and "++1" stay invalid.
  if (f.size() > 1 && f[0] == '+' && f[1] != '+' && f[1] != '-') f.remove_prefix(1);
  // Microsoft's C runtime before VS 2015 printed NaN as "1.#QNAN" / "-1.#IND" and infinity as "1.#INF" (Windows
  // exports of that era): the same gap and the same refusal as "nan" and "inf".
  {
    std::string_view m = f;
    if (!m.empty() && (m[0] == '-' || m[0] == '+')) m.remove_prefix(1);
    if (m.size() > 3 && m.substr(0, 3) == "1.#") {
      m.remove_prefix(3);
      while (!m.empty() && m.back() >= '0' && m.back() <= '9') m.remove_suffix(1);  // "1.#QNAN0", "1.#IND00"
      if (m == "QNAN" || m == "SNAN" || m == "IND" || m == "NAN") {
        r.ok = true;
        r.value = std::numeric_limits<double>::quiet_NaN();
        return r;
      }
      if (m == "INF") {
        r.infinite = true;
        return r;
      }
    }
  }
  double value = 0.0;
  const auto [ptr, ec] = std::from_chars(f.data(), f.data() + f.size(), value);
  if (ec == std::errc::result_out_of_range) {
    // Underflow ("4.9e-325", below the smallest subnormal) is a number too small to hold: zero with its sign.
    // Overflow stays out of range. A short integer part with a negative exponent tells underflow from overflow.
    const std::size_t e = f.find_first_of("eE");
    const std::size_t point = f.find('.');
    const std::size_t int_digits = std::min(point, e) - (f[0] == '-' || f[0] == '+' ? 1 : 0);
    if (ptr == f.data() + f.size() && e != std::string_view::npos && e + 1 < f.size() && f[e + 1] == '-' &&
        int_digits <= 20) {
      r.ok = true;
      r.value = f[0] == '-' ? -0.0 : 0.0;
      return r;
    }
    r.out_of_range = true;
    return r;
  }
  if (ec != std::errc() || ptr != f.data() + f.size()) return r;
  r.ok = true;
  r.value = value;
  if (std::isinf(value)) {
    r.ok = false;
    r.infinite = true;
  } else if (std::isnan(value)) {
    r.value = std::numeric_limits<double>::quiet_NaN();  // "-nan" and "nan(...)" all become one quiet NaN
  }
  return r;
}

double parse_number(std::string_view field, const std::string& file, long line, std::string_view column,
                    bool gap_allowed, bool decimal_comma) {
  std::string_view f = trim(field);
  char buffer[64];
  const std::size_t comma = f.find(',');
  if (decimal_comma && comma != std::string_view::npos && f.size() < sizeof buffer &&
      f.find(',', comma + 1) == std::string_view::npos && f.find('.') == std::string_view::npos) {
    f.copy(buffer, f.size());
    buffer[comma] = '.';
    f = std::string_view(buffer, f.size());
  }
  if (f.empty()) {
    if (gap_allowed) return std::numeric_limits<double>::quiet_NaN();
    throw InputError(file, line, fmt::format("column '{}': expected a number, found an empty field", escaped(column)));
  }
  const NumberParse r = try_parse_number(f);
  if (r.out_of_range)
    throw InputError(file, line, fmt::format("column '{}': number out of range: '{}'", escaped(column), escaped(f)));
  if (r.infinite)
    throw InputError(file, line,
                     fmt::format("column '{}': expected a finite number, found '{}'", escaped(column), escaped(f)));
  if (!r.ok)
    throw InputError(file, line,
                     fmt::format("column '{}': expected a number, found '{}'", escaped(column), escaped(f)));
  if (std::isnan(r.value) && !gap_allowed)
    throw InputError(file, line,
                     fmt::format("column '{}': expected a number, found NaN (no gaps allowed here)", escaped(column)));
  return r.value;
}

std::string join_names(const std::vector<std::string>& names, std::size_t max_names) {
  std::string out;
  for (std::size_t i = 0; i < names.size() && i < max_names; ++i) {
    if (i > 0) out += ", ";
    out += escaped(names[i], 60);
  }
  if (names.size() > max_names) out += ", ...";
  if (names.empty()) out = "(none)";
  return out;
}

bool iequals(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i)
    if (ascii_lower(a[i]) != ascii_lower(b[i])) return false;
  return true;
}

}  // namespace imualign::text
