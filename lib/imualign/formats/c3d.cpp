#include "imualign/core/first_use.h"
#include "imualign/formats/c3d.h"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <map>
#include <optional>
#include <vector>

#include "imualign/core/error.h"
#include "imualign/core/file_read.h"
#include "imualign/core/text.h"

// Section and word numbers below are those of C3D.org, "The C3D File Format User Guide" (2008 edition and the
// c3d.org HTML version of it): the header is block 1 (256 16-bit words, word 1 first), blocks are 512 bytes and
// numbered from 1.
namespace imualign {
namespace {

constexpr std::uint64_t kBlockBytes = 512;
constexpr int kProcessorIntel = 84;
constexpr int kProcessorDec = 85;
constexpr int kProcessorMips = 86;
constexpr unsigned char kHeaderMagic = 0x50;
/// Relative difference above which a header copy and its parameter are reported as disagreeing: the header
/// floats are the same 32-bit values as the parameters when a writer is consistent, so only real differences
/// (not rounding) exceed it.
constexpr double kCopyAgreementRel = 1e-5;
/// ANALOG:RATE / POINT:RATE must be this close to an integer to be taken as samples per frame (rates are floats
/// such as 2000 and 250, so a true ratio is integral to float precision).
constexpr double kAnalogRatioIntegralTol = 1e-3;
/// Frames allowed when a frame holds no bytes (no points, no analog): nothing in the file bounds the count then,
/// and the time axis alone would otherwise allocate up to 2^32 doubles. 2^20 frames is 2.9 h at 100 Hz.
constexpr std::uint64_t kMaxFramesWithoutData = std::uint64_t{1} << 20;
/// Largest count (points, channels, samples per channel) a 16-bit C3D field can hold, read as unsigned.
constexpr double kMaxCount = 65535.0;
/// Largest frame number of the 32-bit TRIAL fields.
constexpr double kMaxFrameNumber = 4294967295.0;
/// floor(residual float) at or above this cannot be a 16-bit residual word stored as a float; such a sample is
/// taken as invalid (as is a negative float, whatever its low 16 bits).
constexpr double kMaxResidualFloat = 4294967296.0;  // 2^32
/// Motion Analysis Cortex (2.1 at least) writes an occluded marker of a float file as X = Y = Z = 9999999 in
/// POINT:UNITS with a residual that need not be negative (BTK, btkC3DFileIO.cpp, reads such samples as invalid).
/// 9999999 mm is 9999.999 m, just inside kMaxPlausibleMarkerCoordinateM, so without this it would be a valid
/// sample 10 km away.
constexpr float kOcclusionSentinel = 9999999.0f;
/// Frame rates outside [kMinPlausibleFrameRateHz, kMaxPlausibleFrameRateHz] are corrupt numbers (a float of the
/// wrong byte order or format reads as 1e-30 or 1e30), not measurements: the bounds are one frame per 17 minutes
/// and 100 times the fastest optical motion-capture systems (about 10 kHz).
constexpr double kMinPlausibleFrameRateHz = 1e-3;
constexpr double kMaxPlausibleFrameRateHz = 1e6;
/// An int16 scale (POINT:SCALE > 0, POINT:UNITS per count) below kMinPlausibleIntScale is a corrupt number: 1e-6 m
/// per count spans 3.3 cm with the whole int16 range, and a smaller one puts every marker near the origin, where no
/// plausibility bound sees it (a huge scale gives coordinates beyond kMaxPlausibleMarkerCoordinateM, gaps counted
/// in a warning). A float scale (< 0) only scales the residual, so its size is not checked.
constexpr double kMinPlausibleIntScale = 1e-6;
/// Number of labels quoted in the warning about generic labels.
constexpr std::size_t kQuotedLabels = 3;

enum class Processor { kIntel, kDec, kMips };

const char* processor_name(Processor p) {
  switch (p) {
    case Processor::kIntel:
      return "Intel";
    case Processor::kDec:
      return "DEC";
    case Processor::kMips:
      return "SGI/MIPS";
  }
  return "?";
}

/// VAX F-floating from its four bytes as stored by a DEC processor: two little-endian 16-bit words, the first
/// holding sign, 8-bit exponent (bias 128) and the top 7 fraction bits, with a hidden 0.1 binary point
/// ("0.1f x 2^(e-128)"), i.e. (1 + f/2^23) * 2^(e-129). Exponent 0 is zero (sign 0) or a reserved operand (NaN).
float dec_float(const unsigned char* b) {
  const std::uint32_t high = static_cast<std::uint32_t>(b[0]) | (static_cast<std::uint32_t>(b[1]) << 8);
  const std::uint32_t low = static_cast<std::uint32_t>(b[2]) | (static_cast<std::uint32_t>(b[3]) << 8);
  const std::uint32_t bits = (high << 16) | low;
  const bool negative = (bits >> 31) != 0;
  const int exponent = static_cast<int>((bits >> 23) & 0xFFu);
  const std::uint32_t fraction = bits & 0x7FFFFFu;
  if (exponent == 0) return negative ? std::numeric_limits<float>::quiet_NaN() : 0.0f;
  const double magnitude = std::ldexp(1.0 + static_cast<double>(fraction) / 8388608.0, exponent - 129);
  return static_cast<float>(negative ? -magnitude : magnitude);
}

/// Little/big-endian integers and the three float formats, all bounds-checked against the whole file.
class Bytes {
 public:
  Bytes(std::string_view bytes, const std::string& file) : bytes_(bytes), file_(file) {}

  std::uint64_t size() const { return bytes_.size(); }
  const std::string& file() const { return file_; }
  void set_processor(Processor p) { processor_ = p; }
  Processor processor() const { return processor_; }

  [[noreturn]] void fail(std::uint64_t at, const std::string& message) const {
    throw InputError(file_, 0, fmt::format("byte {}: {}", at, message));
  }

  /// Throws unless [at, at + n) lies inside the file.
  void need(std::uint64_t at, std::uint64_t n, const char* what) const {
    if (at > size() || n > size() - at)
      fail(at, fmt::format("{} ({} bytes) runs past the end of the file ({} bytes)", what, n, size()));
  }

  const unsigned char* ptr(std::uint64_t at) const {
    return reinterpret_cast<const unsigned char*>(bytes_.data()) + at;
  }

  std::uint8_t u8(std::uint64_t at, const char* what) const {
    need(at, 1, what);
    return *ptr(at);
  }
  std::int8_t i8(std::uint64_t at, const char* what) const { return static_cast<std::int8_t>(u8(at, what)); }
  std::uint16_t u16(std::uint64_t at, const char* what) const {
    need(at, 2, what);
    return u16_unchecked(ptr(at));
  }
  std::int16_t i16(std::uint64_t at, const char* what) const { return static_cast<std::int16_t>(u16(at, what)); }
  float f32(std::uint64_t at, const char* what) const {
    need(at, 4, what);
    return f32_unchecked(ptr(at));
  }

  std::uint16_t u16_unchecked(const unsigned char* b) const {
    if (processor_ == Processor::kMips) return static_cast<std::uint16_t>((b[0] << 8) | b[1]);
    return static_cast<std::uint16_t>(b[0] | (b[1] << 8));
  }
  float f32_unchecked(const unsigned char* b) const {
    switch (processor_) {
      case Processor::kDec:
        return dec_float(b);
      case Processor::kMips: {
        const std::uint32_t bits = (std::uint32_t{b[0]} << 24) | (std::uint32_t{b[1]} << 16) |
                                   (std::uint32_t{b[2]} << 8) | std::uint32_t{b[3]};
        return std::bit_cast<float>(bits);
      }
      case Processor::kIntel:
        break;
    }
    const std::uint32_t bits =
        std::uint32_t{b[0]} | (std::uint32_t{b[1]} << 8) | (std::uint32_t{b[2]} << 16) | (std::uint32_t{b[3]} << 24);
    return std::bit_cast<float>(bits);
  }

