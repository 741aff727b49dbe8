// C3D reader: synthetic files from a small writer (every processor and storage, gaps, layout variants, bad input)
// and the c3d.org / OpenSim sample files of ../shared/real-data.
#include "imualign/formats/c3d.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "imualign/core/error.h"
#include "support/real_data.h"

namespace imualign {
namespace {

using ::testing::HasSubstr;

constexpr int kIntel = 84;
constexpr int kDec = 85;
constexpr int kMips = 86;
constexpr std::size_t kBlock = 512;

/// A float coordinate is stored as a 32-bit float: recovered exactly to float precision (relative 2^-23, and
/// the mm -> m product adds one double rounding, far below it).
constexpr double kFloatRel = 1.2e-7;
/// Eb015pi (int16 x 0.08333 mm) and Eb015pr (float) hold the same trial, and the guide's suite asks readers to
/// agree to 1e-4 mm. Measured: every float coordinate of Eb015pr is exactly float(count x float scale), so it
/// carries the float rounding of a ~3000 mm value (half an ulp, 1.2e-4 mm); the exact int16 reading in double
/// therefore differs by up to 1.017e-4 mm. The 1e-4 mm bound holds once the int16 reading is rounded to float
/// like the file's (it is then exact), and the raw difference is bounded by half a float ulp.
constexpr double kIntFloatAgreementMm = 1e-4;
constexpr double kHalfFloatUlpRel = 0.6e-7;  // 2^-24 = 5.96e-8
/// An int16 coordinate at scale 0.25 mm per count is the nearest count: off by at most half a count.
constexpr double kHalfQuarterMmCountM = 0.5 * 0.25e-3;

// ------------------------------------------------------------------------------------------------------------
// A minimal C3D writer for the tests.

struct Sample {
  double x = 0, y = 0, z = 0;  // in the file's units
  double residual = 0;         // the residual word (int16) or its float copy
};

struct RawParam {
  std::string group;
  std::string name;
  int type = 2;
  std::vector<int> dims;
  std::vector<unsigned char> data;  // already in the file's byte order
};

struct SynthC3d {
  int processor = kIntel;
  double scale = 0.25;  // < 0: float storage
  double rate_hz = 100.0;
  std::string units = "mm";
  long first_frame = 1;
  int parameter_block = 2;
  std::vector<std::string> labels;
  std::vector<std::string> descriptions;  // POINT:DESCRIPTIONS; empty = "marker" for every label
  int labels_split = 0;  // > 0: LABELS holds this many, LABELS2 the rest
  long used = -1;        // POINT:USED; -1 = number of samples per frame
  std::vector<std::vector<Sample>> frames;
  int analog_channels = 0;
  int analog_per_channel = 0;
  double analog_value = 1234.0;
  bool params_before_groups = false;
  bool locked = false;
  bool write_units = true;
  std::optional<long> data_start_param;  // POINT:DATA_START when it differs from the real start
  std::optional<long> header_data_start;
  std::optional<std::pair<std::int64_t, std::int64_t>> trial_fields;
  std::optional<long> header_last_frame;
  int blocks_between_params_and_data = 0;
  std::vector<RawParam> extra;
  bool write_frames = true;
  std::optional<float> point_frames_float;  // POINT:FRAMES written as a float
  std::optional<float> point_rate_param;    // POINT:RATE when it differs from rate_hz (the header's)
  std::optional<float> point_scale_param;   // POINT:SCALE when it differs from scale (the header's)
  std::optional<std::pair<long, long>> header_analog;  // header words 3 and 10 when they differ from the data
  /// An empty group record whose offset word is -1 (c3d.org sample 18): 1 = after the last parameter, 2 = first.
  int bad_offset_group = 0;
  /// Blocks of a ROTATION data section after the frames (0: no ROTATION group); ROTATION:DATA_START points there.
  int rotation_blocks = 0;
};

struct Built {
  std::string bytes;
  std::size_t parameter_begin = 0;
  std::size_t first_offset_at = 0;  // offset word of the first record
  std::size_t data_begin = 0;
};

class Encoder {
 public:
  explicit Encoder(int processor) : processor_(processor) {}
  void u16(std::vector<unsigned char>& out, std::uint16_t v) const {
    if (processor_ == kMips) {
      out.push_back(static_cast<unsigned char>(v >> 8));
      out.push_back(static_cast<unsigned char>(v & 0xFF));
    } else {
      out.push_back(static_cast<unsigned char>(v & 0xFF));
      out.push_back(static_cast<unsigned char>(v >> 8));
    }
  }
  void i16(std::vector<unsigned char>& out, long v) const { u16(out, static_cast<std::uint16_t>(v & 0xFFFF)); }
  void f32(std::vector<unsigned char>& out, float v) const {
    if (processor_ == kDec) {
      // VAX F: IEEE bits of 4v with the two 16-bit halves swapped, each little-endian; zero is all zero bits.
      const std::uint32_t bits = v == 0.0f ? 0u : std::bit_cast<std::uint32_t>(v * 4.0f);
      const std::uint16_t hi = static_cast<std::uint16_t>(bits >> 16), lo = static_cast<std::uint16_t>(bits);
      out.insert(out.end(), {static_cast<unsigned char>(hi & 0xFF), static_cast<unsigned char>(hi >> 8),
                             static_cast<unsigned char>(lo & 0xFF), static_cast<unsigned char>(lo >> 8)});
      return;
    }
    const std::uint32_t bits = std::bit_cast<std::uint32_t>(v);
    if (processor_ == kMips) {
      for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<unsigned char>(bits >> s));
    } else {
      for (int s = 0; s <= 24; s += 8) out.push_back(static_cast<unsigned char>(bits >> s));
    }
  }

