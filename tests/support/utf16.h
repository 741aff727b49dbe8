#pragma once
// UTF-16 encodings of test text, as Windows tools write files ("Unicode text" in Excel, PowerShell redirection).
#include <string>
#include <string_view>

namespace imualign::testing {

/// `utf8` (code points below U+10000 only, enough for test names) as UTF-16, little-endian unless `big_endian`, with
/// the byte-order mark U+FEFF first when `bom`.
inline std::string to_utf16(std::string_view utf8, bool big_endian = false, bool bom = true) {
  std::string out;
  const auto put = [&](unsigned u) {
    const char hi = static_cast<char>(u >> 8), lo = static_cast<char>(u & 0xFF);
    out += big_endian ? hi : lo;
    out += big_endian ? lo : hi;
  };
  if (bom) put(0xFEFF);
  for (std::size_t i = 0; i < utf8.size();) {
    const auto b = static_cast<unsigned char>(utf8[i]);
    unsigned cp = b;
    std::size_t n = 1;
    if (b >= 0xE0) {
      cp = b & 0x0Fu, n = 3;
    } else if (b >= 0xC0) {
      cp = b & 0x1Fu, n = 2;
    }
    for (std::size_t k = 1; k < n; ++k) cp = (cp << 6) | (static_cast<unsigned char>(utf8[i + k]) & 0x3Fu);
    put(cp);
    i += n;
  }
  return out;
}

}  // namespace imualign::testing