 private:
  std::string_view bytes_;
  const std::string& file_;
  Processor processor_ = Processor::kIntel;
};

/// One parameter record of the parameter section; its data stay in the file bytes.
struct Parameter {
  int group_id = 0;
  std::string name;  // upper case
  int type = 0;      // -1 char, 1 byte, 2 int16, 4 float
  std::vector<std::uint64_t> dims;
  std::uint64_t data_at = 0;  // byte offset of the data in the file
  std::uint64_t count = 0;    // number of elements (product of dims; 1 for a scalar)
};

struct ParameterSection {
  std::uint64_t begin = 0;  // byte offset of the section header
  std::uint64_t end = 0;    // one past the last byte of the last parameter block
  std::uint64_t records_end = 0;  // one past the last byte of the last record read (names, data, descriptions)
  int blocks = 0;
  std::map<int, std::string> group_names;   // by positive group id
  std::map<std::string, Parameter> by_key;  // "GROUP:NAME"
  /// Set when the chain ended at a record that is cut off by the section's end or whose offset word leads out of
  /// the section: what was wrong, starting "byte N: ". The records before it were read; those after it are lost.
  std::string chain_break;
};

std::string upper(std::string s) {
  for (char& c : s)
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  return s;
}
std::string trim(std::string_view s) {
  const auto is_pad = [](char c) { return c == ' ' || c == '\0' || c == '\t' || c == '\r' || c == '\n'; };
  std::size_t b = 0, e = s.size();
  while (b < e && is_pad(s[b])) ++b;
  while (e > b && is_pad(s[e - 1])) --e;
  return std::string(s.substr(b, e - b));
}

/// A string parameter's text up to its first NUL, trimmed: C-string writers end a name there and may leave other
/// bytes of their buffer after it. `dropped` is the number of bytes after the NUL (0 when there is none).
std::string before_nul(const std::string& s, std::size_t& dropped) {
  const std::size_t nul = s.find('\0');
  dropped = nul == std::string::npos ? 0 : s.size() - nul - 1;
  return nul == std::string::npos ? s : trim(std::string_view(s).substr(0, nul));
}

/// A label of no marker's name: empty, a number alone or after "*" (Vicon's unlabelled trajectories) or "M"
/// (Motion Analysis), or "MARKER", "POINT" (this reader's name for a missing label), "UNLABELED" or "UNNAMED"
/// with or without a number, in any case, with an optional '_', '-' or space before the number.
bool generic_label(const std::string& label) {
  std::size_t digits = label.size();
  while (digits > 0 && label[digits - 1] >= '0' && label[digits - 1] <= '9') --digits;
  std::string prefix = upper(label.substr(0, digits));
  const bool numbered = digits < label.size();
  if (numbered && !prefix.empty() && (prefix.back() == '_' || prefix.back() == '-' || prefix.back() == ' '))
    prefix.pop_back();
  if (prefix == "MARKER" || prefix == "POINT" || prefix == "UNLABELED" || prefix == "UNLABELLED" ||
      prefix == "UNNAMED")
    return true;
  return numbered ? prefix.empty() || prefix == "*" || prefix == "M" : label.empty();
}

/// 'a', 'b', 'c', ... : the first kQuotedLabels of `names`.
std::string quoted_list(const std::vector<std::string>& names) {
  std::string out;
  for (std::size_t i = 0; i < names.size() && i < kQuotedLabels; ++i)
    out += fmt::format("{}'{}'", i == 0 ? "" : ", ", names[i]);
  if (names.size() > kQuotedLabels) out += ", ...";
  return out;
}

/// A label or unit as UTF-8: kept when it is valid UTF-8, else read as ISO 8859-1 (Latin-1, the code page of the
/// old DOS and Windows writers), one byte per character. `converted` is set when the bytes were re-encoded.
std::string as_utf8(std::string s, bool& converted) {
  converted = false;
  if (find_invalid_utf8(s) == std::string::npos) return s;
  converted = true;
  return latin1_to_utf8(s);
}

/// Walks the chain of groups and parameters (User Guide, "Parameter section"): each record is a signed name
/// length (negative = locked, 0 = end), a signed id (negative = group, positive = parameter of group |id|), the
/// name, a 16-bit offset from that offset word to the next record (0 = last), then the group description or the
/// parameter's type, dimensions, data and description.
/// `header_data_begin` (header word 9 as a byte offset) bounds the records when the section header's block count
/// falls short of them: records may then run on to the data, with a warning.
ParameterSection read_parameter_section(const Bytes& in, std::uint64_t begin, int blocks,
                                        std::uint64_t header_data_begin, std::vector<std::string>& warnings) {
  ParameterSection section;
  section.begin = begin;
  section.blocks = blocks;
  const std::uint64_t claimed_end = begin + static_cast<std::uint64_t>(blocks) * kBlockBytes;
  section.end = claimed_end;
  if (header_data_begin > claimed_end && header_data_begin <= in.size()) section.end = header_data_begin;
  if (section.end > in.size()) {
    // A block count past the end of the file: the records are read as far as the file goes (a record cut off
    // there is an error); the data start must then come after them.
    warnings.push_back(fmt::format("byte {}: parameter section of {} blocks ends at byte {}, past the end of the file "
                                   "({} bytes)",
                                   begin + 2, blocks, claimed_end, in.size()));
    section.end = in.size();
  }
  const auto extent = [&](std::uint64_t description_at) {
    // The record runs to the end of its description (a length byte, then the text) where that is readable.
    std::uint64_t e = description_at;
    if (description_at < section.end) e = description_at + 1 + in.u8(description_at, "description length");
    section.records_end = std::max(section.records_end, std::min(e, section.end));
  };
  const auto need_in_section = [&](std::uint64_t at, std::uint64_t n, const char* what) {
    if (at > section.end || n > section.end - at)
      in.fail(at,
              fmt::format("{} ({} bytes) runs past the end of the parameter section (byte {})", what, n, section.end));
  };

  std::uint64_t pos = begin + 4;
  while (pos + 2 <= section.end) {
    const int name_length = in.i8(pos, "parameter name length");
    const int id = in.i8(pos + 1, "parameter group id");
    if (name_length == 0) break;
    try {
      const std::uint64_t n = static_cast<std::uint64_t>(std::abs(name_length));
      need_in_section(pos + 2, n + 2, "parameter name and offset");
      // Names are upper-cased and trimmed: some writers pad them with spaces or NULs.
      const std::string name = upper(trim(std::string_view(reinterpret_cast<const char*>(in.ptr(pos + 2)), n)));
      const std::uint64_t offset_at = pos + 2 + n;
      const std::int16_t offset = in.i16(offset_at, "parameter offset");
      const std::uint64_t body = offset_at + 2;

      section.records_end = std::max(section.records_end, body);
      if (id < 0) {
        // The guide requires unique group ids and names; a second definition of an id does not rename it.
        const auto [group, inserted] = section.group_names.emplace(-id, name);
        if (!inserted && group->second != name)
          warnings.push_back(fmt::format("byte {}: group id {} is defined twice, as {} and as {}; {} is used", pos,
                                         -id, group->second, name, group->second));
        extent(body);
      } else if (id > 0) {
        need_in_section(body, 2, "parameter type and dimension count");
        Parameter p;
        p.group_id = id;
        p.name = name;
        p.type = in.i8(body, "parameter type");
        const int ndims = in.u8(body + 1, "parameter dimension count");
        need_in_section(body + 2, static_cast<std::uint64_t>(ndims), "parameter dimensions");
        p.count = 1;
        const std::uint64_t room = section.end - (body + 2 + static_cast<std::uint64_t>(ndims));
        for (int d = 0; d < ndims; ++d) {
          const std::uint64_t dim = in.u8(body + 2 + static_cast<std::uint64_t>(d), "parameter dimension");
          p.dims.push_back(dim);
          p.count *= dim;
          if (p.count > room)  // dims are at most 255 each, so this check before the next product avoids overflow
            in.fail(body + 2,
                    fmt::format("dimensions of parameter {} multiply past the end of the parameter section", name));
        }
        p.data_at = body + 2 + static_cast<std::uint64_t>(ndims);
        const int element_bytes = std::abs(p.type);
        if (p.type == -1 || p.type == 1 || p.type == 2 || p.type == 4) {
          need_in_section(p.data_at, p.count * static_cast<std::uint64_t>(element_bytes), "parameter data");
          extent(p.data_at + p.count * static_cast<std::uint64_t>(element_bytes));
          // Parameters may precede their group; the group name is resolved after the whole chain is read.
          const auto key = fmt::format("{}:{}", p.group_id, p.name);
          if (!section.by_key.emplace(key, std::move(p)).second)
            warnings.push_back(fmt::format("parameter {} of group {} appears twice; the first is used", name, id));
        } else {
          warnings.push_back(fmt::format("byte {}: parameter {} has unknown type {}; ignored", body, name, p.type));
        }
      } else {
        warnings.push_back(fmt::format("byte {}: record {} has group id 0; ignored", pos, name));
      }

      if (offset == 0) break;
      // A record longer than 32767 bytes only fits if the offset word is read as unsigned.
      const std::uint64_t next = offset_at + static_cast<std::uint16_t>(offset);
      if (next > section.end) {
        // An offset leading out of the section (a c3d.org sample ends its chain with an empty group whose offset is
        // -1) ends the chain here: the records read so far stand, and the caller refuses the file if the POINT
        // parameters it needs were not among them.
        section.chain_break =
            offset < 0 ? fmt::format("byte {}: parameter offset {} (record '{}') points before its record", offset_at,
                                     offset, name)
                       : fmt::format("byte {}: parameter offset {} (record '{}') points to byte {}, outside the "
                                     "parameter section (bytes {}..{})",
                                     offset_at, offset, name, next, section.begin, section.end);
        warnings.push_back(section.chain_break + "; the parameter chain is taken to end there");
        break;
      }
      if (offset < 0)
        warnings.push_back(fmt::format("byte {}: parameter offset read as unsigned ({})", offset_at,
                                       static_cast<std::uint16_t>(offset)));
      pos = next;
    } catch (const InputError& e) {
      // A record cut off by the end of the section (or whose dimensions multiply past it) ends the chain like an
      // offset leading out of it; its message keeps the byte of the offending item.
      section.chain_break = e.message();
      warnings.push_back(fmt::format("{}; the parameter chain is taken to end before that record (byte {})",
                                     e.message(), pos));
      break;
    }
  }

  if (section.records_end > claimed_end)
    warnings.push_back(fmt::format("byte {}: the parameter records run to byte {}, past the {} blocks the section "
                                   "header gives; read up to the data start of header word 9",
                                   begin + 2, section.records_end, blocks));
  else
    section.end = std::min(claimed_end, in.size());

  // Re-key by group name.
  std::map<std::string, Parameter> by_name;
  for (auto& [key, p] : section.by_key) {
    const auto g = section.group_names.find(p.group_id);
    if (g == section.group_names.end()) {
      warnings.push_back(
          fmt::format("parameter {} belongs to group {}, which is not defined; ignored", p.name, p.group_id));
      continue;
    }
    // Two groups of one name (ids differ) holding a parameter of one name: the one earlier in the file is used.
    const std::string name_key = g->second + ":" + p.name;
    const auto [it, inserted] = by_name.emplace(name_key, p);
    if (!inserted) {
      warnings.push_back(fmt::format("parameter {} is in two groups named {} (ids {} and {}); the first in the file "
                                     "is used",
                                     name_key, g->second, std::min(it->second.group_id, p.group_id),
                                     std::max(it->second.group_id, p.group_id)));
      if (p.data_at < it->second.data_at) it->second = std::move(p);
    }
  }
  section.by_key = std::move(by_name);
  return section;
}

class Parameters {
 public:
  Parameters(const Bytes& in, const ParameterSection& section) : in_(in), section_(section) {}