 private:
  int processor_;
};

RawParam int_param(const Encoder& e, std::string group, std::string name, std::vector<long> values, bool scalar) {
  RawParam p{std::move(group), std::move(name), 2, {}, {}};
  if (!scalar) p.dims = {static_cast<int>(values.size())};
  for (long v : values) e.i16(p.data, v);
  return p;
}
RawParam float_param(const Encoder& e, std::string group, std::string name, float value) {
  RawParam p{std::move(group), std::move(name), 4, {}, {}};
  e.f32(p.data, value);
  return p;
}
RawParam string_param(std::string group, std::string name, const std::vector<std::string>& values, int length) {
  RawParam p{std::move(group), std::move(name), -1, {length, static_cast<int>(values.size())}, {}};
  for (const auto& v : values) {
    std::string padded = v;
    padded.resize(static_cast<std::size_t>(length), ' ');
    p.data.insert(p.data.end(), padded.begin(), padded.end());
  }
  return p;
}

Built build(const SynthC3d& c) {
  const Encoder e(c.processor);
  const bool float_storage = c.scale < 0;
  const long n_points = c.frames.empty() ? static_cast<long>(c.labels.size()) : static_cast<long>(c.frames[0].size());
  const long used = c.used >= 0 ? c.used : n_points;
  const long n_frames = static_cast<long>(c.frames.size());
  const long last_frame = c.first_frame + n_frames - 1;

  // Parameters; DATA_START is patched once the section size is known.
  std::vector<RawParam> params;
  params.push_back(int_param(e, "POINT", "USED", {used}, true));
  params.push_back(float_param(e, "POINT", "SCALE", c.point_scale_param.value_or(static_cast<float>(c.scale))));
  params.push_back(float_param(e, "POINT", "RATE", c.point_rate_param.value_or(static_cast<float>(c.rate_hz))));
  params.push_back(int_param(e, "POINT", "DATA_START", {0}, true));
  if (c.write_frames && c.point_frames_float)
    params.push_back(float_param(e, "POINT", "FRAMES", *c.point_frames_float));
  else if (c.write_frames)
    params.push_back(int_param(e, "POINT", "FRAMES", {n_frames}, true));
  if (c.write_units) params.push_back(string_param("POINT", "UNITS", {c.units}, static_cast<int>(c.units.size())));
  int label_length = 8;  // or the longest label's
  for (const auto& l : c.labels) label_length = std::max(label_length, static_cast<int>(l.size()));
  if (c.labels_split > 0) {
    const auto split = c.labels.begin() + c.labels_split;
    params.push_back(string_param("POINT", "LABELS", {c.labels.begin(), split}, label_length));
    params.push_back(string_param("POINT", "LABELS2", {split, c.labels.end()}, label_length));
  } else if (!c.labels.empty()) {
    params.push_back(string_param("POINT", "LABELS", c.labels, label_length));
  }
  if (c.descriptions.empty())
    params.push_back(string_param("POINT", "DESCRIPTIONS", std::vector<std::string>(c.labels.size(), "marker"), 6));
  else
    params.push_back(string_param("POINT", "DESCRIPTIONS", c.descriptions, 16));
  params.push_back(int_param(e, "ANALOG", "USED", {c.analog_channels}, true));
  params.push_back(float_param(e, "ANALOG", "RATE", static_cast<float>(c.rate_hz * c.analog_per_channel)));
  if (c.trial_fields) {
    const auto [s, t] = *c.trial_fields;
    params.push_back(int_param(e, "TRIAL", "ACTUAL_START_FIELD", {s & 0xFFFF, s >> 16}, false));
    params.push_back(int_param(e, "TRIAL", "ACTUAL_END_FIELD", {t & 0xFFFF, t >> 16}, false));
  }
  if (c.rotation_blocks > 0) {
    params.push_back(int_param(e, "ROTATION", "DATA_START", {0}, true));
    params.push_back(int_param(e, "ROTATION", "USED", {1}, true));
  }
  for (const auto& p : c.extra) params.push_back(p);

  const std::vector<std::string> groups = {"POINT", "ANALOG", "TRIAL", "EXTRA", "ROTATION"};
  const auto group_id = [&](const std::string& g) {
    for (std::size_t i = 0; i < groups.size(); ++i)
      if (groups[i] == g) return static_cast<int>(i) + 1;
    return 99;
  };
  std::vector<unsigned char> section = {1, 0x50, 0, static_cast<unsigned char>(c.processor)};
  std::size_t first_offset_at = 0, data_start_at = 0, rotation_start_at = 0;
  const auto put_record = [&](const std::string& name, int id, const std::vector<unsigned char>& body) {
    const int len = static_cast<int>(name.size());
    section.push_back(static_cast<unsigned char>(c.locked ? -len : len));
    section.push_back(static_cast<unsigned char>(static_cast<signed char>(id)));
    section.insert(section.end(), name.begin(), name.end());
    if (first_offset_at == 0) first_offset_at = section.size();
    e.i16(section, static_cast<long>(body.size()) + 2);
    section.insert(section.end(), body.begin(), body.end());
  };
  const auto put_group = [&](const std::string& g) {
    const std::string desc = "group " + g;
    std::vector<unsigned char> body = {static_cast<unsigned char>(desc.size())};
    body.insert(body.end(), desc.begin(), desc.end());
    put_record(g, -group_id(g), body);
  };
  const auto put_param = [&](const RawParam& p) {
    std::vector<unsigned char> body = {static_cast<unsigned char>(static_cast<signed char>(p.type)),
                                       static_cast<unsigned char>(p.dims.size())};
    for (int d : p.dims) body.push_back(static_cast<unsigned char>(d));
    const std::size_t data_in_body = body.size();
    body.insert(body.end(), p.data.begin(), p.data.end());
    body.push_back(0);  // empty description
    const std::size_t record_begin = section.size();
    put_record(p.name, group_id(p.group), body);
    if (p.group == "POINT" && p.name == "DATA_START")
      data_start_at = record_begin + 2 + p.name.size() + 2 + data_in_body;
    if (p.group == "ROTATION" && p.name == "DATA_START")
      rotation_start_at = record_begin + 2 + p.name.size() + 2 + data_in_body;
  };
  const auto put_bad_offset_group = [&] {
    const std::string name = "TERMINATE";  // 9 characters, no description: the record is cut off by its offset
    section.push_back(static_cast<unsigned char>(name.size()));
    section.push_back(static_cast<unsigned char>(static_cast<signed char>(-9)));
    section.insert(section.end(), name.begin(), name.end());
    if (first_offset_at == 0) first_offset_at = section.size();
    e.i16(section, -1);
  };
  if (c.bad_offset_group == 2) put_bad_offset_group();
  if (!c.params_before_groups)
    for (const auto& g : groups) put_group(g);
  for (const auto& p : params) put_param(p);
  if (c.params_before_groups)
    for (const auto& g : groups) put_group(g);
  if (c.bad_offset_group == 1) put_bad_offset_group();
  section.push_back(0);  // name length 0 ends the chain
  const std::size_t blocks = (section.size() + kBlock - 1) / kBlock;
  section.resize(blocks * kBlock, 0);
  section[2] = static_cast<unsigned char>(blocks);

  const long data_block = c.parameter_block + static_cast<long>(blocks) + c.blocks_between_params_and_data;
  {
    std::vector<unsigned char> v;
    e.i16(v, c.data_start_param.value_or(data_block));
    section[data_start_at] = v[0];
    section[data_start_at + 1] = v[1];
  }
  const long point_bytes = float_storage ? 16 : 8;
  const long word_bytes = float_storage ? 4 : 2;
  const long data_bytes =
      n_frames * (n_points * point_bytes + c.analog_channels * c.analog_per_channel * word_bytes);
  const long rotation_block = data_block + (data_bytes + static_cast<long>(kBlock) - 1) / static_cast<long>(kBlock);
  if (c.rotation_blocks > 0) {
    std::vector<unsigned char> v;
    e.i16(v, rotation_block);
    section[rotation_start_at] = v[0];
    section[rotation_start_at + 1] = v[1];
  }

  std::vector<unsigned char> header;
  header.push_back(static_cast<unsigned char>(c.parameter_block));
  header.push_back(0x50);
  e.i16(header, used);
  e.i16(header, c.header_analog ? c.header_analog->first : c.analog_channels * c.analog_per_channel);
  e.i16(header, c.first_frame);
  e.i16(header, c.header_last_frame.value_or(last_frame));
  e.i16(header, 10);
  e.f32(header, static_cast<float>(c.scale));
  e.i16(header, c.header_data_start.value_or(data_block));
  e.i16(header, c.header_analog ? c.header_analog->second : c.analog_per_channel);
  e.f32(header, static_cast<float>(c.rate_hz));
  header.resize(kBlock, 0);

  std::vector<unsigned char> data;
  for (const auto& frame : c.frames) {
    for (const auto& s : frame) {
      if (float_storage) {
        for (double v : {s.x, s.y, s.z, s.residual}) e.f32(data, static_cast<float>(v));
      } else {
        for (double v : {s.x, s.y, s.z}) e.i16(data, std::lround(v / c.scale));
        e.i16(data, std::lround(s.residual));
      }
    }
    for (int a = 0; a < c.analog_channels * c.analog_per_channel; ++a) {
      if (float_storage)
        e.f32(data, static_cast<float>(c.analog_value));
      else
        e.i16(data, std::lround(c.analog_value));
    }
  }

  Built out;
  std::vector<unsigned char> file = header;
  file.resize((static_cast<std::size_t>(c.parameter_block) - 1) * kBlock, 0);
  out.parameter_begin = file.size();
  out.first_offset_at = out.parameter_begin + first_offset_at;
  file.insert(file.end(), section.begin(), section.end());
  file.resize(file.size() + static_cast<std::size_t>(c.blocks_between_params_and_data) * kBlock, 0);
  out.data_begin = file.size();
  file.insert(file.end(), data.begin(), data.end());
  file.resize((file.size() + kBlock - 1) / kBlock * kBlock, 0);
  // Rotation samples are not zero, so that a reader taking them for frames reads non-zero coordinates.
  if (c.rotation_blocks > 0) {
    EXPECT_EQ(file.size(), (static_cast<std::size_t>(rotation_block) - 1) * kBlock);
    file.resize(file.size() + static_cast<std::size_t>(c.rotation_blocks) * kBlock, 0x41);
  }
  out.bytes.assign(file.begin(), file.end());
  return out;
}

/// A few markers on smooth paths, in mm, inside the int16 range for scale 0.25 (|v| < 8191 mm).
SynthC3d moving_markers(int processor, double scale, int n_points = 3, int n_frames = 5) {
  SynthC3d c;
  c.processor = processor;
  c.scale = scale;
  for (int p = 0; p < n_points; ++p) c.labels.push_back("M" + std::to_string(p + 1));
  for (int f = 0; f < n_frames; ++f) {
    std::vector<Sample> frame;
    for (int p = 0; p < n_points; ++p)
      frame.push_back({100.3 + 50.0 * p + 1.7 * f, -250.9 + 3.1 * f * p, 900.45 - 2.2 * f, 1.0});
    c.frames.push_back(frame);
  }
  return c;
}

const std::string kName = "synthetic.c3d";

MarkerTable parse(const SynthC3d& c) {
  return parse_c3d(build(c).bytes, kName);
}

std::string info(const MarkerTable& t, const std::string& key) {
  for (const auto& [k, v] : t.info)
    if (k == key) return v;
  return "<absent>";
}

/// The error of parsing `bytes`, which must be an InputError naming the file and a byte offset.
std::string input_error(const std::string& bytes) {
  try {
    parse_c3d(bytes, kName);
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), kName);
    EXPECT_THAT(e.message(), HasSubstr("byte "));
    return e.message();
  }
  ADD_FAILURE() << "no InputError";
  return {};
}

// ------------------------------------------------------------------------------------------------------------
// Round trips: every processor x storage.

struct Variant {
  int processor;
  double scale;
  const char* processor_name;
  const char* storage;
};

class C3dRoundTrip : public ::testing::TestWithParam<Variant> {};

TEST_P(C3dRoundTrip, RecoversCoordinatesLabelsAndTimeBase) {
  const Variant v = GetParam();
  const SynthC3d c = moving_markers(v.processor, v.scale);
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.source, kName);
  EXPECT_EQ(t.format, "c3d");
  EXPECT_EQ(info(t, "processor"), v.processor_name);
  EXPECT_EQ(info(t, "storage"), v.storage);
  ASSERT_EQ(t.labels, c.labels);
  ASSERT_EQ(t.frames(), static_cast<long>(c.frames.size()));
  EXPECT_DOUBLE_EQ(t.rate_hz, 100.0);
  EXPECT_EQ(t.units, "mm");
  EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
  // An int16 coordinate is the nearest count of |scale| mm: off by at most half a count.
  const double int_tol_m = 0.5 * std::abs(v.scale) * 1e-3;
  for (std::size_t p = 0; p < c.labels.size(); ++p) {
    EXPECT_EQ(t.gap_frames[p], 0);
    for (std::size_t f = 0; f < c.frames.size(); ++f) {
      const Sample& s = c.frames[f][p];
      const double expected[3] = {s.x * 1e-3, s.y * 1e-3, s.z * 1e-3};
      for (int k = 0; k < 3; ++k) {
        const double tol = v.scale < 0 ? kFloatRel * std::abs(expected[k]) : int_tol_m;
        EXPECT_NEAR(t.positions_m[p](static_cast<Eigen::Index>(f), k), expected[k], tol)
            << "point " << p << " frame " << f << " axis " << k;
      }
    }
  }
  EXPECT_DOUBLE_EQ(t.time_s[0], 0.0);
  EXPECT_DOUBLE_EQ(t.time_s[4], 0.04);
}

INSTANTIATE_TEST_SUITE_P(AllProcessors, C3dRoundTrip,
                         ::testing::Values(Variant{kIntel, 0.25, "Intel", "int16"},
                                           Variant{kIntel, -0.25, "Intel", "float"},
                                           Variant{kDec, 0.25, "DEC", "int16"}, Variant{kDec, -0.25, "DEC", "float"},
                                           Variant{kMips, 0.25, "SGI/MIPS", "int16"},
                                           Variant{kMips, -0.25, "SGI/MIPS", "float"}),
                         [](const auto& param_info) {
                           return std::string(param_info.param.processor == kIntel ? "Intel"
                                              : param_info.param.processor == kDec ? "Dec"
                                                                                   : "Mips") +
                                  (param_info.param.scale < 0 ? "Float" : "Int");
                         });

// ------------------------------------------------------------------------------------------------------------
// Gaps.

TEST(C3d, NegativeIntResidualIsAGapNeverAZero) {
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.frames[1][0].residual = -1;
  c.frames[2][0] = {0, 0, 0, -1};  // the writer's usual form of an invalid sample
  c.frames[3][2].residual = -32768;
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.gap_frames[0], 2);
  EXPECT_EQ(t.gap_frames[1], 0);
  EXPECT_EQ(t.gap_frames[2], 1);
  for (int k = 0; k < 3; ++k) {
    EXPECT_TRUE(std::isnan(t.positions_m[0](1, k)));
    EXPECT_TRUE(std::isnan(t.positions_m[0](2, k)));
    EXPECT_TRUE(std::isnan(t.positions_m[2](3, k)));
  }
  EXPECT_FALSE(std::isnan(t.positions_m[0](0, 0)));
}

TEST(C3d, ValidIntResidualWithCameraMaskIsNotAGap) {
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.frames[1][0].residual = 0x7F03;  // camera mask in the high byte, residual 3 counts
  c.frames[2][0] = {0, 0, 0, 0};     // a valid sample at the origin
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.gap_frames[0], 0);
  EXPECT_EQ(t.positions_m[0](2, 0), 0.0);
}

TEST(C3d, FloatResidualIsTheSixteenBitWord) {
  for (int processor : {kIntel, kDec, kMips}) {
    SynthC3d c = moving_markers(processor, -0.1);
    c.frames[0][0].residual = 65535.0;  // 0xFFFF = -1: invalid
    c.frames[1][0].residual = -1.0;
    c.frames[2][0].residual = 32768.0;       // 0x8000: invalid
    c.frames[3][0].residual = 1024.0 + 3.0;  // camera mask + residual: valid
    c.frames[4][0].residual = 0.75;          // a real residual in mm, as some writers store it: valid
    c.frames[0][1].residual = 65536.0 + 5;   // low 16 bits = 5: valid
    const MarkerTable t = parse(c);
    EXPECT_EQ(t.gap_frames[0], 3) << processor;
    EXPECT_EQ(t.gap_frames[1], 0) << processor;
    EXPECT_TRUE(std::isnan(t.positions_m[0](0, 1)));
    EXPECT_TRUE(std::isnan(t.positions_m[0](1, 2)));
    EXPECT_TRUE(std::isnan(t.positions_m[0](2, 0)));
    EXPECT_FALSE(std::isnan(t.positions_m[0](3, 0)));
    EXPECT_FALSE(std::isnan(t.positions_m[0](4, 0)));
  }
}

