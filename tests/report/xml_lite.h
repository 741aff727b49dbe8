#pragma once
// A small, strict XML parser for the report tests: checks well-formedness (one root, matched tags, quoted unique
// attributes, only XML's predefined and numeric entities) and returns the element tree. Not a validating parser.
#include <cctype>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "imualign/core/text.h"

namespace imualign::testing {

struct XmlElement {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::vector<std::unique_ptr<XmlElement>> children;
  std::string text;  ///< all character data directly and indirectly inside, decoded

  const std::string* attribute(const std::string& key) const {
    const auto it = attributes.find(key);
    return it == attributes.end() ? nullptr : &it->second;
  }
  /// Every descendant (and this) in document order.
  void collect(std::vector<const XmlElement*>& out) const {
    out.push_back(this);
    for (const auto& c : children) c->collect(out);
  }
};

/// Elements named `name` in the tree under `root` (root included).
inline std::size_t count_elements(const XmlElement& root, const std::string& name) {
  std::vector<const XmlElement*> all;
  root.collect(all);
  std::size_t n = 0;
  for (const XmlElement* e : all) n += e->name == name;
  return n;
}

/// What a self-contained report page is made of, for the checks both reports share.
struct HtmlFacts {
  std::set<std::string> ids;               ///< every id attribute
  std::vector<std::string> duplicate_ids;  ///< ids seen more than once
  std::size_t svgs = 0;                    ///< inline <svg> figures
  std::size_t external = 0;                ///< src or href attributes that start with http
  std::size_t scripts = 0;                 ///< <script> elements
  std::size_t links = 0;                   ///< <link> elements (external stylesheets)
};

inline HtmlFacts html_facts(const XmlElement& root) {
  std::vector<const XmlElement*> all;
  root.collect(all);
  HtmlFacts f;
  for (const XmlElement* e : all) {
    if (const std::string* id = e->attribute("id"))
      if (!f.ids.insert(*id).second) f.duplicate_ids.push_back(*id);
    f.svgs += e->name == "svg";
    f.scripts += e->name == "script";
    f.links += e->name == "link";
    for (const char* a : {"src", "href"})
      if (const std::string* v = e->attribute(a)) f.external += v->rfind("http", 0) == 0;
  }
  return f;
}

class XmlError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class XmlParser {
 public:
  explicit XmlParser(const std::string& text) : s_(text) {}

  std::unique_ptr<XmlElement> parse() {
    skip_misc(true);
    if (!peek("<")) fail("expected the root element");
    auto root = element();
    skip_misc(false);
    if (pos_ != s_.size()) fail("content after the root element");
    return root;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    long line = 1;
    for (std::size_t i = 0; i < pos_ && i < s_.size(); ++i) line += s_[i] == '\n';
    throw XmlError("line " + std::to_string(line) + ": " + what);
  }
  bool peek(const char* t) const { return s_.compare(pos_, std::char_traits<char>::length(t), t) == 0; }
  void expect(const char* t) {
    if (!peek(t)) fail(std::string("expected '") + t + "'");
    pos_ += std::char_traits<char>::length(t);
  }
  void skip_space() {
    while (pos_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[pos_]))) ++pos_;
  }
  void skip_until(const char* end) {
    const std::size_t e = s_.find(end, pos_);
    if (e == std::string::npos) fail(std::string("unterminated construct, expected '") + end + "'");
    pos_ = e + std::char_traits<char>::length(end);
  }
  // Prolog / epilog: XML declaration, processing instructions, comments, DOCTYPE (before the root only).
  void skip_misc(bool prolog) {
    for (;;) {
      skip_space();
      if (peek("<?"))
        skip_until("?>");
      else if (peek("<!--"))
        skip_until("-->");
      else if (prolog && peek("<!DOCTYPE")) {
        if (s_.find('[', pos_) < s_.find('>', pos_))
          skip_until("]>");
        else
          skip_until(">");
      } else
        return;
    }
  }
  std::string name() {
    const std::size_t start = pos_;
    while (pos_ < s_.size() && (std::isalnum(static_cast<unsigned char>(s_[pos_])) || s_[pos_] == ':' ||
                                s_[pos_] == '-' || s_[pos_] == '_' || s_[pos_] == '.'))
      ++pos_;
    if (pos_ == start) fail("expected a name");
    return s_.substr(start, pos_ - start);
  }
  void entity(std::string& out) {
    expect("&");
    const std::size_t semi = s_.find(';', pos_);
    if (semi == std::string::npos || semi - pos_ > 10) fail("unterminated entity");
    const std::string e = s_.substr(pos_, semi - pos_);
    pos_ = semi + 1;
    if (e == "amp")
      out += '&';
    else if (e == "lt")
      out += '<';
    else if (e == "gt")
      out += '>';
    else if (e == "quot")
      out += '"';
    else if (e == "apos")
      out += '\'';
    else if (e.size() > 1 && e[0] == '#') {
      const bool hex = e[1] == 'x';
      const unsigned long cp = std::stoul(e.substr(hex ? 2 : 1), nullptr, hex ? 16 : 10);
      if (cp > 0x10FFFF || (cp >= 0xD800 && cp <= 0xDFFF)) fail("invalid character reference &" + e + ";");
      imualign::append_utf8(out, static_cast<char32_t>(cp));
    } else
      fail("undefined entity &" + e + ";");
  }
  std::unique_ptr<XmlElement> element() {
    expect("<");
    auto el = std::make_unique<XmlElement>();
    el->name = name();
    for (;;) {
      skip_space();
      if (peek("/>")) {
        pos_ += 2;
        return el;
      }
      if (peek(">")) {
        ++pos_;
        break;
      }
      const std::string key = name();
      skip_space();
      expect("=");
      skip_space();
      if (pos_ >= s_.size() || (s_[pos_] != '"' && s_[pos_] != '\'')) fail("attribute value must be quoted");
      const char quote = s_[pos_++];
      std::string value;
      while (pos_ < s_.size() && s_[pos_] != quote) {
        if (s_[pos_] == '<') fail("'<' in attribute value");
        if (s_[pos_] == '&')
          entity(value);
        else
          value += s_[pos_++];
      }
      expect(quote == '"' ? "\"" : "'");
      if (!el->attributes.emplace(key, value).second) fail("duplicate attribute " + key);
    }
    for (;;) {
      if (pos_ >= s_.size()) fail("unclosed element <" + el->name + ">");
      if (peek("</")) {
        pos_ += 2;
        const std::string end = name();
        if (end != el->name) fail("</" + end + "> closes <" + el->name + ">");
        skip_space();
        expect(">");
        return el;
      }
      if (peek("<!--"))
        skip_until("-->");
      else if (peek("<![CDATA[")) {
        const std::size_t start = pos_ + 9;
        skip_until("]]>");
        el->text += s_.substr(start, pos_ - 3 - start);
      } else if (peek("<?"))
        skip_until("?>");
      else if (peek("<")) {
        auto child = element();
        el->text += child->text;
        el->children.push_back(std::move(child));
      } else if (peek("&"))
        entity(el->text);
      else
        el->text += s_[pos_++];
    }
  }

  const std::string& s_;
  std::size_t pos_ = 0;
};

inline std::unique_ptr<XmlElement> parse_xml(const std::string& text) {
  return XmlParser(text).parse();
}

}  // namespace imualign::testing