  const Parameter* find(const std::string& group, const std::string& name) const {
    const auto it = section_.by_key.find(group + ":" + name);
    return it == section_.by_key.end() ? nullptr : &it->second;
  }

  /// Element i of a numeric parameter; int16 words are read as unsigned when `unsigned_int16` (counts and block
  /// numbers, which the User Guide allows to exceed 32767).
  std::optional<double> number(const Parameter* p, std::uint64_t i = 0, bool unsigned_int16 = false) const {
    if (p == nullptr || i >= p->count) return std::nullopt;
    switch (p->type) {
      case 1:
        return static_cast<double>(in_.u8(p->data_at + i, "parameter data"));
      case 2: {
        const std::uint16_t w = in_.u16(p->data_at + 2 * i, "parameter data");
        return unsigned_int16 ? static_cast<double>(w) : static_cast<double>(static_cast<std::int16_t>(w));
      }
      case 4:
        return static_cast<double>(in_.f32(p->data_at + 4 * i, "parameter data"));
      default:
        return std::nullopt;
    }
  }
  std::optional<double> number(const std::string& group, const std::string& name, bool unsigned_int16 = false) const {
    return number(find(group, name), 0, unsigned_int16);
  }

  /// A character parameter as strings: dims[0] is the string length, the other dims count the strings.
  std::vector<std::string> strings(const Parameter* p) const {
    std::vector<std::string> out;
    if (p == nullptr || p->type != -1) return out;
    const std::uint64_t length = p->dims.empty() ? 1 : p->dims[0];
    if (length == 0) return out;
    const std::uint64_t n = p->count / length;
    for (std::uint64_t k = 0; k < n; ++k)
      out.push_back(trim(std::string_view(reinterpret_cast<const char*>(in_.ptr(p->data_at + k * length)), length)));
    return out;
  }