TEST(C3d, NonFiniteFloatCoordinateIsAGap) {
  SynthC3d c = moving_markers(kIntel, -0.1);
  c.frames[1][1].y = std::numeric_limits<double>::quiet_NaN();
  c.frames[2][1].z = std::numeric_limits<double>::infinity();
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.gap_frames[1], 2);
  EXPECT_TRUE(std::isnan(t.positions_m[1](1, 0)));
  EXPECT_TRUE(std::isnan(t.positions_m[1](2, 0)));
}

TEST(C3d, DecReservedOperandIsAGapAndDecZeroIsZero) {
  SynthC3d c = moving_markers(kDec, -0.1);
  c.frames[0][0] = {0, 0, 0, 0};
  Built b = build(c);
  // Frame 1, point 0, X: sign 1 and exponent 0 is the VAX reserved operand.
  const std::size_t x_at = b.data_begin + 1 * (3 * 16);
  b.bytes[x_at] = 0x00;
  b.bytes[x_at + 1] = static_cast<char>(0x80);
  b.bytes[x_at + 2] = 0x12;
  b.bytes[x_at + 3] = 0x34;
  const MarkerTable t = parse_c3d(b.bytes, kName);
  EXPECT_EQ(t.positions_m[0](0, 0), 0.0);
  EXPECT_TRUE(std::isnan(t.positions_m[0](1, 0)));
  EXPECT_EQ(t.gap_frames[0], 1);
}

// ------------------------------------------------------------------------------------------------------------
// Layout variants.

TEST(C3d, ParameterSectionAtBlockFourAndDataAfterAGap) {
  SynthC3d c = moving_markers(kMips, 0.25);
  c.parameter_block = 4;
  c.blocks_between_params_and_data = 2;
  const MarkerTable t = parse(c);
  EXPECT_EQ(info(t, "parameter_block"), "4");
  EXPECT_EQ(info(t, "data_start_block"), "7");  // 4 + one parameter block + 2 empty blocks
  EXPECT_NEAR(t.positions_m[2](4, 2), (900.45 - 8.8) * 1e-3, 0.5 * 0.25e-3);
}

TEST(C3d, ParametersBeforeTheirGroupsAndLockedNames) {
  SynthC3d c = moving_markers(kIntel, -1.0);
  c.params_before_groups = true;
  c.locked = true;
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.labels, c.labels);
  EXPECT_EQ(info(t, "storage"), "float");
  EXPECT_TRUE(t.warnings.empty());
}

TEST(C3d, LabelsContinueInLabels2) {
  SynthC3d c = moving_markers(kIntel, 0.25, 5);
  c.labels_split = 2;
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.labels, c.labels);
}

TEST(C3d, UsedGovernsNotTheLabelCount) {
  SynthC3d c = moving_markers(kIntel, 0.25, 2);
  c.labels.push_back("EXTRA1");
  c.labels.push_back("EXTRA2");
  const MarkerTable t = parse(c);
  EXPECT_THAT(t.labels, ::testing::ElementsAre("M1", "M2"));
  EXPECT_EQ(info(t, "labels_in_file"), "4");
}

TEST(C3d, MissingLabelsAreNamedByPointNumberWithAWarning) {
  SynthC3d c = moving_markers(kIntel, 0.25, 3);
  c.labels.resize(1);
  const MarkerTable t = parse(c);
  EXPECT_THAT(t.labels, ::testing::ElementsAre("M1", "POINT2", "POINT3"));
  ASSERT_FALSE(t.warnings.empty());
  EXPECT_THAT(t.warnings.front(), HasSubstr("POINT:LABELS names 1 of 3"));
}

TEST(C3d, AnalogSamplesBetweenFramesAreSkipped) {
  for (double scale : {0.25, -0.25}) {
    SynthC3d c = moving_markers(kIntel, scale);
    c.analog_channels = 3;
    c.analog_per_channel = 4;
    c.analog_value = -1;  // would read as invalid residuals if the frame size were wrong
    const MarkerTable t = parse(c);
    EXPECT_EQ(info(t, "analog_channels"), "3");
    EXPECT_EQ(info(t, "analog_samples_per_frame"), "12");
    EXPECT_EQ(info(t, "analog_rate_hz"), "400");
    EXPECT_EQ(t.gap_frames[0], 0);
    // Frame 1 starts after the 12 analog samples of frame 0.
    EXPECT_NEAR(t.positions_m[0](1, 0), (100.3 + 1.7) * 1e-3, 0.5 * 0.25e-3);
    EXPECT_NEAR(t.positions_m[2](1, 1), (-250.9 + 3.1 * 2) * 1e-3, 0.5 * 0.25e-3);
  }
}

TEST(C3d, HeaderWord3WinsWhenOnlyItMatchesTheFileLength) {
  SynthC3d c = moving_markers(kIntel, 0.25, 2, 40);
  c.analog_channels = 2;
  c.analog_per_channel = 4;  // 8 analog words: 32-byte frames, 1280 bytes in 3 blocks
  const Encoder e(kIntel);
  Built b = build(c);
  // ANALOG:RATE then says 1 sample per frame: 20-byte frames fit but leave more than a block unused.
  // ANALOG:RATE is the only parameter holding the float 400 (Hz); make it 100 Hz.
  std::vector<unsigned char> old_rate;
  e.f32(old_rate, 400.0f);
  const auto found =
      std::search(b.bytes.begin() + static_cast<std::ptrdiff_t>(b.parameter_begin), b.bytes.end(), old_rate.begin(),
                  old_rate.end(), [](char x, unsigned char y) { return static_cast<unsigned char>(x) == y; });
  ASSERT_NE(found, b.bytes.end());
  const auto at = static_cast<std::size_t>(found - b.bytes.begin());
  std::vector<unsigned char> v;
  e.f32(v, 100.0f);
  for (std::size_t k = 0; k < 4; ++k) b.bytes[at + k] = static_cast<char>(v[k]);
  const MarkerTable t = parse_c3d(b.bytes, kName);
  EXPECT_EQ(info(t, "analog_samples_per_frame"), "8");
  EXPECT_EQ(t.gap_frames[0], 0);
  EXPECT_NEAR(t.positions_m[1](39, 0), (150.3 + 1.7 * 39) * 1e-3, 0.5 * 0.25e-3);
  EXPECT_THAT(t.warnings.back(), HasSubstr("header word 3 is used"));
}

TEST(C3d, DuplicateLabelsAreWarned) {
  SynthC3d c = moving_markers(kIntel, 0.25, 3);
  c.labels[2] = "M1";
  const MarkerTable t = parse(c);
  ASSERT_EQ(t.warnings.size(), 1u);
  EXPECT_THAT(t.warnings[0], HasSubstr("points 1 and 3 are both labelled 'M1'"));
}

// Each duplicate names the label's first use, a name given to an empty label included; a file with thousands of
// points is checked through a map, not pair by pair.
TEST(C3d, DuplicateLabelsNameTheFirstUse) {
  SynthC3d c = moving_markers(kIntel, 0.25, 5);
  c.labels = {"A", "", "A", "POINT2", "A"};
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.labels, (std::vector<std::string>{"A", "POINT2", "A", "POINT2", "A"}));
  ASSERT_EQ(t.warnings.size(), 4u);
  EXPECT_THAT(t.warnings[0], HasSubstr("point 2 has an empty label"));
  EXPECT_THAT(t.warnings[1], HasSubstr("points 1 and 3 are both labelled 'A'"));
  EXPECT_THAT(t.warnings[2], HasSubstr("points 2 and 4 are both labelled 'POINT2'"));
  EXPECT_THAT(t.warnings[3], HasSubstr("points 1 and 5 are both labelled 'A'"));
}

TEST(C3d, FirstFrameSetsTheTimeBase) {
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.first_frame = 290;
  c.rate_hz = 240;
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.first_frame, 290);
  EXPECT_DOUBLE_EQ(t.time_s[0], 289.0 / 240.0);
  EXPECT_DOUBLE_EQ(t.time_s[4], 293.0 / 240.0);
  EXPECT_EQ(info(t, "first_frame"), "290");
}

TEST(C3d, TrialFieldsCarryFrameCountsBeyond65535) {
  SynthC3d c = moving_markers(kIntel, -1.0, 1, 70000);
  c.first_frame = 1;
  c.header_last_frame = 70000 & 0xFFFF;
  c.trial_fields = std::pair<std::int64_t, std::int64_t>{1, 70000};
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 70000);
  const double last_x_m = (100.3 + 1.7 * 69999) * 1e-3;
  EXPECT_NEAR(t.positions_m[0](69999, 0), last_x_m, kFloatRel * last_x_m);
  EXPECT_DOUBLE_EQ(t.time_s[69999], 69999 / 100.0);
}

TEST(C3d, FloatLongFramesCarryCountsBeyond65535WithoutTrial) {
  SynthC3d c = moving_markers(kIntel, -1.0, 1, 70000);
  c.header_last_frame = 65535;  // the guide's compatibility form for longer trials
  const Encoder e(kIntel);
  c.extra.push_back(float_param(e, "POINT", "LONG_FRAMES", 70000.0f));
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 70000);
  ASSERT_FALSE(t.warnings.empty());
  EXPECT_THAT(t.warnings.back(), HasSubstr("POINT:LONG_FRAMES is used"));
}

TEST(C3d, PointFramesWinsWhenTheHeaderCountDoesNotFitTheData) {
  SynthC3d c = moving_markers(kIntel, 0.25, 40);  // 320-byte frames: 9 do not fit the 4 data blocks
  c.header_last_frame = 9;                        // 9 frames claimed, 5 stored (POINT:FRAMES = 5)
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 5);
  ASSERT_EQ(t.warnings.size(), 1u);
  EXPECT_THAT(t.warnings[0], HasSubstr("POINT:FRAMES is 5 frames but header words 4-5 gives 9; POINT:FRAMES is used"));
}

TEST(C3d, PointFramesWinsWhenOnlyItEndsInTheLastBlock) {
  SynthC3d c = moving_markers(kIntel, 0.25, 10, 20);  // 80-byte frames, 1600 bytes in 4 blocks
  c.header_last_frame = 12;                           // 960 bytes: fits, but leaves more than a block unused
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 20);
}

TEST(C3d, UnitsConvertToMetres) {
  const std::vector<std::pair<std::string, double>> units = {{"mm", 1e-3}, {"m", 1.0}, {"cm", 1e-2}, {" MM ", 1e-3}};
  for (const auto& [unit, to_m] : units) {
    SynthC3d c = moving_markers(kIntel, -0.001);
    c.units = unit;
    const MarkerTable t = parse(c);
    EXPECT_NEAR(t.positions_m[0](0, 0), 100.3 * to_m, kFloatRel * 100.3 * to_m) << unit;
    EXPECT_EQ(t.units, unit == " MM " ? "MM" : unit);
  }
}

TEST(C3d, MissingOrBlankUnitsAreMillimetresWithAWarning) {
  for (bool write : {false, true}) {
    SynthC3d c = moving_markers(kIntel, -1.0);
    c.write_units = write;
    c.units = "  ";
    const MarkerTable t = parse(c);
    EXPECT_EQ(t.units, "mm");
    EXPECT_NEAR(t.positions_m[0](0, 0), 100.3e-3, kFloatRel * 100.3e-3);
    ASSERT_EQ(t.warnings.size(), 1u);
    EXPECT_THAT(t.warnings[0], HasSubstr("mm assumed"));
  }
}

TEST(C3d, DataStartParameterWinsOverHeaderWord9WithAWarning) {
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.blocks_between_params_and_data = 1;
  c.header_data_start = 3;  // the block right after the parameter section: wrong copy
  const MarkerTable t = parse(c);
  EXPECT_EQ(info(t, "data_start_block"), "4");
  ASSERT_EQ(t.warnings.size(), 1u);
  EXPECT_THAT(t.warnings[0], HasSubstr("POINT:DATA_START is block 4 but header word 9 says 3"));
  EXPECT_NEAR(t.positions_m[0](0, 0), 100.3e-3, 0.5 * 0.25e-3);
}

TEST(C3d, EmptyTrialHasNoFrames) {
  SynthC3d c = moving_markers(kIntel, 0.25, 2, 0);
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 0);
  EXPECT_EQ(t.labels.size(), 2u);
}

// ------------------------------------------------------------------------------------------------------------
// Frame count (guide, "Reading the frame count"): POINT:FRAMES is the count unless it is 65535; only then do
// POINT:LONG_FRAMES and the TRIAL fields give a longer one. Header words 4-5 are the raw range, not the count.

TEST(C3d, PointFramesWinsOverALongerHeaderRangeOfPaddingBytes) {
  // 16-byte frames: 10 stored frames and the zero padding of the block hold 32; the header claims 12. The two
  // extra "frames" are padding (zeros with residual 0), never valid samples at the origin.
  SynthC3d c = moving_markers(kIntel, -1.0, 1, 10);
  c.header_last_frame = 12;
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 10);
  EXPECT_EQ(t.gap_frames[0], 0);
}

TEST(C3d, PointFramesWinsOverALongerHeaderRangeOfAnAppendedZeroBlock) {
  // 10 frames of 16 bytes, then a whole block of zeros appended: the header's 50 frames end in that block, but
  // its 40 extra "frames" are zero bytes, never valid samples at the origin.
  SynthC3d c = moving_markers(kIntel, -1.0, 1, 10);
  c.header_last_frame = 50;
  std::string bytes = build(c).bytes;
  bytes.append(kBlock, '\0');
  const MarkerTable t = parse_c3d(bytes, kName);
  EXPECT_EQ(t.frames(), 10);
  EXPECT_EQ(t.gap_frames[0], 0);
  EXPECT_THAT(t.warnings, ::testing::Contains(HasSubstr("POINT:FRAMES is used")));
  // Non-zero bytes there are frames: the header's count, which ends in the last block, is used.
  const std::size_t tenth_frame = build(c).data_begin + 10 * 16;
  for (std::size_t i = tenth_frame; i < tenth_frame + 40 * 16; ++i) bytes[i] = bytes[i - 10 * 16];
  EXPECT_EQ(parse_c3d(bytes, kName).frames(), 50);
}

TEST(C3d, TrialFieldsAreIgnoredWhenPointFramesIsNot65535) {
  // TRIAL gives frames 1..65535 (as a file with a corrupt ACTUAL_END_FIELD does), POINT:FRAMES and the header
  // the 10 stored frames.
  SynthC3d c = moving_markers(kIntel, -1.0, 2, 10);
  c.trial_fields = std::pair<std::int64_t, std::int64_t>{1, 65535};
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 10);
  EXPECT_EQ(t.first_frame, 1);
}

TEST(C3d, TrialFieldsGiveTheFirstFrameWhenTheyAgreeWithPointFrames) {
  SynthC3d c = moving_markers(kIntel, -1.0, 1, 10);
  c.trial_fields = std::pair<std::int64_t, std::int64_t>{70001, 70010};
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 10);
  EXPECT_EQ(t.first_frame, 70001);
}

TEST(C3d, LongFramesWithAHeaderRangeThatWrappedPast65535) {
  // Frames 100..70099: a writer that keeps the low 16 bits of the last frame number writes 4563 < 100.
  SynthC3d c = moving_markers(kIntel, -1.0, 1, 70000);
  c.first_frame = 100;
  c.header_last_frame = (100 + 70000 - 1) & 0xFFFF;
  const Encoder e(kIntel);
  c.extra.push_back(float_param(e, "POINT", "LONG_FRAMES", 70000.0f));
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 70000);
  EXPECT_EQ(t.first_frame, 100);
}

TEST(C3d, FloatPointFramesBeyond65535) {
  SynthC3d c = moving_markers(kIntel, -1.0, 1, 70000);
  c.header_last_frame = 65535;
  c.point_frames_float = 70000.0f;
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 70000);
}

TEST(C3d, CountsSaturatedAt65535GiveWayToTheFileLength) {
  // 70000 frames; POINT:FRAMES, the TRIAL range and the header all say 65535 (a TRIAL end of [-1, 0]). 48-byte
  // frames leave 256 bytes of zero padding in the last block: 5 more whole "frames" that are not samples.
  SynthC3d c = moving_markers(kIntel, -1.0, 3, 70000);
  c.header_last_frame = 65535;
  c.point_frames_float = 65535.0f;
  c.trial_fields = std::pair<std::int64_t, std::int64_t>{1, 65535};
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 70000);
  EXPECT_EQ(t.gap_frames[1], 0);
  const double last_x_m = (150.3 + 1.7 * 69999) * 1e-3;
  EXPECT_NEAR(t.positions_m[1](69999, 0), last_x_m, kFloatRel * last_x_m);
}

TEST(C3d, SixteenBitCountsThatWrappedPast65535GiveWayToTheFileLength) {
  // 70000 frames written as 70000 mod 65536 = 4464 in POINT:FRAMES and header word 5, no long count.
  SynthC3d c = moving_markers(kIntel, -1.0, 1, 70000);
  c.header_last_frame = 70000 & 0xFFFF;
  const MarkerTable t = parse(c);
  ASSERT_EQ(t.frames(), 70000);
  const double last_x_m = (100.3 + 1.7 * 69999) * 1e-3;
  EXPECT_NEAR(t.positions_m[0](69999, 0), last_x_m, kFloatRel * last_x_m);
  EXPECT_THAT(t.warnings, ::testing::Contains(HasSubstr("frame count 4464 (POINT:FRAMES) looks wrapped")));
  // 4464 frames followed by bytes that are not a whole number of 65536 more frames: the count stands.
  SynthC3d d = moving_markers(kIntel, 0.25, 1, 4464 + 65536 + 200);
  d.point_frames_float = 4464.0f;
  d.header_last_frame = 4464;
  const MarkerTable u = parse(d);
  EXPECT_EQ(u.frames(), 4464);
}

TEST(C3d, ExactlyOneBlockOf65535FramesIsNotExtended) {
  SynthC3d c = moving_markers(kIntel, -1.0, 1, 65535);
  c.header_last_frame = 65535;
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 65535);
}

TEST(C3d, ParameterBlockCountTooSmallIsBoundedByTheDataStart) {
  // 60 labels and descriptions fill more than one parameter block; the section header says one block less.
  const SynthC3d c = moving_markers(kIntel, 0.25, 60, 3);
  Built b = build(c);
  const auto blocks = static_cast<unsigned char>(b.bytes[b.parameter_begin + 2]);
  ASSERT_GE(blocks, 2);
  b.bytes[b.parameter_begin + 2] = static_cast<char>(blocks - 1);
  const MarkerTable t = parse_c3d(b.bytes, kName);
  ASSERT_EQ(t.labels.size(), 60u);
  EXPECT_EQ(t.labels[59], "M60");
  EXPECT_NEAR(t.positions_m[59](2, 0), (100.3 + 50.0 * 59 + 1.7 * 2) * 1e-3, kHalfQuarterMmCountM);
  EXPECT_THAT(t.warnings.front(), HasSubstr("past the " + std::to_string(blocks - 1) + " blocks"));
}

TEST(C3d, ParameterBlockCountTooLargeGivesWayToADataStartAfterTheRecords) {
  for (int extra : {2, 200}) {  // into the data; past the end of the file
    const SynthC3d c = moving_markers(kDec, -0.25, 2, 40);
    Built b = build(c);
    const auto blocks = static_cast<unsigned char>(b.bytes[b.parameter_begin + 2]);
    b.bytes[b.parameter_begin + 2] = static_cast<char>(blocks + extra);
    const MarkerTable t = parse_c3d(b.bytes, kName);
    ASSERT_EQ(t.frames(), 40) << extra;
    const double x_m = (150.3 + 1.7 * 39) * 1e-3;
    EXPECT_NEAR(t.positions_m[1](39, 0), x_m, kFloatRel * x_m) << extra;
  }
}

TEST(C3d, FirstFrameZeroIsFrameOneSoTimeStartsAtZero) {
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.first_frame = 0;  // header 0..4
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 5);
  EXPECT_EQ(t.first_frame, 1);
  EXPECT_DOUBLE_EQ(t.time_s[0], 0.0);
}

TEST(C3d, ParameterNamesPaddedWithSpacesOrLowercaseAreFound) {
  SynthC3d c = moving_markers(kIntel, -1.0, 1, 70000);
  c.header_last_frame = 65535;
  c.point_frames_float = 65535.0f;
  const Encoder e(kIntel);
  c.extra.push_back(float_param(e, "POINT", "long_frames  ", 70000.0f));
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 70000);
  for (const auto& w : t.warnings) EXPECT_THAT(w, ::testing::Not(HasSubstr("file's length")));
}

// ------------------------------------------------------------------------------------------------------------
// Values that are not measurements.

TEST(C3d, NegativeFloatResidualIsAlwaysAGap) {
  // -65535.0 has low 16 bits 0x0001, but a negative residual marks an invalid sample in any reading.
  SynthC3d c = moving_markers(kIntel, -0.1);
  c.frames[1][0].residual = -65535.0;
  c.frames[2][0].residual = -0.5;
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.gap_frames[0], 2);
  EXPECT_TRUE(std::isnan(t.positions_m[0](1, 0)));
  EXPECT_TRUE(std::isnan(t.positions_m[0](2, 0)));
}

TEST(C3d, ImplausibleFloatCoordinateIsAGapWithAWarning) {
  SynthC3d c = moving_markers(kIntel, -0.1);
  c.frames[3][2].x = 1e9;   // 1000 km in mm
  c.frames[4][1].z = -3e38;  // near the float limit
  const MarkerTable t = parse(c);
  EXPECT_TRUE(std::isnan(t.positions_m[2](3, 0)));
  EXPECT_TRUE(std::isnan(t.positions_m[1](4, 2)));
  EXPECT_EQ(t.gap_frames[2], 1);
  EXPECT_EQ(t.gap_frames[1], 1);
  EXPECT_FALSE(std::isnan(t.positions_m[2](2, 0)));
  bool warned = false;
  for (const auto& w : t.warnings) warned = warned || w.find("implausible") != std::string::npos;
  EXPECT_TRUE(warned);
  // Counted per label, for the study's limits.on_implausible (error by default) to judge.
  ASSERT_EQ(t.implausible_frames.size(), t.labels.size());
  EXPECT_EQ(t.implausible_frames[1], 1);
  EXPECT_EQ(t.implausible_frames[2], 1);
  EXPECT_EQ(t.implausible_frames[0], 0);
  EXPECT_NE(t.first_implausible.find("frame 4"), std::string::npos) << t.first_implausible;
}