 private:
  const Bytes& in_;
  const ParameterSection& section_;
};

bool differ(double a, double b) {
  return std::abs(a - b) > kCopyAgreementRel * std::max(std::abs(a), std::abs(b));
}

/// Length unit of POINT:UNITS -> metres per unit.
std::optional<double> metres_per_point_unit(const std::string& unit) {
  const std::string u = ascii_lower(trim(unit));
  if (u == "mm" || u == "millimeter" || u == "millimeters" || u == "millimetre" || u == "millimetres") return 1e-3;
  if (u == "cm" || u == "centimeter" || u == "centimeters" || u == "centimetre" || u == "centimetres") return 1e-2;
  if (u == "m" || u == "meter" || u == "meters" || u == "metre" || u == "metres") return 1.0;
  return std::nullopt;
}

std::string fmt_number(double v) {
  return fmt::format("{}", v);
}

/// A parameter value that must be a count or block number: a whole number in [0, 65535] (a float-typed copy
/// from some writers included), else nullopt.
std::optional<long> count_value(std::optional<double> v) {
  if (!v || !std::isfinite(*v) || *v < 0 || *v > kMaxCount || *v != std::floor(*v)) return std::nullopt;
  return static_cast<long>(*v);
}

}  // namespace

void C3dOptions::validate() const {
  require(max_file_bytes > 0, "C3dOptions::max_file_bytes must be positive");
}

MarkerTable read_c3d(const std::filesystem::path& path, const C3dOptions& options, const std::string& display_name) {
  options.validate();
  const std::string name = display_name.empty() ? path.string() : display_name;
  const FileBytes bytes = read_file_bytes(path, name, options.max_file_bytes);
  return parse_c3d(bytes.view(), name, options);
}

MarkerTable parse_c3d(std::string_view bytes, const std::string& display_name, const C3dOptions& options) {
  options.validate();
  Bytes in(bytes, display_name);
  MarkerTable table;
  table.source = display_name;
  table.format = "c3d";
  if (in.size() > options.max_file_bytes)
    in.fail(0, fmt::format("{} bytes exceed the limit of {} bytes", in.size(), options.max_file_bytes));

  // Header, word 1: byte 1 = block of the parameter section, byte 2 = 0x50.
  in.need(0, kBlockBytes, "header block");
  const std::uint64_t parameter_block = in.u8(0, "parameter block pointer");
  if (in.u8(1, "header key") != kHeaderMagic)
    in.fail(1, fmt::format("not a C3D file: header byte 2 is 0x{:02X}, not 0x50", in.u8(1, "header key")));
  if (parameter_block < 2)
    in.fail(0, fmt::format("parameter section pointer is block {}; it must come after the header block 1",
                           parameter_block));
  const std::uint64_t parameter_begin = (parameter_block - 1) * kBlockBytes;
  in.need(parameter_begin, 4, "parameter section header");

  // Parameter section header: byte 3 = number of parameter blocks, byte 4 = 83 + processor type.
  const int processor_byte = in.u8(parameter_begin + 3, "processor type");
  switch (processor_byte) {
    case kProcessorIntel:
      in.set_processor(Processor::kIntel);
      break;
    case kProcessorDec:
      in.set_processor(Processor::kDec);
      break;
    case kProcessorMips:
      in.set_processor(Processor::kMips);
      break;
    default:
      in.fail(parameter_begin + 3,
              fmt::format("unknown processor type {} (84 Intel, 85 DEC, 86 SGI/MIPS)", processor_byte));
  }
  int parameter_blocks = in.u8(parameter_begin + 2, "number of parameter blocks");

  // Header words 2..12 in the file's byte order.
  const long header_points = in.u16(2, "header word 2");
  const long header_analog_total = in.u16(4, "header word 3");
  const long header_first = in.u16(6, "header word 4");
  const long header_last = in.u16(8, "header word 5");
  const long header_max_gap = in.u16(10, "header word 6");
  const double header_scale = in.f32(12, "header words 7-8");
  const long header_data_start = in.u16(16, "header word 9");
  const long header_analog_per_channel = in.u16(18, "header word 10");
  const double header_rate = in.f32(20, "header words 11-12");

  if (parameter_blocks == 0) {
    // Not allowed by the guide, but the section can still be bounded by the data that follow it.
    const std::uint64_t to_data = header_data_start > static_cast<long>(parameter_block)
                                      ? static_cast<std::uint64_t>(header_data_start) - parameter_block
                                      : 0;
    if (to_data == 0 || to_data > 255)
      in.fail(parameter_begin + 2, "the parameter section has 0 blocks and header word 9 does not bound it");
    parameter_blocks = static_cast<int>(to_data);
    table.warnings.push_back(
        fmt::format("parameter section header gives 0 blocks; {} assumed from header word 9", parameter_blocks));
  }
  const std::uint64_t header_data_begin =
      header_data_start >= 1 ? (static_cast<std::uint64_t>(header_data_start) - 1) * kBlockBytes : 0;
  const ParameterSection section =
      read_parameter_section(in, parameter_begin, parameter_blocks, header_data_begin, table.warnings);
  const Parameters params(in, section);
  if (!section.chain_break.empty()) {
    // A broken chain is accepted only when the records before the break hold the point parameters: taking the
    // header's copies for parameters that may have been lost after it would be a guess.
    std::string missing;
    const auto require_point = [&](const char* name) {
      if (params.find("POINT", name) == nullptr)
        missing += fmt::format("{}POINT:{}", missing.empty() ? "" : ", ", name);
    };
    require_point("USED");
    require_point("SCALE");
    require_point("RATE");
    const auto used = params.number("POINT", "USED", true);
    if (used ? *used > 0 : header_points > 0) {
      require_point("LABELS");
      require_point("UNITS");
    }
    if (!missing.empty())
      throw InputError(display_name, 0,
                       fmt::format("{}, and the records before it lack {}", section.chain_break, missing));
  }
  const auto position_of = [](const Parameter* p, std::uint64_t fallback) { return p ? p->data_at : fallback; };

  // Number of points: POINT:USED (header word 2 is its copy).
  long points = header_points;
  if (const auto used = params.number("POINT", "USED", true)) {
    const auto count = count_value(used);
    if (!count) in.fail(params.find("POINT", "USED")->data_at, fmt::format("POINT:USED is {}", *used));
    points = *count;
    if (points != header_points)
      table.warnings.push_back(
          fmt::format("POINT:USED is {} but header word 2 says {}; POINT:USED is used", points, header_points));
  } else {
    table.warnings.push_back(fmt::format("no POINT:USED; header word 2 gives {} points", header_points));
  }

  // Storage: a negative POINT:SCALE means 32-bit floats already in POINT:UNITS, else int16 x scale.
  double scale = header_scale;
  const auto scale_usable = [](double s) {
    return std::isfinite(s) && s != 0 && (s < 0 || s >= kMinPlausibleIntScale);
  };
  const Parameter* scale_param = params.find("POINT", "SCALE");
  if (const auto s = params.number(scale_param)) {
    if (!scale_usable(*s) && scale_usable(header_scale)) {
      table.warnings.push_back(
          fmt::format("POINT:SCALE is {}, not usable; header words 7-8 ({}) are used", *s, header_scale));
    } else {
      if (differ(*s, header_scale))
        table.warnings.push_back(
            fmt::format("POINT:SCALE is {} but header words 7-8 say {}; POINT:SCALE is used", *s, header_scale));
      scale = *s;
    }
  }
  if (!std::isfinite(scale)) in.fail(position_of(scale_param, 12), fmt::format("point scale is {}", scale));
  bool float_storage = scale < 0;
  if (scale == 0 && points > 0)
    in.fail(position_of(scale_param, 12), "point scale is 0, so integer coordinates cannot be scaled");
  if (!scale_usable(scale) && scale != 0 && points > 0)
    in.fail(position_of(scale_param, 12),
            fmt::format("point scale is {}, below the plausible {} units per count of integer storage (a corrupt "
                        "number, or one read in the wrong byte order or format)",
                        scale, kMinPlausibleIntScale));
  std::uint64_t word_bytes = float_storage ? 4 : 2;

  // Frame rate: POINT:RATE (header words 11-12 are its copy).
  double rate_hz = header_rate;
  const auto rate_usable = [](double r) {
    return std::isfinite(r) && r >= kMinPlausibleFrameRateHz && r <= kMaxPlausibleFrameRateHz;
  };
  const Parameter* rate_param = params.find("POINT", "RATE");
  if (const auto r = params.number(rate_param)) {
    if (!rate_usable(*r) && rate_usable(header_rate)) {
      table.warnings.push_back(
          fmt::format("POINT:RATE is {} Hz, not usable; header words 11-12 ({} Hz) are used", *r, header_rate));
    } else {
      if (differ(*r, header_rate))
        table.warnings.push_back(
            fmt::format("POINT:RATE is {} but header words 11-12 say {}; POINT:RATE is used", *r, header_rate));
      rate_hz = *r;
    }
  }
  if (!(rate_hz > 0) || !std::isfinite(rate_hz))
    in.fail(position_of(rate_param, 20), fmt::format("frame rate is {} Hz; it must be positive", rate_hz));
  if (!rate_usable(rate_hz))
    in.fail(position_of(rate_param, 20),
            fmt::format("frame rate is {} Hz, outside the plausible {} to {} Hz (a corrupt number, or one read in "
                        "the wrong byte order or format)",
                        rate_hz, kMinPlausibleFrameRateHz, kMaxPlausibleFrameRateHz));

  // Data start. The guide ("3D data section"; "Notes for programmers - C3D header", note 4) says the data
  // section starts at the block given by POINT:DATA_START, read as unsigned 16-bit, and that header word 9 is a
  // copy for quick access. Rule: POINT:DATA_START when present and sane (after the parameter section, not past
  // the end of the file), else header word 9 when sane; a disagreement is a warning.
  // A data start inside the blocks the section header gives, but after the last record, is sane too: the block
  // count, not the data, is then wrong (warned below).
  const auto data_start_sane = [&](long block) {
    if (block < 1) return false;
    const std::uint64_t at = (static_cast<std::uint64_t>(block) - 1) * kBlockBytes;
    return at >= section.records_end && at > section.begin && at <= in.size();
  };
  const auto data_start_problem = [&](long block, std::uint64_t at_byte) -> void {
    const std::uint64_t at = block < 1 ? 0 : (static_cast<std::uint64_t>(block) - 1) * kBlockBytes;
    if (at < section.records_end || at <= section.begin)
      in.fail(at_byte, fmt::format("data start block {} lies inside the header or parameter section (blocks 1..{})",
                                   block, (section.records_end + kBlockBytes - 1) / kBlockBytes));
    in.fail(at_byte,
            fmt::format("data start block {} (byte {}) is past the end of the file ({} bytes)", block, at, in.size()));
  };
  long data_start_block = header_data_start;
  const Parameter* data_start_param = params.find("POINT", "DATA_START");
  if (const auto d = params.number(data_start_param, 0, true)) {
    const long param_block = count_value(d).value_or(0);
    if (data_start_sane(param_block)) {
      if (param_block != header_data_start)
        table.warnings.push_back(
            fmt::format("POINT:DATA_START is block {} but header word 9 says {}; "
                        "POINT:DATA_START is used",
                        param_block, header_data_start));
      data_start_block = param_block;
    } else if (data_start_sane(header_data_start)) {
      table.warnings.push_back(
          fmt::format("POINT:DATA_START (block {}) is not usable; header word 9 (block {}) is used", param_block,
                      header_data_start));
    } else {
      data_start_problem(param_block, data_start_param->data_at);
    }
  } else {
    table.warnings.push_back("no POINT:DATA_START; header word 9 is used");
    if (!data_start_sane(header_data_start)) data_start_problem(header_data_start, 16);
  }
  const std::uint64_t data_begin = (static_cast<std::uint64_t>(data_start_block) - 1) * kBlockBytes;
  if (data_begin < section.end)
    table.warnings.push_back(fmt::format("data start block {} lies inside the {} blocks the parameter section header "
                                         "gives, after its last record; the section is taken to end there",
                                         data_start_block, parameter_blocks));

  // Analog samples stored after the points of each frame: ANALOG:USED channels x ANALOG:RATE / POINT:RATE
  // samples (header word 3 holds the product, word 10 the samples per channel).
  long analog_channels = 0;
  long analog_per_channel = header_analog_per_channel;
  std::uint64_t analog_total = static_cast<std::uint64_t>(header_analog_total);
  double analog_rate_hz = rate_hz * static_cast<double>(header_analog_per_channel);
  std::optional<std::uint64_t> header_analog_fallback;
  if (const auto used = params.number("ANALOG", "USED", true)) {
    const auto count = count_value(used);
    if (!count) in.fail(params.find("ANALOG", "USED")->data_at, fmt::format("ANALOG:USED is {}", *used));
    analog_channels = *count;
    if (analog_channels == 0) {
      analog_per_channel = 0;
    } else if (const auto ar = params.number("ANALOG", "RATE"); ar && *ar > 0 && std::isfinite(*ar)) {
      analog_rate_hz = *ar;
      const double ratio = *ar / rate_hz;
      if (ratio >= 0.5 && ratio <= kMaxCount &&
          std::abs(ratio - std::round(ratio)) <= kAnalogRatioIntegralTol * ratio) {
        analog_per_channel = static_cast<long>(std::round(ratio));
      } else {
        table.warnings.push_back(fmt::format("ANALOG:RATE / POINT:RATE = {} is not an integer; header used", ratio));
        analog_per_channel =
            header_analog_per_channel > 0 ? header_analog_per_channel : header_analog_total / analog_channels;
      }
    } else {
      analog_per_channel =
          header_analog_per_channel > 0 ? header_analog_per_channel : header_analog_total / analog_channels;
    }
    analog_total = static_cast<std::uint64_t>(analog_channels) * static_cast<std::uint64_t>(analog_per_channel);
    if (analog_total != static_cast<std::uint64_t>(header_analog_total)) {
      table.warnings.push_back(fmt::format("analog parameters give {} samples per frame but header word 3 says {}",
                                           analog_total, header_analog_total));
      header_analog_fallback = static_cast<std::uint64_t>(header_analog_total);
    }
  } else if (header_analog_per_channel > 0) {
    analog_channels = header_analog_total / header_analog_per_channel;
  }

  // Frame size; if the analog parameters do not fit the file but header word 3 does, the header wins (the points
  // are what this reader needs and they precede the analog samples).
  const auto frame_bytes_for = [&](std::uint64_t analog) {
    return (4 * static_cast<std::uint64_t>(points) + analog) * word_bytes;
  };
  // The 3-D and analog frames run to the end of the file, or to the rotation section of the ROTATION group
  // (C-Motion's 6-DOF extension; ezc3d reads it) whose own DATA_START block follows them.
  std::uint64_t data_limit = in.size();
  long rotation_start_block = 0;
  if (const Parameter* rotation_start = params.find("ROTATION", "DATA_START")) {
    const long block = count_value(params.number(rotation_start, 0, true)).value_or(0);
    const std::uint64_t at = block >= 1 ? (static_cast<std::uint64_t>(block) - 1) * kBlockBytes : 0;
    if (at > data_begin && at <= in.size()) {
      data_limit = at;
      rotation_start_block = block;
    } else {
      table.warnings.push_back(fmt::format("ROTATION:DATA_START (block {}) is not after the data start block {} "
                                           "inside the file; ignored",
                                           block, data_start_block));
    }
  }
  const std::uint64_t data_available = data_limit - data_begin;
  const auto fits = [&](std::int64_t count, std::uint64_t bytes_per_frame) {
    return count == 0 || (count > 0 && bytes_per_frame <= data_available / static_cast<std::uint64_t>(count));
  };
  // The data end in the file's last block, as a writer that pads to whole blocks leaves them.
  const auto ends_in_last_block = [&](std::int64_t count, std::uint64_t bytes_per_frame) {
    return fits(count, bytes_per_frame) && data_available - static_cast<std::uint64_t>(count) * bytes_per_frame <
                                               std::max(kBlockBytes, bytes_per_frame);
  };
  std::uint64_t frame_bytes = frame_bytes_for(analog_total);

  // Frame count (guide, "Reading the frame count", "Maintaining C3D frame count compatibility", "The TRIAL
  // group"): POINT:FRAMES (int16 read unsigned, or a float) is the count unless it is 65535; then
  // POINT:LONG_FRAMES (a float), else the 32-bit TRIAL:ACTUAL_START_FIELD..ACTUAL_END_FIELD range (two unsigned
  // 16-bit words each, least significant first; the guide's page writes the high word times 65535, a slip for
  // 65536), gives the longer count. Header words 4-5 are the raw data's range, which editors need not update;
  // they count only when no parameter does. A preferred count whose frames do not fit the file, or do not end in
  // its last block while another candidate's do, gives way to that candidate. The first frame number is TRIAL's
  // start when TRIAL agrees with the count used, else header word 4.
  const auto field32 = [&](const char* name) -> std::optional<std::int64_t> {
    const Parameter* p = params.find("TRIAL", name);
    if (p == nullptr) return std::nullopt;
    if (p->type == 2 && p->count >= 2)
      return static_cast<std::int64_t>(*params.number(p, 0, true)) +
             (static_cast<std::int64_t>(*params.number(p, 1, true)) << 16);
    const auto v = params.number(p, 0, true);
    if (!v || !std::isfinite(*v) || std::abs(*v) > kMaxFrameNumber) return std::nullopt;
    return static_cast<std::int64_t>(*v);
  };
  const auto trial_start = field32("ACTUAL_START_FIELD");
  const auto trial_end = field32("ACTUAL_END_FIELD");
  const bool trial_sane = trial_start && trial_end && *trial_start >= 1 && *trial_end >= *trial_start - 1;
  if (trial_start && trial_end && !trial_sane)
    table.warnings.push_back(fmt::format("TRIAL:ACTUAL_START_FIELD/END_FIELD ({}..{}) are not usable; ignored",
                                         *trial_start, *trial_end));
  const auto frames_param = [&](const char* name) -> std::optional<std::int64_t> {
    const auto v = params.number(params.find("POINT", name), 0, true);
    if (!v || !std::isfinite(*v) || *v < 0 || *v > kMaxFrameNumber || *v != std::floor(*v)) return std::nullopt;
    return static_cast<std::int64_t>(*v);
  };
  struct FrameCount {
    std::int64_t count;
    const char* source;
  };
  std::vector<FrameCount> counts;  // in the guide's order of preference
  const auto add_count = [&](std::optional<std::int64_t> n, const char* source) {
    if (n) counts.push_back({*n, source});
  };
  const auto point_frames = frames_param("FRAMES");
  const auto long_frames = frames_param("LONG_FRAMES");
  const std::optional<std::int64_t> trial_count =
      trial_sane ? std::optional<std::int64_t>(*trial_end - *trial_start + 1) : std::nullopt;
  const std::optional<std::int64_t> header_count =
      header_last >= header_first - 1 ? std::optional<std::int64_t>(header_last - header_first + 1) : std::nullopt;
  if (point_frames && *point_frames != static_cast<std::int64_t>(kMaxCount)) add_count(point_frames, "POINT:FRAMES");
  add_count(long_frames, "POINT:LONG_FRAMES");
  add_count(trial_count, "TRIAL:ACTUAL_START_FIELD..ACTUAL_END_FIELD");
  if (point_frames && *point_frames == static_cast<std::int64_t>(kMaxCount)) add_count(point_frames, "POINT:FRAMES");
  add_count(header_count, "header words 4-5");
  if (counts.empty())
    in.fail(6, fmt::format("frame count is negative: header first frame {}, last frame {}, and no POINT:FRAMES, "
                           "POINT:LONG_FRAMES or TRIAL range gives a count",
                           header_first, header_last));
  std::size_t chosen = 0;
  if (!ends_in_last_block(counts[0].count, frame_bytes)) {
    const auto first_where = [&](const auto& ok) {
      for (std::size_t k = 1; k < counts.size(); ++k)
        if (ok(counts[k].count)) return k;
      return std::size_t{0};
    };
    // A longer count is not taken when the frames it adds to a preferred count that fits are all zero bytes: they
    // are padding (an appended block), and would read as valid samples at the origin.
    const auto zeros_after_preferred = [&](std::int64_t n) {
      if (n <= counts[0].count || !fits(counts[0].count, frame_bytes)) return false;
      const unsigned char* b = in.ptr(data_begin + static_cast<std::uint64_t>(counts[0].count) * frame_bytes);
      const std::uint64_t extra = static_cast<std::uint64_t>(n - counts[0].count) * frame_bytes;
      return std::all_of(b, b + extra, [](unsigned char x) { return x == 0; });
    };
    chosen = first_where(
        [&](std::int64_t n) { return ends_in_last_block(n, frame_bytes) && !zeros_after_preferred(n); });
    if (chosen == 0 && !fits(counts[0].count, frame_bytes))
      chosen = first_where([&](std::int64_t n) { return fits(n, frame_bytes); });
  }
  std::int64_t frame_count = counts[chosen].count;
  std::string others;
  for (const FrameCount& c : counts)
    if (c.count != frame_count) others += fmt::format("{}{} gives {}", others.empty() ? "" : ", ", c.source, c.count);
  if (!others.empty())
    table.warnings.push_back(
        fmt::format("{} is {} frames but {}; {} is used", counts[chosen].source, frame_count, others,
                    counts[chosen].source));
  std::int64_t first_frame = trial_count && *trial_count == frame_count ? *trial_start : header_first;
  if (first_frame < 1) {
    // The guide (POINT:FRAMES): "there is no frame zero"; frame 1 keeps the time base from starting before 0 s.
    table.warnings.push_back(fmt::format("first frame number {} (header word 4); frame 1 assumed", first_frame));
    first_frame = 1;
  }

  // Analog parameters against header word 3: the header's count is taken when only it fits the file, or only
  // its data end in the file's last block.
  if (const std::uint64_t header_bytes = header_analog_fallback ? frame_bytes_for(*header_analog_fallback) : 0;
      header_analog_fallback && fits(frame_count, header_bytes) &&
      (!fits(frame_count, frame_bytes) ||
       (ends_in_last_block(frame_count, header_bytes) && !ends_in_last_block(frame_count, frame_bytes)))) {
    table.warnings.push_back("the analog parameters do not match the file's length; header word 3 is used");
    analog_total = *header_analog_fallback;
    frame_bytes = frame_bytes_for(analog_total);
  }
  // POINT:USED against header word 2, as for the analog counts: the header's number of points is taken when only
  // its frames end in the file's last block (a POINT:USED that disagrees with the data would otherwise read every
  // frame at the wrong stride).
  if (header_points != points && frame_count > 0 && (header_points == 0 || scale != 0)) {
    const std::uint64_t header_bytes = (4 * static_cast<std::uint64_t>(header_points) + analog_total) * word_bytes;
    if (!ends_in_last_block(frame_count, frame_bytes) && ends_in_last_block(frame_count, header_bytes)) {
      table.warnings.push_back(fmt::format("POINT:USED ({}) does not match the file's length; header word 2 ({}) "
                                           "is used",
                                           points, header_points));
      points = header_points;
      frame_bytes = frame_bytes_for(analog_total);
    }
  }
  // The sign of POINT:SCALE against that of header words 7-8 (the storage, int16 or float): the header's is taken
  // when only its frames end in the file's last block.
  if (scale_usable(header_scale) && (header_scale < 0) != float_storage && frame_count > 0) {
    const std::uint64_t header_word_bytes = header_scale < 0 ? 4 : 2;
    const std::uint64_t header_bytes = (4 * static_cast<std::uint64_t>(points) + analog_total) * header_word_bytes;
    if (!ends_in_last_block(frame_count, frame_bytes) && ends_in_last_block(frame_count, header_bytes)) {
      table.warnings.push_back(fmt::format("POINT:SCALE ({}) does not match the file's length; header words 7-8 ({}) "
                                           "are used",
                                           scale, header_scale));
      scale = header_scale;
      float_storage = scale < 0;
      word_bytes = header_word_bytes;
      frame_bytes = frame_bytes_for(analog_total);
    }
  }
  // Every count saturated at 65535 (the 16-bit limit) while the file holds more frames: a file of more than 65535
  // frames whose long count is missing or unusable. The file's length gives the count then, less the trailing
  // frames that are all zero bytes within the last block (the writer's padding, not samples).
  if (frame_count == static_cast<std::int64_t>(kMaxCount) && frame_bytes > 0 &&
      data_available / frame_bytes > static_cast<std::uint64_t>(kMaxCount) &&
      !ends_in_last_block(frame_count, frame_bytes)) {
    std::uint64_t n = data_available / frame_bytes;
    const std::uint64_t padding_frames = kBlockBytes / frame_bytes;
    for (std::uint64_t k = 0; k < padding_frames && n > static_cast<std::uint64_t>(kMaxCount); ++k) {
      const unsigned char* f = in.ptr(data_begin + (n - 1) * frame_bytes);
      if (std::any_of(f, f + frame_bytes, [](unsigned char b) { return b != 0; })) break;
      --n;
    }
    table.warnings.push_back(fmt::format("every frame count is 65535 but the file holds {} frames; the file's length "
                                         "is used",
                                         n));
    frame_count = static_cast<std::int64_t>(n);
  }
  // A 16-bit count that wrapped past 65535 (N mod 65536 written for N frames, in POINT:FRAMES and the header alike)
  // with no long count: taken as N only when exactly N = count + k * 65536 frames end in the file's last block, a
  // length that a file of `count` frames followed by other bytes would match only by coincidence.
  if (frame_count < static_cast<std::int64_t>(kMaxCount) && frame_bytes > 0 &&
      !ends_in_last_block(frame_count, frame_bytes)) {
    constexpr std::uint64_t kWrap = 65536;
    const std::uint64_t whole = data_available / frame_bytes;
    const auto count = static_cast<std::uint64_t>(frame_count);
    if (whole >= count + kWrap) {
      const auto unwrapped = static_cast<std::int64_t>(count + (whole - count) / kWrap * kWrap);
      if (ends_in_last_block(unwrapped, frame_bytes)) {
        table.warnings.push_back(fmt::format("frame count {} ({}) looks wrapped past 65535: the file holds {} frames "
                                             "(the count plus a multiple of 65536), which are used",
                                             frame_count, counts[chosen].source, unwrapped));
        frame_count = unwrapped;
      }
    }
  }
  const auto frames = static_cast<std::uint64_t>(frame_count);
  if (frame_bytes == 0 && frames > kMaxFramesWithoutData)
    in.fail(6, fmt::format("{} frames with no point or analog data", frames));
  if (!fits(frame_count, frame_bytes))
    in.fail(data_begin,
            fmt::format("file truncated: {} frames of {} bytes ({} points, {} analog samples, {}) need "
                        "{} bytes from byte {}, the file has {}",
                        frames, frame_bytes, points, analog_total, float_storage ? "float" : "int16",
                        static_cast<double>(frames) * static_cast<double>(frame_bytes), data_begin, data_available));
  const std::uint64_t data_end = data_begin + frames * frame_bytes;
  if (frame_bytes > 0 && data_limit - data_end > std::max<std::uint64_t>(kBlockBytes, frame_bytes))
    table.warnings.push_back(fmt::format("{} bytes follow the {} frames of data{}", data_limit - data_end, frames,
                                         rotation_start_block > 0 ? " before the rotation section" : ""));

  // Units.
  const Parameter* units_param = params.find("POINT", "UNITS");
  const auto unit_strings = params.strings(units_param);
  double unit_m = 1e-3;
  if (units_param == nullptr || unit_strings.empty() || unit_strings.front().empty()) {
    table.units = "mm";
    if (points > 0) table.warnings.push_back("no or empty POINT:UNITS; mm assumed");
  } else {
    bool converted = false;
    std::size_t dropped = 0;
    table.units = as_utf8(before_nul(unit_strings.front(), dropped), converted);
    if (dropped > 0)
      table.warnings.push_back(fmt::format("POINT:UNITS ends at a NUL; {} bytes after it are ignored", dropped));
    const auto m = metres_per_point_unit(table.units);
    if (!m) in.fail(units_param->data_at, fmt::format("unknown POINT:UNITS '{}' (mm, cm or m expected)", table.units));
    unit_m = *m;
  }

  // Labels: POINT:LABELS, continued by LABELS2, LABELS3, ... for more than 255 points.
  std::vector<std::string> labels = params.strings(params.find("POINT", "LABELS"));
  for (int k = 2; labels.size() < static_cast<std::size_t>(points); ++k) {
    const Parameter* more = params.find("POINT", fmt::format("LABELS{}", k));
    if (more == nullptr) break;
    const auto extra = params.strings(more);
    labels.insert(labels.end(), extra.begin(), extra.end());
  }
  const std::size_t labels_in_file = labels.size();
  for (std::size_t i = 0; i < labels.size() && i < static_cast<std::size_t>(points); ++i) {
    bool converted = false;
    std::size_t dropped = 0;
    labels[i] = as_utf8(before_nul(labels[i], dropped), converted);
    if (dropped > 0)
      table.warnings.push_back(
          fmt::format("label of point {} ends at a NUL; {} bytes after it are ignored", i + 1, dropped));
    if (converted)
      table.warnings.push_back(fmt::format("label of point {} is not UTF-8; read as Latin-1: '{}'", i + 1, labels[i]));
  }
  if (!section.chain_break.empty() && labels.size() < static_cast<std::size_t>(points))
    throw InputError(display_name, 0,
                     fmt::format("{}, and the labels before it name {} of {} points", section.chain_break,
                                 labels.size(), points));
  if (labels.size() < static_cast<std::size_t>(points))
    table.warnings.push_back(
        fmt::format("POINT:LABELS names {} of {} points; the others are named POINT<n>", labels.size(), points));
  labels.resize(static_cast<std::size_t>(points));
  // Each label against the earlier ones (as named by then) through a map of first uses: a file may declare up to
  // 65,535 points, and comparing every pair was quadratic (a 6.6 kB fuzz input declaring 38,700 points took 10 s
  // in the fuzzing build).
  FirstUse first_use;
  for (std::size_t i = 0; i < labels.size(); ++i) {
    if (labels[i].empty()) {
      labels[i] = fmt::format("POINT{}", i + 1);
      if (i < labels_in_file) table.warnings.push_back(fmt::format("point {} has an empty label", i + 1));
      (void)first_use.add(labels[i], i);
    } else if (const std::optional<std::size_t> first = first_use.add(labels[i], i)) {
      table.warnings.push_back(fmt::format("points {} and {} are both labelled '{}'", *first + 1, i + 1, labels[i]));
    }
  }

  // Points that are not markers: Vicon stores model outputs (joint angles in degrees, forces, moments, powers,
  // scalars, reactions) as points and lists their labels in POINT:ANGLES, FORCES, MOMENTS, POWERS, SCALARS and
  // REACTIONS. They are not positions in POINT:UNITS, so they are left out of the table (OpenSim's C3D adapter
  // likewise keeps only the markers).
  std::vector<bool> is_marker(labels.size(), true);
  {
    std::map<std::string, std::string> listed_in;  // label -> the parameter that lists it
    for (const char* list : {"ANGLES", "FORCES", "MOMENTS", "POWERS", "SCALARS", "REACTIONS"})
      for (const std::string& s : params.strings(params.find("POINT", list))) {
        std::size_t dropped = 0;
        bool converted = false;
        std::string label = as_utf8(before_nul(s, dropped), converted);
        if (!label.empty()) listed_in.emplace(std::move(label), fmt::format("POINT:{}", list));
      }
    std::vector<std::string> left_out, lists;
    for (std::size_t i = 0; i < labels.size(); ++i) {
      const auto it = listed_in.find(labels[i]);
      if (it == listed_in.end()) continue;
      is_marker[i] = false;
      left_out.push_back(labels[i]);
      if (std::find(lists.begin(), lists.end(), it->second) == lists.end()) lists.push_back(it->second);
    }
    if (!left_out.empty()) {
      std::string list_names;
      for (const std::string& l : lists) list_names += (list_names.empty() ? "" : ", ") + l;
      table.warnings.push_back(fmt::format("{} points are model outputs listed in {} ({}), not marker positions; "
                                           "they are left out",
                                           left_out.size(), list_names, quoted_list(left_out)));
    }
  }
  std::vector<std::string> marker_labels;
  for (std::size_t i = 0; i < labels.size(); ++i)
    if (is_marker[i]) marker_labels.push_back(labels[i]);

  // Labels that name no marker (M001, *12, POINT3) beside distinct names in POINT:DESCRIPTIONS, as some writers
  // store them: the labels stay the names (the guide's POINT:LABELS), and a warning says where names may be.
  if (!marker_labels.empty() && std::all_of(marker_labels.begin(), marker_labels.end(), generic_label)) {
    const std::vector<std::string> all_descriptions = params.strings(params.find("POINT", "DESCRIPTIONS"));
    if (all_descriptions.size() >= labels.size()) {
      std::vector<std::string> descriptions;
      for (std::size_t i = 0; i < labels.size(); ++i)
        if (is_marker[i]) descriptions.push_back(all_descriptions[i]);
      std::map<std::string, int> seen;
      bool names = true;
      for (std::string& d : descriptions) {
        std::size_t dropped = 0;
        bool converted = false;
        d = as_utf8(before_nul(d, dropped), converted);
        names = names && !generic_label(d) && ++seen[d] == 1;
      }
      if (names)
        table.warnings.push_back(fmt::format("every point label is a generic name ({}) while POINT:DESCRIPTIONS "
                                             "holds distinct names ({}); the labels are used",
                                             quoted_list(marker_labels), quoted_list(descriptions)));
    }
  }

  // Point data. Each sample is X, Y, Z and a residual word whose sign marks validity (guide, "3D point data"):
  // negative = invalid. In float storage the residual float holds that 16-bit word, so it is converted to an
  // integer and its low 16 bits are read as signed (65535.0 -> -1); a negative float is invalid too. The camera mask
  // in the high byte is ignored. A coordinate beyond kMaxPlausibleMarkerCoordinateM is a gap, counted in a warning;
  // so is a float sample at Motion Analysis's occlusion value (kOcclusionSentinel), whatever its residual.
  const auto n_points = static_cast<std::size_t>(points);
  const auto n_frames = static_cast<Eigen::Index>(frames);
  std::vector<std::size_t> column(n_points, 0);  // a file point's index in the table (markers only)
  for (std::size_t p = 0, q = 0; p < n_points; ++p)
    if (is_marker[p]) column[p] = q++;
  table.labels = marker_labels;
  table.positions_m.assign(marker_labels.size(), Series3(n_frames, 3));
  table.gap_frames.assign(marker_labels.size(), 0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double int_to_m = scale * unit_m;
  std::uint64_t implausible = 0, sentinels = 0;
  std::string implausible_at, sentinel_at;
  for (std::uint64_t f = 0; f < frames; ++f) {
    const unsigned char* frame = in.ptr(data_begin + f * frame_bytes);
    for (std::size_t p = 0; p < n_points; ++p) {
      if (!is_marker[p]) continue;
      const std::size_t q = column[p];
      const unsigned char* s = frame + p * 4 * word_bytes;
      double xyz[3];
      bool valid = true;
      if (float_storage) {
        float raw[3];
        for (int c = 0; c < 3; ++c) {
          raw[c] = in.f32_unchecked(s + 4 * c);
          xyz[c] = static_cast<double>(raw[c]) * unit_m;
        }
        if (raw[0] == kOcclusionSentinel && raw[1] == kOcclusionSentinel && raw[2] == kOcclusionSentinel) {
          if (sentinels++ == 0)
            sentinel_at = fmt::format("point {} ('{}'), frame {}, byte {}", p + 1, labels[p], f + 1,
                                      data_begin + f * frame_bytes + p * 4 * word_bytes);
          auto row = table.positions_m[q].row(static_cast<Eigen::Index>(f));
          row.setConstant(nan);
          ++table.gap_frames[q];
          continue;
        }
        const double residual = in.f32_unchecked(s + 12);
        if (!std::isfinite(residual) || residual < 0 || std::floor(residual) >= kMaxResidualFloat) {
          valid = false;
        } else {
          const auto word = static_cast<std::uint16_t>(static_cast<std::int64_t>(std::floor(residual)) & 0xFFFF);
          valid = static_cast<std::int16_t>(word) >= 0;
        }
        valid = valid && std::isfinite(xyz[0]) && std::isfinite(xyz[1]) && std::isfinite(xyz[2]);
      } else {
        for (int c = 0; c < 3; ++c)
          xyz[c] = static_cast<double>(static_cast<std::int16_t>(in.u16_unchecked(s + 2 * c))) * int_to_m;
        valid = static_cast<std::int16_t>(in.u16_unchecked(s + 6)) >= 0;
      }
      if (valid && !(std::abs(xyz[0]) <= kMaxPlausibleMarkerCoordinateM &&
                     std::abs(xyz[1]) <= kMaxPlausibleMarkerCoordinateM &&
                     std::abs(xyz[2]) <= kMaxPlausibleMarkerCoordinateM)) {
        valid = false;
        if (implausible++ == 0)
          implausible_at = fmt::format("point {} ('{}'), frame {}, byte {}", p + 1, labels[p], f + 1,
                                       data_begin + f * frame_bytes + p * 4 * word_bytes);
        if (table.implausible_frames.empty()) table.implausible_frames.assign(table.positions_m.size(), 0);
        ++table.implausible_frames[q];
      }
      auto row = table.positions_m[q].row(static_cast<Eigen::Index>(f));
      if (valid) {
        row << xyz[0], xyz[1], xyz[2];
      } else {
        row.setConstant(nan);
        ++table.gap_frames[q];
      }
    }
  }

  if (sentinels > 0)
    table.warnings.push_back(fmt::format("{} samples at ({}, {}, {}), the occluded-marker value of Motion Analysis "
                                         "(Cortex) files, are gaps; the first: {}",
                                         sentinels, kOcclusionSentinel, kOcclusionSentinel, kOcclusionSentinel,
                                         sentinel_at));
  if (implausible > 0) {
    table.warnings.push_back(fmt::format("{} samples with a coordinate beyond {} m (implausible) are gaps; the first: {}",
                                         implausible, kMaxPlausibleMarkerCoordinateM, implausible_at));
    table.first_implausible = implausible_at;
  }
  table.rate_hz = rate_hz;
  table.first_frame = static_cast<long>(first_frame);
  table.time_s.resize(n_frames);
  for (Eigen::Index i = 0; i < n_frames; ++i)
    table.time_s[i] = (static_cast<double>(first_frame - 1) + static_cast<double>(i)) / rate_hz;

  table.info = {
      {"processor", processor_name(in.processor())},
      {"storage", float_storage ? "float" : "int16"},
      {"scale", fmt_number(scale)},
      {"parameter_block", fmt::format("{}", parameter_block)},
      {"parameter_blocks", fmt::format("{}", parameter_blocks)},
      {"data_start_block", fmt::format("{}", data_start_block)},
      {"points", fmt::format("{}", points)},
      {"labels_in_file", fmt::format("{}", labels_in_file)},
      {"frames", fmt::format("{}", frames)},
      {"first_frame", fmt::format("{}", first_frame)},
      {"rate_hz", fmt_number(rate_hz)},
      {"analog_channels", fmt::format("{}", analog_channels)},
      {"analog_samples_per_frame", fmt::format("{}", analog_total)},
      {"analog_rate_hz", fmt_number(analog_channels > 0 ? analog_rate_hz : 0.0)},
      {"max_interpolation_gap", fmt::format("{}", header_max_gap)},
  };
  if (marker_labels.size() < n_points)
    table.info.emplace_back("points_left_out", fmt::format("{}", n_points - marker_labels.size()));
  if (rotation_start_block > 0)
    table.info.emplace_back("rotation_data_start_block", fmt::format("{}", rotation_start_block));
  return table;
}

}  // namespace imualign