TEST(C3d, ImplausibleIntegerCoordinateFromAHugeScaleIsAGap) {
  // Scale 1e8 mm per count: a count of 1 is already 100 km.
  SynthC3d c = moving_markers(kIntel, 1e8);
  for (auto& frame : c.frames) frame[0] = {2e8, 0, 1e8, 1};
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.gap_frames[0], t.frames());
  EXPECT_TRUE(std::isnan(t.positions_m[0](0, 0)));
  EXPECT_EQ(t.gap_frames[1], 0);  // zeros: valid samples at the origin
}

// ------------------------------------------------------------------------------------------------------------
// Rate and scale parameters that are unusable while their header copies are fine.

TEST(C3d, ZeroPointRateFallsBackToTheHeaderWithAWarning) {
  SynthC3d c = moving_markers(kIntel, -0.1);
  c.point_rate_param = 0.0f;
  const MarkerTable t = parse(c);
  EXPECT_DOUBLE_EQ(t.rate_hz, 100.0);
  EXPECT_DOUBLE_EQ(t.time_s[1], 0.01);
}

TEST(C3d, ImplausiblePointRateFallsBackToTheHeaderWithAWarning) {
  // 1e-30 Hz and 1e30 Hz are what a float of the wrong byte order or format reads as, not frame rates.
  for (float bad : {1e-30f, 1e30f}) {
    SynthC3d c = moving_markers(kIntel, 0.25);
    c.point_rate_param = bad;
    const MarkerTable t = parse(c);
    EXPECT_DOUBLE_EQ(t.rate_hz, 100.0) << bad;
    EXPECT_DOUBLE_EQ(t.time_s[4], 0.04) << bad;
    EXPECT_THAT(t.warnings, ::testing::Contains(HasSubstr("Hz, not usable; header words 11-12 (100 Hz) are used")));
  }
}

TEST(C3d, ZeroPointScaleFallsBackToTheHeaderWithAWarning) {
  SynthC3d c = moving_markers(kIntel, -0.1);  // header: float storage
  c.point_scale_param = 0.0f;
  const MarkerTable t = parse(c);
  EXPECT_EQ(info(t, "storage"), "float");
  const double x_m = 100.3e-3;
  EXPECT_NEAR(t.positions_m[0](0, 0), x_m, kFloatRel * x_m);
}

TEST(C3d, ImplausibleIntegerScaleFallsBackToTheHeaderWithAWarning) {
  // 1e-30 mm per count (a float of the wrong byte order or format) would put every marker within 1e-26 m of the
  // origin, as valid samples.
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.point_scale_param = 1e-30f;
  const MarkerTable t = parse(c);
  EXPECT_NEAR(t.positions_m[0](0, 0), 100.3e-3, kHalfQuarterMmCountM);
  EXPECT_THAT(t.warnings, ::testing::Contains(HasSubstr("not usable; header words 7-8 (0.25) are used")));
  c.scale = 1e-30;  // and the header's copy alike
  c.point_scale_param.reset();
  EXPECT_THAT(input_error(build(c).bytes), HasSubstr("point scale is 1.0000000031710769e-30, below the "
                                                     "plausible 1e-06 units per count"));
}

TEST(C3d, AnalogParametersWinOverZeroHeaderWords) {
  // Header words 3 and 10 say no analog data; ANALOG:USED 3 at 4 samples per frame fills the frames.
  SynthC3d c = moving_markers(kIntel, 0.25, 2, 30);
  c.analog_channels = 3;
  c.analog_per_channel = 4;
  c.header_analog = std::pair<long, long>{0, 0};
  const MarkerTable t = parse(c);
  EXPECT_EQ(info(t, "analog_samples_per_frame"), "12");
  EXPECT_EQ(t.gap_frames[1], 0);
  EXPECT_NEAR(t.positions_m[1](29, 0), (150.3 + 1.7 * 29) * 1e-3, kHalfQuarterMmCountM);
}

// ------------------------------------------------------------------------------------------------------------
// Labels.

TEST(C3d, Latin1LabelBytesBecomeUtf8) {
  SynthC3d c = moving_markers(kIntel, 0.25, 2);
  c.labels = {"GEN\xC9", "Kn\xE9" "e"};  // Latin-1 E-acute and e-acute, as old Windows writers store them
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.labels[0], "GEN\xC3\x89");
  EXPECT_EQ(t.labels[1], "Kn\xC3\xA9" "e");
}

TEST(C3d, Utf8LabelsAreKeptAsTheyAre) {
  SynthC3d c = moving_markers(kIntel, 0.25, 1);
  c.labels = {"Kn\xC3\xA9" "e"};
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.labels[0], "Kn\xC3\xA9" "e");
}

TEST(C3d, LowercaseLabelsWithTrailingSpacesAndNuls) {
  SynthC3d c = moving_markers(kIntel, 0.25, 2);
  c.labels = {"r.knee", std::string("LASI\0\0", 6)};
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.labels[0], "r.knee");
  EXPECT_EQ(t.labels[1], "LASI");
}

TEST(C3d, LabelsAndUnitsEndAtTheirFirstNul) {
  // C-string writers end a name with a NUL and leave whatever was in their buffer after it.
  SynthC3d c = moving_markers(kIntel, 0.25, 2);
  c.labels = {std::string("RKNE\0xy", 7), std::string("LASI\0\x01\x02", 7)};
  c.units = std::string("mm\0?", 4);
  const MarkerTable t = parse(c);
  EXPECT_THAT(t.labels, ::testing::ElementsAre("RKNE", "LASI"));
  EXPECT_EQ(t.units, "mm");
  EXPECT_THAT(t.warnings, ::testing::Contains(HasSubstr("label of point 1 ends at a NUL; 2 bytes after it are "
                                                        "ignored")));
  EXPECT_NEAR(t.positions_m[0](0, 0), 100.3e-3, kHalfQuarterMmCountM);  // mm, not an unknown unit
}

TEST(C3d, GenericLabelsBesideNamesInDescriptionsAreWarned) {
  // Labels such as M001 (Motion Analysis) or *12 (Vicon's unlabelled trajectories) with the marker names in
  // POINT:DESCRIPTIONS: the labels stay the names (the guide's), and a warning points at the descriptions.
  SynthC3d c = moving_markers(kIntel, 0.25, 3);
  c.labels = {"M001", "*2", "POINT3"};
  c.descriptions = {"LKNE", "RKNE", "LASI"};
  const MarkerTable t = parse(c);
  EXPECT_THAT(t.labels, ::testing::ElementsAre("M001", "*2", "POINT3"));
  EXPECT_THAT(t.warnings, ::testing::Contains(HasSubstr("every point label is a generic name ('M001', '*2', "
                                                        "'POINT3') while POINT:DESCRIPTIONS holds distinct names "
                                                        "('LKNE', 'RKNE', 'LASI')")));
  // Descriptions that are not distinct names are no such hint (the round trip's labels M1..M3 and "marker"),
  // and neither are generic descriptions beside one label.
  c.labels = {"M001"};
  c.frames = {{c.frames[0][0]}};
  c.descriptions = {"Marker"};
  EXPECT_THAT(parse(c).warnings, ::testing::Not(::testing::Contains(HasSubstr("generic"))));
  c = moving_markers(kIntel, 0.25, 3);
  c.labels = {"M001", "*2", "POINT3"};
  c.descriptions = {"LKNE", "LKNE", "LASI"};
  EXPECT_THAT(parse(c).warnings, ::testing::Not(::testing::Contains(HasSubstr("generic"))));
  c.descriptions = {"LKNE", "RKNE", "LASI"};
  c.labels = {"M001", "KNEE", "POINT3"};
  EXPECT_THAT(parse(c).warnings, ::testing::Not(::testing::Contains(HasSubstr("generic"))));
}

TEST(C3d, ModelOutputPointsAreLeftOut) {
  // Vicon stores model outputs (joint angles in degrees, moments, ...) as points and lists their labels in
  // POINT:ANGLES, POINT:MOMENTS, ...: they are not positions in POINT:UNITS, so they are no markers of the table.
  SynthC3d c = moving_markers(kIntel, 0.25, 4);
  c.labels = {"LKNE", "LKneeAngles", "RKNE", "LHipMoment"};
  for (auto& frame : c.frames) frame[1] = {8000.0, 0, 0, 1};  // 8000 "mm": an angle of 8000 degrees
  c.extra.push_back(string_param("POINT", "ANGLES", {"LKneeAngles", "RKneeAngles"}, 12));
  c.extra.push_back(string_param("POINT", "MOMENTS", {std::string("LHipMoment\0x", 12)}, 12));
  const MarkerTable t = parse(c);
  EXPECT_THAT(t.labels, ::testing::ElementsAre("LKNE", "RKNE"));
  ASSERT_EQ(t.positions_m.size(), 2u);
  ASSERT_EQ(t.gap_frames.size(), 2u);
  const Sample& rkne = c.frames[3][2];
  EXPECT_NEAR(t.positions_m[1](3, 1), rkne.y * 1e-3, kHalfQuarterMmCountM);
  EXPECT_EQ(info(t, "points"), "4");
  EXPECT_EQ(info(t, "points_left_out"), "2");
  EXPECT_THAT(t.warnings, ::testing::Contains(HasSubstr("2 points are model outputs listed in POINT:ANGLES, "
                                                        "POINT:MOMENTS ('LKneeAngles', 'LHipMoment'), not marker "
                                                        "positions; they are left out")));
}

TEST(C3d, GroupNameDefinedTwiceIsWarnedAndTheFirstParameterIsUsed) {
  // Two groups named POINT (ids 1 and 4), both with a USED: the guide requires unique group names.
  SynthC3d c = moving_markers(kIntel, 0.25, 2);
  c.extra.push_back(int_param(Encoder(kIntel), "EXTRA", "USED", {7}, true));
  std::string bytes = build(c).bytes;
  const auto at = bytes.find(std::string("\x05\xFC" "EXTRA", 7));  // the group record of id -4
  ASSERT_NE(at, std::string::npos);
  bytes.replace(at + 2, 5, "POINT");
  const MarkerTable t = parse_c3d(bytes, kName);
  EXPECT_EQ(t.labels.size(), 2u);
  EXPECT_THAT(t.warnings, ::testing::Contains(HasSubstr("parameter POINT:USED is in two groups named POINT (ids 1 "
                                                        "and 4); the first in the file is used")));
}

TEST(C3d, GroupIdDefinedTwiceIsWarned) {
  // A second group record with id -1 (POINT's) under another name: its name is ignored, and said so.
  SynthC3d c = moving_markers(kIntel, 0.25, 2);
  std::string bytes = build(c).bytes;
  const auto at = bytes.find(std::string("\x05\xFC" "EXTRA", 7));
  ASSERT_NE(at, std::string::npos);
  bytes[at + 1] = static_cast<char>(0xFF);
  const MarkerTable t = parse_c3d(bytes, kName);
  EXPECT_EQ(t.labels.size(), 2u);
  EXPECT_THAT(t.warnings, ::testing::Contains(HasSubstr("group id 1 is defined twice, as POINT and as EXTRA; "
                                                        "POINT is used")));
}

// ------------------------------------------------------------------------------------------------------------
// Analog-only files and analog layouts.

TEST(C3d, AnalogOnlyFileHasFramesAndNoPoints) {
  SynthC3d c;
  c.scale = 0.0;  // no points to scale
  c.analog_channels = 3;
  c.analog_per_channel = 4;
  c.used = 0;
  c.frames.assign(7, {});
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 7);
  EXPECT_TRUE(t.labels.empty());
  EXPECT_EQ(info(t, "analog_samples_per_frame"), "12");
}

TEST(C3d, AnalogFloatSamplesFollowFloatPoints) {
  SynthC3d c = moving_markers(kMips, -0.5, 2, 6);
  c.analog_channels = 5;
  c.analog_per_channel = 3;
  const MarkerTable t = parse(c);
  ASSERT_EQ(t.frames(), 6);
  const double x_m = (100.3 + 50.0 + 1.7 * 5) * 1e-3;
  EXPECT_NEAR(t.positions_m[1](5, 0), x_m, kFloatRel * x_m);
}

// ------------------------------------------------------------------------------------------------------------
// Layouts of the c3d.org sample suite (each test names the sample whose quirk it reproduces).

TEST(C3dSamples, EmptyGroupWithOffsetMinusOneEndsTheChain) {
  // Sample 18 (bad_parameter_section.c3d): after the last parameter, a group of name length 9 with no
  // description and an offset word of -1, where a name length of 0 should end the chain.
  for (const int processor : {kIntel, kDec, kMips}) {
    SynthC3d c = moving_markers(processor, 0.25);
    c.bad_offset_group = 1;
    const MarkerTable t = parse(c);
    ASSERT_EQ(t.labels, c.labels) << processor;
    ASSERT_EQ(t.frames(), 5);
    EXPECT_NEAR(t.positions_m[2](4, 0), (200.3 + 1.7 * 4) * 1e-3, kHalfQuarterMmCountM);
    ASSERT_EQ(t.warnings.size(), 1u) << t.warnings.front();
    EXPECT_THAT(t.warnings.front(), HasSubstr("parameter offset -1 (record 'TERMINATE') points before its record"));
  }
}

TEST(C3dSamples, BrokenChainBeforeThePointParametersIsRefused) {
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.bad_offset_group = 2;  // the first record: nothing of the file's parameters is read
  const Built b = build(c);
  const std::string message = input_error(b.bytes);
  EXPECT_THAT(message, HasSubstr("byte " + std::to_string(b.first_offset_at) + ": parameter offset -1"));
  EXPECT_THAT(message, HasSubstr("lack POINT:USED, POINT:SCALE, POINT:RATE, POINT:LABELS, POINT:UNITS"));
}

TEST(C3dSamples, RecordCutOffByTheSectionEndEndsTheChain) {
  // A last record whose dimensions multiply past the parameter section: the records before it stand.
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.extra.push_back(RawParam{"EXTRA", "HUGE", 4, {255, 255, 255}, {0, 0, 0, 0}});
  const MarkerTable t = parse(c);
  ASSERT_EQ(t.labels, c.labels);
  ASSERT_EQ(t.frames(), 5);
  ASSERT_EQ(t.warnings.size(), 1u) << t.warnings.front();
  EXPECT_THAT(t.warnings.front(), HasSubstr("dimensions of parameter HUGE multiply past"));
  EXPECT_THAT(t.warnings.front(), HasSubstr("the parameter chain is taken to end before that record"));
}

TEST(C3dSamples, BrokenChainBeforeLabels2IsRefused) {
  // 300 points: LABELS holds 255 names, LABELS2 (lost behind a bad offset) the rest; naming them POINT256...
  // would be a guess.
  SynthC3d c = moving_markers(kIntel, -1.0, 300, 1);
  c.labels_split = 255;
  Built b = build(c);
  // The offset word of the LABELS2 record: find the record by its name.
  const std::string key = std::string(1, '\x07') + std::string(1, '\x01') + "LABELS2";
  const std::size_t at = b.bytes.find(key, b.parameter_begin);
  ASSERT_NE(at, std::string::npos);
  const std::size_t labels_offset_at = b.bytes.rfind(std::string(1, '\x06') + std::string(1, '\x01') + "LABELS", at);
  ASSERT_NE(labels_offset_at, std::string::npos);
  b.bytes[labels_offset_at + 8] = '\xFF';  // LABELS's offset word: -1
  b.bytes[labels_offset_at + 9] = '\xFF';
  EXPECT_THAT(input_error(b.bytes), HasSubstr("the labels before it name 255 of 300 points"));
}

TEST(C3dSamples, RotationSectionAfterTheFramesIsNotData) {
  // Sample 37 (ART) style 6-DOF files: ROTATION:DATA_START points to a rotation section after the frames.
  SynthC3d c = moving_markers(kIntel, -0.25, 2, 5);
  c.rotation_blocks = 3;
  const MarkerTable t = parse(c);
  ASSERT_EQ(t.frames(), 5);
  EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
  // 5 frames of 2 float points are 160 bytes: one block of data, then the rotation section.
  EXPECT_EQ(info(t, "rotation_data_start_block"), std::to_string(std::stol(info(t, "data_start_block")) + 1));
}

TEST(C3dSamples, SaturatedCountsStopAtTheRotationSection) {
  // 70000 frames whose every count is 65535: the file's length gives the count, but only up to the rotation
  // section (whose non-zero bytes would otherwise be read as 128 more frames of markers).
  SynthC3d c = moving_markers(kIntel, -1.0, 1, 70000);
  c.header_last_frame = 65535;
  c.point_frames_float = 65535.0f;
  c.rotation_blocks = 4;
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 70000);
}

TEST(C3dSamples, MotionAnalysisOcclusionValueIsAGap) {
  // Sample 00 (Motion Analysis Corporation) and other Cortex files: an occluded marker is X = Y = Z = 9999999
  // (mm) with a residual of 0, not a negative residual; 9999.999 m is inside the 10 km plausibility bound.
  for (const int processor : {kIntel, kDec, kMips}) {
    SynthC3d c = moving_markers(processor, -1.0, 2, 4);
    c.frames[2][1] = {9999999.0, 9999999.0, 9999999.0, 0.0};
    c.frames[3][0] = {9999999.0, 12.0, 9999999.0, 0.0};  // one coordinate differs: a (far) sample, not the value
    const MarkerTable t = parse(c);
    EXPECT_EQ(t.gap_frames[1], 1) << processor;
    EXPECT_TRUE(t.positions_m[1].row(2).array().isNaN().all());
    EXPECT_EQ(t.gap_frames[0], 0);
    EXPECT_NEAR(t.positions_m[0](3, 1), 0.012, kFloatRel * 0.012);
    ASSERT_EQ(t.warnings.size(), 1u);
    EXPECT_THAT(t.warnings.front(), HasSubstr("1 samples at (9999999, 9999999, 9999999)"));
    EXPECT_THAT(t.warnings.front(), HasSubstr("point 2 ('M2'), frame 3"));
  }
}

TEST(C3dSamples, ParameterSectionWithoutRecordsFallsBackToTheHeader) {
  // Sample 20 (phasespace_sample.c3d): "a 3D data block but no parameters to describe the data"; BTK reads it as
  // 40 points, 701 frames at 30 Hz from the header.
  const SynthC3d c = moving_markers(kIntel, -0.25, 3, 5);
  Built b = build(c);
  std::fill(b.bytes.begin() + static_cast<std::ptrdiff_t>(b.parameter_begin + 4),
            b.bytes.begin() + static_cast<std::ptrdiff_t>(b.data_begin), '\0');
  const MarkerTable t = parse_c3d(b.bytes, kName);
  ASSERT_EQ(t.labels, (std::vector<std::string>{"POINT1", "POINT2", "POINT3"}));
  ASSERT_EQ(t.frames(), 5);
  EXPECT_DOUBLE_EQ(t.rate_hz, 100.0);
  EXPECT_EQ(t.units, "mm");
  const double x_m = (200.3 + 1.7 * 4) * 1e-3;
  EXPECT_NEAR(t.positions_m[2](4, 0), x_m, kFloatRel * x_m);
  EXPECT_THAT(t.warnings, ::testing::Contains(HasSubstr("no POINT:USED; header word 2 gives 3 points")));
}

TEST(C3dSamples, AnalogOnlyFloatFileBeyond32767FramesReadsUnsigned) {
  // Sample 19 (sample19.c3d): 34672 frames of 2 analog channels x 18 samples, PC-Real, no points; header word 5
  // and POINT:FRAMES exceed 32767 and must be read unsigned.
  for (const bool write_frames : {true, false}) {
    SynthC3d c;
    c.scale = -1.0;
    c.rate_hz = 60.0;
    c.analog_channels = 2;
    c.analog_per_channel = 18;
    c.used = 0;
    c.write_frames = write_frames;
    c.frames.assign(34672, {});
    const MarkerTable t = parse(c);
    EXPECT_EQ(t.frames(), 34672) << write_frames;
    EXPECT_EQ(info(t, "analog_rate_hz"), "1080");
  }
}

TEST(C3dSamples, DataStartZeroAndStringsOfLengthZero) {
  // Sample 13 (Dance.c3d, golfswing.c3d): POINT:DATA_START is 0 and the DESCRIPTIONS strings have length 0.
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.data_start_param = 0;
  c.extra.push_back(RawParam{"ANALOG", "DESCRIPTIONS", -1, {0, 8}, {}});
  const MarkerTable t = parse(c);
  ASSERT_EQ(t.frames(), 5);
  EXPECT_EQ(t.labels, c.labels);
  EXPECT_THAT(t.warnings, ::testing::Contains(HasSubstr("POINT:DATA_START (block 0) is not usable")));
}

TEST(C3dSamples, FillerBlocksOf0xFFBeforeAndAfterTheParameterSection) {
  // Sample 08 (TESTBPI, TESTCPI): the parameter section moved to block 11 behind blocks of 0xFF, or followed by
  // 9 blocks of 0xFF, with the data at block 20; the header's pointers give the locations.
  for (const bool before : {true, false}) {
    SynthC3d c = moving_markers(kIntel, 0.25);
    c.parameter_block = before ? 11 : 2;
    c.blocks_between_params_and_data = before ? 0 : 9;
    Built b = build(c);
    const std::size_t section_end =
        b.parameter_begin + static_cast<unsigned char>(b.bytes[b.parameter_begin + 2]) * kBlock;
    if (before)
      std::fill(b.bytes.begin() + kBlock, b.bytes.begin() + static_cast<std::ptrdiff_t>(b.parameter_begin), '\xFF');
    else
      std::fill(b.bytes.begin() + static_cast<std::ptrdiff_t>(section_end),
                b.bytes.begin() + static_cast<std::ptrdiff_t>(b.data_begin), '\xFF');
    const MarkerTable t = parse_c3d(b.bytes, kName);
    ASSERT_EQ(t.frames(), 5) << before;
    EXPECT_EQ(t.labels, c.labels);
    EXPECT_NEAR(t.positions_m[2](4, 0), (200.3 + 1.7 * 4) * 1e-3, kHalfQuarterMmCountM);
    EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
  }
}

TEST(C3dSamples, LabelsContinueThroughLabels3) {
  // Sample 12 (364 points in LABELS and LABELS2) and larger: 600 points in LABELS, LABELS2 and LABELS3.
  SynthC3d c = moving_markers(kIntel, -1.0, 600, 2);
  const std::vector<std::string> all = c.labels;
  c.labels.resize(510);
  c.labels_split = 255;
  c.extra.push_back(string_param("POINT", "LABELS3", {all.begin() + 510, all.end()}, 8));
  const MarkerTable t = parse(c);
  ASSERT_EQ(t.labels, all);
  EXPECT_EQ(info(t, "labels_in_file"), "600");
  const double x_m = (100.3 + 50.0 * 599 + 1.7) * 1e-3;
  EXPECT_NEAR(t.positions_m[599](1, 0), x_m, kFloatRel * x_m);
}

TEST(C3dSamples, RecordWithGroupIdZeroIsSkipped) {
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.extra.push_back(int_param(Encoder(kIntel), "EXTRA", "ZEROID", {7}, true));
  Built b = build(c);
  const std::size_t at = b.bytes.find("\x06\x04ZEROID", b.parameter_begin);
  ASSERT_NE(at, std::string::npos);
  b.bytes[at + 1] = 0;
  const MarkerTable t = parse_c3d(b.bytes, kName);
  ASSERT_EQ(t.frames(), 5);
  EXPECT_EQ(t.labels, c.labels);
  ASSERT_EQ(t.warnings.size(), 1u);
  EXPECT_THAT(t.warnings.front(), HasSubstr("record ZEROID has group id 0; ignored"));
}

TEST(C3dSamples, AnalogRateNotAMultipleOfThePointRateFallsBackToHeaderWord10) {
  // ANALOG:RATE 350 Hz at 100 Hz (3.5 samples per frame); header word 10 gives the 4 the data hold.
  SynthC3d c = moving_markers(kIntel, 0.25, 2, 6);
  c.analog_channels = 3;
  c.analog_per_channel = 4;
  Built b = build(c);
  const std::size_t at = b.bytes.find("\x04\x02RATE", b.parameter_begin);
  ASSERT_NE(at, std::string::npos);
  std::vector<unsigned char> v;
  Encoder(kIntel).f32(v, 350.0f);
  std::copy(v.begin(), v.end(), b.bytes.begin() + static_cast<std::ptrdiff_t>(at + 10));
  const MarkerTable t = parse_c3d(b.bytes, kName);
  ASSERT_EQ(t.frames(), 6);
  EXPECT_EQ(info(t, "analog_samples_per_frame"), "12");
  EXPECT_NEAR(t.positions_m[1](5, 0), (150.3 + 1.7 * 5) * 1e-3, kHalfQuarterMmCountM);
  EXPECT_THAT(t.warnings, ::testing::Contains(HasSubstr("ANALOG:RATE / POINT:RATE = 3.5 is not an integer")));
}

TEST(C3dSamples, HeaderPointCountWinsWhenOnlyItMatchesTheFileLength) {
  // BTK trusts the header over the parameters for files of Motion Analysis Cortex whose parameters are corrupt:
  // here POINT:USED says 2 points, header word 2 and the data 3.
  SynthC3d c = moving_markers(kIntel, 0.25, 3, 200);
  c.used = 2;
  Built b = build(c);
  std::vector<unsigned char> v;
  Encoder(kIntel).i16(v, 3);
  b.bytes[2] = static_cast<char>(v[0]);
  b.bytes[3] = static_cast<char>(v[1]);
  const MarkerTable t = parse_c3d(b.bytes, kName);
  ASSERT_EQ(t.labels, c.labels);
  ASSERT_EQ(t.frames(), 200);
  EXPECT_NEAR(t.positions_m[2](199, 0), (200.3 + 1.7 * 199) * 1e-3, kHalfQuarterMmCountM);
  EXPECT_THAT(t.warnings, ::testing::Contains(HasSubstr("POINT:USED (2) does not match the file's length")));
}

TEST(C3dSamples, HeaderScaleSignWinsWhenOnlyItMatchesTheFileLength) {
  // POINT:SCALE says int16 (+0.25) where header words 7-8 and the data are float (-0.25), and the reverse.
  for (const double file_scale : {-0.25, 0.25}) {
    SynthC3d c = moving_markers(kIntel, file_scale, 3, 200);
    c.point_scale_param = static_cast<float>(-file_scale);
    const MarkerTable t = parse(c);
    ASSERT_EQ(t.frames(), 200) << file_scale;
    EXPECT_EQ(info(t, "storage"), file_scale < 0 ? "float" : "int16");
    const double x_m = (200.3 + 1.7 * 199) * 1e-3;
    EXPECT_NEAR(t.positions_m[2](199, 0), x_m, file_scale < 0 ? kFloatRel * x_m : kHalfQuarterMmCountM);
    EXPECT_THAT(t.warnings, ::testing::Contains(HasSubstr("does not match the file's length; header words 7-8")));
  }
}

TEST(C3dSamples, DataStartBeyondBlock127) {
  // Sample 33 (bigparlove.c3d): DATA_START 188, beyond what a signed byte holds.
  SynthC3d c = moving_markers(kMips, 0.25);
  c.blocks_between_params_and_data = 200;
  const MarkerTable t = parse(c);
  EXPECT_GT(std::stol(info(t, "data_start_block")), 127);
  ASSERT_EQ(t.frames(), 5);
  EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
}

// ------------------------------------------------------------------------------------------------------------
// Bad input: InputError naming the file and a byte offset.

TEST(C3dBadInput, TruncatedData) {
  std::string bytes = build(moving_markers(kIntel, 0.25)).bytes;
  const Built b = build(moving_markers(kIntel, 0.25));
  bytes.resize(b.data_begin + 10);
  EXPECT_THAT(input_error(bytes), HasSubstr("truncated"));
  EXPECT_THAT(input_error(std::string(100, '\0')), HasSubstr("header block"));
  EXPECT_THAT(input_error(""), HasSubstr("byte 0"));
  EXPECT_THAT(input_error(b.bytes.substr(0, 600)), HasSubstr("parameter section"));
}

TEST(C3dBadInput, WrongMagicByte) {
  std::string bytes = build(moving_markers(kIntel, 0.25)).bytes;
  bytes[1] = 0x51;
  EXPECT_THAT(input_error(bytes), HasSubstr("byte 1: not a C3D file"));
}

TEST(C3dBadInput, UnknownProcessor) {
  Built b = build(moving_markers(kIntel, 0.25));
  b.bytes[b.parameter_begin + 3] = 87;
  EXPECT_THAT(input_error(b.bytes), HasSubstr("unknown processor type 87"));
}

TEST(C3dBadInput, ParameterPointerOutsideFileOrIntoHeader) {
  std::string bytes = build(moving_markers(kIntel, 0.25)).bytes;
  bytes[0] = static_cast<char>(200);
  EXPECT_THAT(input_error(bytes), HasSubstr("past the end of the file"));
  bytes[0] = 1;
  EXPECT_THAT(input_error(bytes), HasSubstr("byte 0: parameter section pointer is block 1"));
}

TEST(C3dBadInput, OffsetPointingOutsideTheSection) {
  Built b = build(moving_markers(kIntel, 0.25));
  b.bytes[b.first_offset_at] = static_cast<char>(0xF0);
  b.bytes[b.first_offset_at + 1] = 0x7F;
  const std::string message = input_error(b.bytes);
  EXPECT_THAT(message, HasSubstr("byte " + std::to_string(b.first_offset_at) + ": parameter offset"));
  EXPECT_THAT(message, HasSubstr("outside the parameter section"));
}

TEST(C3dBadInput, DimensionsMultiplyPastTheSection) {
  // Before the POINT parameters (a last record of this kind ends the chain, RecordCutOffByTheSectionEndEndsTheChain).
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.params_before_groups = true;
  Built b = build(c);
  // The first record is POINT:USED (type 2, no dims): give it 3 dims of 255 and an element size of 4.
  const std::size_t body = b.first_offset_at + 2;
  b.bytes[body] = 4;
  b.bytes[body + 1] = 3;
  b.bytes[body + 2] = b.bytes[body + 3] = b.bytes[body + 4] = '\xFF';
  const std::string message = input_error(b.bytes);
  EXPECT_THAT(message, HasSubstr("multiply past"));
  EXPECT_THAT(message, HasSubstr("the records before it lack POINT:USED"));
}

TEST(C3dBadInput, ZeroOrNegativeRate) {
  for (double rate : {0.0, -50.0}) {
    SynthC3d c = moving_markers(kIntel, 0.25);
    c.rate_hz = rate;
    EXPECT_THAT(input_error(build(c).bytes), HasSubstr("it must be positive"));
  }
}

TEST(C3dBadInput, ImplausibleRate) {
  for (double rate : {1e-30, 1e30}) {
    SynthC3d c = moving_markers(kIntel, 0.25);
    c.rate_hz = rate;
    EXPECT_THAT(input_error(build(c).bytes), HasSubstr("Hz, outside the plausible 0.001 to 1000000 Hz")) << rate;
  }
}

TEST(C3dBadInput, NegativeFrameCount) {
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.first_frame = 10;
  c.header_last_frame = 5;
  c.write_frames = false;  // nothing but the header gives a count
  EXPECT_THAT(input_error(build(c).bytes), HasSubstr("byte 6: frame count is negative"));
}

TEST(C3d, BackwardHeaderRangeGivesWayToPointFrames) {
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.first_frame = 10;
  c.header_last_frame = 5;
  const MarkerTable t = parse(c);
  EXPECT_EQ(t.frames(), 5);
  EXPECT_EQ(t.first_frame, 10);
}

TEST(C3dBadInput, UsedMoreThanTheDataHold) {
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.used = 400;
  EXPECT_THAT(input_error(build(c).bytes), HasSubstr("400 points"));
}

TEST(C3dBadInput, DataStartInsideTheParameterSection) {
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.data_start_param = 2;
  c.header_data_start = 2;
  EXPECT_THAT(input_error(build(c).bytes), HasSubstr("inside the header or parameter section"));
}

TEST(C3dBadInput, UnknownUnits) {
  SynthC3d c = moving_markers(kIntel, 0.25);
  c.units = "furlong";
  EXPECT_THAT(input_error(build(c).bytes), HasSubstr("unknown POINT:UNITS 'furlong'"));
}

TEST(C3dBadInput, ReadC3dNamesTheFile) {
  EXPECT_THROW(read_c3d("/nonexistent/x.c3d"), InputError);
}

/// Every prefix and many single-byte corruptions of a valid file either parse or throw InputError.
TEST(C3dBadInput, CorruptionsNeverCrash) {
  SynthC3d c = moving_markers(kDec, -0.25);
  c.analog_channels = 2;
  c.analog_per_channel = 2;
  const std::string good = build(c).bytes;
  const auto try_parse = [](const std::string& bytes) {
    try {
      parse_c3d(bytes, kName);
    } catch (const InputError&) {
    }
  };
  for (std::size_t n = 0; n < good.size(); n += 7) try_parse(good.substr(0, n));
  for (std::size_t i = 0; i < 1600 && i < good.size(); ++i)
    for (int v : {0x00, 0x7F, 0x80, 0xFF}) {
      std::string bad = good;
      bad[i] = static_cast<char>(v);
      try_parse(bad);
    }
}

TEST(C3dBadInput, EveryTruncationBeforeTheDataEndIsAnInputError) {
  // A file cut anywhere before the end of its last frame (in the header, the parameter section or a frame, at a
  // block boundary or not) is refused, never read with fewer or shifted frames.
  for (const int processor : {kIntel, kMips})
    for (const double scale : {0.25, -0.25}) {
      SynthC3d c = moving_markers(processor, scale, 10, 30);
      c.analog_channels = 2;
      c.analog_per_channel = 2;
      const Built b = build(c);
      const std::size_t word = scale < 0 ? 4 : 2;
      const std::size_t data_end = b.data_begin + 30 * (10 * 4 + 2 * 2) * word;
      for (std::size_t n = 0; n < data_end; ++n)
        EXPECT_THROW(parse_c3d(b.bytes.substr(0, n), kName), InputError) << processor << " " << scale << " " << n;
      EXPECT_EQ(parse_c3d(b.bytes.substr(0, data_end), kName).frames(), 30);  // the padding is not needed
    }
}

// ------------------------------------------------------------------------------------------------------------
// Real files (../shared/real-data/c3d, described in its README).

struct RealExpect {
  const char* path;
  std::size_t labels;
  long frames;
  double rate_hz;
  long first_frame;
  const char* processor;
  const char* storage;
  double gap_min, gap_max;  // fraction of point samples that are gaps
};

class C3dReal : public ::testing::TestWithParam<RealExpect> {};

TEST_P(C3dReal, MatchesTheReadme) {
  const RealExpect x = GetParam();
  IMUALIGN_REAL_DATA_OR_SKIP(file, std::string("c3d/") + x.path);
  const MarkerTable t = read_c3d(file, {}, x.path);
  EXPECT_EQ(t.labels.size(), x.labels);
  EXPECT_EQ(t.frames(), x.frames);
  EXPECT_DOUBLE_EQ(t.rate_hz, x.rate_hz);
  EXPECT_EQ(t.first_frame, x.first_frame);
  EXPECT_DOUBLE_EQ(t.time_s[0], static_cast<double>(x.first_frame - 1) / x.rate_hz);
  EXPECT_EQ(t.units, "mm");
  EXPECT_EQ(info(t, "processor"), x.processor);
  EXPECT_EQ(info(t, "storage"), x.storage);
  EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
  long gaps = 0;
  for (std::size_t p = 0; p < t.labels.size(); ++p) {
    gaps += t.gap_frames[p];
    long nan_rows = 0;
    for (Eigen::Index f = 0; f < t.frames(); ++f) {
      const bool nan = std::isnan(t.positions_m[p](f, 0));
      EXPECT_EQ(nan, std::isnan(t.positions_m[p](f, 1)));
      EXPECT_EQ(nan, std::isnan(t.positions_m[p](f, 2)));
      nan_rows += nan ? 1 : 0;
      // A lab is a few metres across; a gap read as a value or a wrong scale would leave it.
      if (!nan) {
        EXPECT_LT(t.positions_m[p].row(f).norm(), 10.0) << t.labels[p] << " frame " << f;
      }
    }
    EXPECT_EQ(nan_rows, t.gap_frames[p]);
  }
  const double gap_fraction = static_cast<double>(gaps) / static_cast<double>(t.labels.size() * t.frames());
  EXPECT_GE(gap_fraction, x.gap_min);
  EXPECT_LE(gap_fraction, x.gap_max);
}

INSTANTIATE_TEST_SUITE_P(
    Readme, C3dReal,
    ::testing::Values(RealExpect{"c3d.org-sample01/Eb015pi.c3d", 26, 450, 50, 1, "Intel", "int16", 0.015, 0.025},
                      RealExpect{"c3d.org-sample01/Eb015pr.c3d", 26, 450, 50, 1, "Intel", "float", 0.015, 0.025},
                      RealExpect{"c3d.org-sample03/gait-raw.c3d", 27, 142, 50, 1, "DEC", "int16", 0.50, 0.58},
                      RealExpect{"c3d.org-sample26/Walking_Hybrid_1_1.c3d", 25, 672, 240, 290, "Intel", "float", 0.20,
                                 0.26},
                      RealExpect{"opensim/walking2.c3d", 44, 1249, 250, 1, "Intel", "float", 0.45, 0.55}),
    [](const auto& param_info) {
      std::string name = param_info.param.path;
      for (char& ch : name)
        if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
      return name;
    });

TEST(C3dReal, Eb015IntegerAndFloatFilesAgree) {
  IMUALIGN_REAL_DATA_OR_SKIP(pi, "c3d/c3d.org-sample01/Eb015pi.c3d");
  IMUALIGN_REAL_DATA_OR_SKIP(pr, "c3d/c3d.org-sample01/Eb015pr.c3d");
  const MarkerTable a = read_c3d(pi);
  const MarkerTable b = read_c3d(pr);
  ASSERT_EQ(a.labels, b.labels);
  ASSERT_EQ(a.frames(), b.frames());
  EXPECT_EQ(a.gap_frames, b.gap_frames);
  double worst_rounded_mm = 0;
  for (std::size_t p = 0; p < a.labels.size(); ++p)
    for (Eigen::Index f = 0; f < a.frames(); ++f) {
      ASSERT_EQ(std::isnan(a.positions_m[p](f, 0)), std::isnan(b.positions_m[p](f, 0)));
      if (std::isnan(a.positions_m[p](f, 0))) continue;
      for (int k = 0; k < 3; ++k) {
        const double int_mm = a.positions_m[p](f, k) * 1e3, float_mm = b.positions_m[p](f, k) * 1e3;
        EXPECT_NEAR(int_mm, float_mm, kHalfFloatUlpRel * std::abs(int_mm) + 1e-12);
        worst_rounded_mm = std::max(worst_rounded_mm, std::abs(static_cast<double>(static_cast<float>(int_mm)) -
                                                               static_cast<double>(static_cast<float>(float_mm))));
      }
    }
  EXPECT_LE(worst_rounded_mm, kIntFloatAgreementMm);
}

/// Rewrites an Intel C3D file for another processor: every 16-bit word and float of the header fields the reader
/// uses, of the parameter records and of the data section, re-encoded; characters and bytes unchanged. An
/// independent walk of the parameter chain, so the test does not reuse the reader's.
std::string convert_from_intel(const std::string& intel, int processor) {
  const Encoder to(processor);
  std::string out = intel;
  const auto rd16 = [&](std::size_t at) {
    return static_cast<std::uint16_t>(static_cast<unsigned char>(intel[at]) |
                                      (static_cast<unsigned char>(intel[at + 1]) << 8));
  };
  const auto put = [&](std::size_t at, const std::vector<unsigned char>& bytes) {
    for (std::size_t k = 0; k < bytes.size(); ++k) out[at + k] = static_cast<char>(bytes[k]);
  };
  const auto swap16 = [&](std::size_t at) {
    std::vector<unsigned char> v;
    to.u16(v, rd16(at));
    put(at, v);
  };
  const auto swapf = [&](std::size_t at) {
    float f;
    std::memcpy(&f, intel.data() + at, 4);
    std::vector<unsigned char> v;
    to.f32(v, f);
    put(at, v);
  };
  for (std::size_t w : {2, 4, 6, 8, 10, 16, 18}) swap16(w);
  swapf(12);
  swapf(20);
  const std::size_t begin = (static_cast<unsigned char>(intel[0]) - 1u) * kBlock;
  out[begin + 3] = static_cast<char>(processor);
  std::size_t pos = begin + 4;
  while (true) {
    const int len = std::abs(static_cast<signed char>(intel[pos]));
    const int id = static_cast<signed char>(intel[pos + 1]);
    if (len == 0) break;
    const std::size_t offset_at = pos + 2 + static_cast<std::size_t>(len);
    const auto offset = static_cast<std::int16_t>(rd16(offset_at));
    swap16(offset_at);
    if (id > 0) {
      const int type = static_cast<signed char>(intel[offset_at + 2]);
      const int ndims = static_cast<unsigned char>(intel[offset_at + 3]);
      std::size_t count = 1;
      for (int d = 0; d < ndims; ++d) count *= static_cast<unsigned char>(intel[offset_at + 4 + d]);
      const std::size_t data = offset_at + 4 + static_cast<std::size_t>(ndims);
      for (std::size_t k = 0; k < count; ++k) {
        if (type == 2) swap16(data + 2 * k);
        if (type == 4) swapf(data + 4 * k);
      }
    }
    if (offset == 0) break;
    pos = offset_at + static_cast<std::size_t>(offset);
  }
  float scale;
  std::memcpy(&scale, intel.data() + 12, 4);
  const std::size_t data_begin = (rd16(16) - 1u) * kBlock;
  const std::size_t words = static_cast<std::size_t>(rd16(8) - rd16(6) + 1) * (4u * rd16(2) + rd16(4));
  for (std::size_t k = 0; k < words; ++k) {
    if (scale < 0)
      swapf(data_begin + 4 * k);
    else
      swap16(data_begin + 2 * k);
  }
  return out;
}

/// The same trial in every byte order and float format reads to the same numbers: bit for bit, since int16 words
/// only change byte order and an IEEE float of normal range has an exact VAX F equivalent.
TEST(C3dReal, Eb015InDecAndSgiFormReadsTheSame) {
  for (const char* name : {"c3d/c3d.org-sample01/Eb015pi.c3d", "c3d/c3d.org-sample01/Eb015pr.c3d"}) {
    IMUALIGN_REAL_DATA_OR_SKIP(file, name);
    std::ifstream stream(file, std::ios::binary);
    const std::string intel((std::istreambuf_iterator<char>(stream)), std::istreambuf_iterator<char>());
    const MarkerTable reference = parse_c3d(intel, name);
    for (int processor : {kDec, kMips}) {
      const MarkerTable t = parse_c3d(convert_from_intel(intel, processor), name);
      EXPECT_EQ(info(t, "processor"), processor == kDec ? "DEC" : "SGI/MIPS");
      EXPECT_EQ(info(t, "storage"), info(reference, "storage"));
      ASSERT_EQ(t.labels, reference.labels);
      ASSERT_EQ(t.frames(), reference.frames());
      EXPECT_EQ(t.gap_frames, reference.gap_frames);
      EXPECT_EQ(t.rate_hz, reference.rate_hz);
      EXPECT_TRUE(t.warnings.empty()) << t.warnings.front();
      for (std::size_t p = 0; p < t.labels.size(); ++p)
        for (Eigen::Index f = 0; f < t.frames(); ++f)
          for (int k = 0; k < 3; ++k) {
            const double a = reference.positions_m[p](f, k), b = t.positions_m[p](f, k);
            ASSERT_TRUE(a == b || (std::isnan(a) && std::isnan(b))) << name << " " << processor << " " << p << " " << f;
          }
    }
  }
}

TEST(C3dReal, Eb015LabelsAndPlausibleCoordinates) {
  IMUALIGN_REAL_DATA_OR_SKIP(pi, "c3d/c3d.org-sample01/Eb015pi.c3d");
  const MarkerTable t = read_c3d(pi);
  EXPECT_EQ(t.labels.front(), "RFT1");
  EXPECT_EQ(t.labels.back(), "pv4");
  EXPECT_EQ(info(t, "labels_in_file"), "48");
  EXPECT_EQ(info(t, "analog_channels"), "16");
  EXPECT_EQ(info(t, "analog_rate_hz"), "200");
}

TEST(C3dReal, GaitRawIsDecWithDataAtBlock22) {
  IMUALIGN_REAL_DATA_OR_SKIP(file, "c3d/c3d.org-sample03/gait-raw.c3d");
  const MarkerTable t = read_c3d(file);
  EXPECT_EQ(info(t, "parameter_blocks"), "20");
  EXPECT_EQ(info(t, "data_start_block"), "22");
  EXPECT_EQ(info(t, "analog_channels"), "30");
  EXPECT_EQ(info(t, "analog_rate_hz"), "800");
  EXPECT_NEAR(std::stod(info(t, "scale")), 0.1668, 1e-4);
  EXPECT_EQ(t.labels.front(), "SACR");
}

}  // namespace
}  // namespace imualign
