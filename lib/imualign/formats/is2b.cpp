#include "imualign/formats/is2b.h"

#include <fmt/format.h>
#include <dlfcn.h>
#include <matio.h>
#include <sys/wait.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <optional>
#include <utility>

#include "imualign/core/error.h"
#include "imualign/core/file_read.h"
#include "imualign/core/numeric_constants.h"

namespace imualign {
namespace {

namespace fs = std::filesystem;

constexpr double kMPerMm = 1e-3;    // as the study CSV reader: mm x 0.001
constexpr double kMmPerM = 1000.0;  // as the study writer: m x 1000
/// |q| of an align.mat quaternion must be 1 within this: the file stores unit quaternions to double precision,
/// so anything farther is not a rotation (a wrong field or a vector of another meaning).
constexpr double kQuaternionNormTol = 1e-3;
/// zlib's largest expansion is about 1032:1; a variable that declares more data than this times the file size (plus
/// 1 MiB of slack for small files) cannot be stored in it, so it is refused before libmatio allocates for it.
constexpr std::uint64_t kMaxZlibExpansion = 1032;
constexpr std::uint64_t kDeclaredSlackBytes = std::uint64_t{1} << 20;
/// imu.<bone>.fs must lie in this range, Hz (the Xsens reader's): the dataset's IMUs run at 100 Hz, and a value
/// outside is not a sample rate (the sample period 0.01 s stored instead, a rate in kHz) and would make every time
/// wrong by that factor.
constexpr double kMinPlausibleRate_hz = 1.0;
constexpr double kMaxPlausibleRate_hz = 10000.0;
/// Deepest struct nesting examined (IS2B nests 4 levels: traj.femur.o.O1).
constexpr int kMaxNesting = 32;
/// Most struct fields (over all elements and levels) in one top-level variable: a trial has about 50.
constexpr std::uint64_t kMaxStructFields = std::uint64_t{1} << 20;
/// Size of the MAT-file text header (v5 and v7.3): a shorter file cannot be a MAT file.
constexpr std::uintmax_t kMatHeaderBytes = 128;

// ---- matio logging: silenced and kept, so a reader error can quote it instead of matio printing to stderr. ----
thread_local std::string g_last_matio_message;
void matio_log(int /*level*/, char* message) {
  g_last_matio_message = message ? message : "";
}

// ---- libmatio, loaded on first use ----
// libmatio is opened with dlopen when an IS2B file is first read or written, not linked: through Debian's HDF5
// build it brings 31 more shared libraries (curl, GnuTLS, Kerberos, ...), and loading them cost every imualign
// command ~16 ms at start-up (BENCHMARKS.md, "Round 2, fourth part") although only .mat files need them. The
// declarations are matio's own header's, so every call is type-checked; IMUALIGN_MATIO_SONAME is the library CMake
// found (lib/imualign/CMakeLists.txt).
struct Matio {
  decltype(&::Mat_Close) Close = nullptr;
  decltype(&::Mat_CreateVer) CreateVer = nullptr;
  decltype(&::Mat_LogInitFunc) LogInitFunc = nullptr;
  decltype(&::Mat_Open) Open = nullptr;
  decltype(&::Mat_SizeOfClass) SizeOfClass = nullptr;
  decltype(&::Mat_VarCreate) VarCreate = nullptr;
  decltype(&::Mat_VarCreateStruct2) VarCreateStruct2 = nullptr;
  decltype(&::Mat_VarFree) VarFree = nullptr;
  decltype(&::Mat_VarGetNumberOfFields) VarGetNumberOfFields = nullptr;
  decltype(&::Mat_VarGetStructFieldByIndex) VarGetStructFieldByIndex = nullptr;
  decltype(&::Mat_VarGetStructFieldByName) VarGetStructFieldByName = nullptr;
  decltype(&::Mat_VarGetStructFieldnames) VarGetStructFieldnames = nullptr;
  decltype(&::Mat_VarRead) VarRead = nullptr;
  decltype(&::Mat_VarReadInfo) VarReadInfo = nullptr;
  decltype(&::Mat_VarReadNextInfo) VarReadNextInfo = nullptr;
  decltype(&::Mat_VarSetStructFieldByName) VarSetStructFieldByName = nullptr;
  decltype(&::Mat_VarWrite) VarWrite = nullptr;
  // zlib through libmatio's own dependency (dlsym on libmatio's handle also searches the libraries it brought), to
  // check compressed v5 variables whole; nullptr when this libmatio has no zlib (it then reads no compressed ones).
  decltype(&::inflateInit2_) InflateInit2 = nullptr;
  decltype(&::inflate) Inflate = nullptr;
  decltype(&::inflateEnd) InflateEnd = nullptr;
};

/// The loaded library, with matio's log routed to matio_log; it stays loaded for the life of the process. Throws
/// RuntimeFailure when it cannot be loaded (the next call tries again).
const Matio& matio() {
  static const Matio api = [] {
    void* const handle = ::dlopen(IMUALIGN_MATIO_SONAME, RTLD_NOW | RTLD_LOCAL);
    if (!handle)
      throw RuntimeFailure(fmt::format("cannot load libmatio ({}), which reads and writes IS2B .mat files: {}",
                                       IMUALIGN_MATIO_SONAME, ::dlerror()));
    Matio m;
    auto bind = [&](auto& function, const char* name) {
      void* const symbol = ::dlsym(handle, name);
      if (!symbol)
        throw RuntimeFailure(fmt::format("{} has no function {}: not the libmatio imualign was built against",
                                         IMUALIGN_MATIO_SONAME, name));
      std::memcpy(&function, &symbol, sizeof function);  // object to function pointer, as POSIX dlsym specifies
    };
    bind(m.Close, "Mat_Close");
    bind(m.CreateVer, "Mat_CreateVer");
    bind(m.LogInitFunc, "Mat_LogInitFunc");
    bind(m.Open, "Mat_Open");
    bind(m.SizeOfClass, "Mat_SizeOfClass");
    bind(m.VarCreate, "Mat_VarCreate");
    bind(m.VarCreateStruct2, "Mat_VarCreateStruct2");
    bind(m.VarFree, "Mat_VarFree");
    bind(m.VarGetNumberOfFields, "Mat_VarGetNumberOfFields");
    bind(m.VarGetStructFieldByIndex, "Mat_VarGetStructFieldByIndex");
    bind(m.VarGetStructFieldByName, "Mat_VarGetStructFieldByName");
    bind(m.VarGetStructFieldnames, "Mat_VarGetStructFieldnames");
    bind(m.VarRead, "Mat_VarRead");
    bind(m.VarReadInfo, "Mat_VarReadInfo");
    bind(m.VarReadNextInfo, "Mat_VarReadNextInfo");
    bind(m.VarSetStructFieldByName, "Mat_VarSetStructFieldByName");
    bind(m.VarWrite, "Mat_VarWrite");
    const auto bind_optional = [&](auto& function, const char* name) {
      if (void* const symbol = ::dlsym(handle, name)) std::memcpy(&function, &symbol, sizeof function);
    };
    bind_optional(m.InflateInit2, "inflateInit2_");
    bind_optional(m.Inflate, "inflate");
    bind_optional(m.InflateEnd, "inflateEnd");
    m.LogInitFunc("imualign", &matio_log);
    return m;
  }();
  return api;
}

std::string matio_detail() {
  std::string m = g_last_matio_message;
  g_last_matio_message.clear();
  while (!m.empty() && (m.back() == '\n' || m.back() == ' ')) m.pop_back();
  return m.empty() ? std::string() : fmt::format(" (libmatio: {})", m);
}

// ---- RAII over matio handles ----
struct MatCloser {
  void operator()(mat_t* m) const { matio().Close(m); }
};
struct VarFreer {
  void operator()(matvar_t* v) const { matio().VarFree(v); }
};
using MatFile = std::unique_ptr<mat_t, MatCloser>;
using MatVar = std::unique_ptr<matvar_t, VarFreer>;

const char* class_name(matio_classes c) {
  switch (c) {
    case MAT_C_CELL:
      return "cell";
    case MAT_C_STRUCT:
      return "struct";
    case MAT_C_OBJECT:
      return "object";
    case MAT_C_CHAR:
      return "char";
    case MAT_C_SPARSE:
      return "sparse";
    case MAT_C_DOUBLE:
      return "double";
    case MAT_C_SINGLE:
      return "single";
    case MAT_C_INT8:
      return "int8";
    case MAT_C_UINT8:
      return "uint8";
    case MAT_C_INT16:
      return "int16";
    case MAT_C_UINT16:
      return "uint16";
    case MAT_C_INT32:
      return "int32";
    case MAT_C_UINT32:
      return "uint32";
    case MAT_C_INT64:
      return "int64";
    case MAT_C_UINT64:
      return "uint64";
    case MAT_C_FUNCTION:
      return "function handle";
    case MAT_C_OPAQUE:
      return "opaque";
    case MAT_C_EMPTY:
      break;
  }
  return "empty";
}

std::string dims_text(const matvar_t* v) {
  if (v->rank <= 0 || v->dims == nullptr) return "0 x 0";
  std::string s;
  for (int i = 0; i < v->rank; ++i) s += (i ? " x " : "") + std::to_string(v->dims[i]);
  return s;
}

/// "3 x 2" for a real double array, else "a 3 x 2 single array" / "a 1 x 1 struct" / "a complex 3 x 1 double".
std::string found_text(const matvar_t* v) {
  if (v->class_type == MAT_C_DOUBLE && !v->isComplex) return dims_text(v);
  return fmt::format("a {}{} {}{}", v->isComplex ? "complex " : "", dims_text(v), class_name(v->class_type),
                     v->class_type == MAT_C_STRUCT || v->class_type == MAT_C_CELL ? "" : " array");
}

/// Bounds-checked access to one open MAT file; every failure names the file and the field path.
class MatReader {
 public:
  MatReader(const fs::path& path, std::string display) : display_(std::move(display)) {
    (void)matio();
    std::error_code ec;
    if (!fs::exists(path, ec)) fail("", "file not found");
    if (fs::is_directory(path, ec)) fail("", "is a directory, expected a .mat file");
    const std::uintmax_t size = fs::file_size(path, ec);
    if (ec) fail("", "cannot read file size: " + ec.message());
    if (size < kMatHeaderBytes)
      fail("", fmt::format("not a MAT file: {} bytes, shorter than the {}-byte MAT header (truncated?)", size,
                           kMatHeaderBytes));
    std::string header(kMatHeaderBytes, '\0');
    {
      std::ifstream in(path, std::ios::binary);
      in.read(header.data(), static_cast<std::streamsize>(header.size()));
      if (!in) fail("", "cannot read the MAT header");
    }
    // Version word at bytes 124-125 (0x0100 v5, 0x0200 v7.3), in the byte order of the indicator at 126-127.
    const bool swap = header[126] == 'M' && header[127] == 'I';
    const unsigned version =
        swap ? (static_cast<unsigned char>(header[124]) << 8) | static_cast<unsigned char>(header[125])
             : (static_cast<unsigned char>(header[125]) << 8) | static_cast<unsigned char>(header[124]);
    const bool v73 = version == 0x0200;
    if (v73 && !mat73_supported())
      fail("",
           "MAT v7.3 (HDF5) file, but this libmatio was built without HDF5 support; re-save it with "
           "save(..., '-v7') or install a libmatio with HDF5");
    if (!v73) check_v5_elements(path, size, header);
    if (v73) probe_v73_in_child(path);
    g_last_matio_message.clear();
    mat_.reset(matio().Open(path.string().c_str(), MAT_ACC_RDONLY));
    if (!mat_) fail("", "not a MAT file (v5 or v7.3) that libmatio can open" + matio_detail());
    path_ = path;
    file_size_ = size;
  }

  /// MAT v5: walks the top-level data elements (8-byte tag: type, byte count) and checks each lies inside the file.
  /// libmatio reads a short last element without an error, so a truncated file would otherwise give wrong numbers.
  void check_v5_elements(const fs::path& path, std::uintmax_t size, const std::string& header) const {
    const bool swap = header[126] == 'M' && header[127] == 'I';
    if (!swap && !(header[126] == 'I' && header[127] == 'M'))
      fail("", "not a MAT file: no endian indicator 'IM' at bytes 126-127 of the header");
    std::ifstream in(path, std::ios::binary);
    std::uintmax_t offset = kMatHeaderBytes;
    constexpr int kMiMatrix = 14;
    constexpr int kMiCompressed = 15;
    while (offset < size) {
      if (size - offset < 8)
        fail("", fmt::format("byte {}: {} trailing bytes, not a whole data element tag (file truncated?)", offset,
                             size - offset));
      unsigned char tag[8];
      in.seekg(static_cast<std::streamoff>(offset));
      in.read(reinterpret_cast<char*>(tag), 8);
      if (!in) fail("", fmt::format("byte {}: cannot read a data element tag", offset));
      auto word = [&](int at) {
        std::uint32_t w = 0;
        for (int k = 0; k < 4; ++k) w |= static_cast<std::uint32_t>(tag[at + (swap ? 3 - k : k)]) << (8 * k);
        return w;
      };
      const std::uint32_t type = word(0);
      const std::uint64_t bytes = word(4);
      if (type != kMiMatrix && type != kMiCompressed)
        fail("", fmt::format("byte {}: data element of type {}, expected a variable (miMATRIX 14 or miCOMPRESSED 15)",
                             offset, type));
      const std::uint64_t padded = type == kMiMatrix ? (bytes + 7) / 8 * 8 : bytes;
      if (bytes > size - offset - 8)
        fail("", fmt::format("byte {}: variable declares {} bytes, but the file ends {} bytes later (file truncated?)",
                             offset, bytes, size - offset - 8));
      if (type == kMiCompressed) check_compressed(in, offset, bytes, size);
      offset += 8 + std::min<std::uint64_t>(padded, size - offset - 8);
    }
  }

  /// A compressed variable (miCOMPRESSED: MATLAB's default format since v7) inflated whole, to its end and zlib's
  /// checksum. libmatio inflates only the bytes it needs and never checks the checksum, so one damaged byte gives
  /// wrong numbers without an error (measured on a 200-double field: 26 to 199 values wrong, some with nothing
  /// logged). `offset` is the element's tag; `bytes` (its length) is inside the file.
  void check_compressed(std::ifstream& in, std::uintmax_t offset, std::uint64_t bytes, std::uintmax_t size) const {
    const Matio& m = matio();
    if (!m.InflateInit2 || !m.Inflate || !m.InflateEnd) return;
    std::vector<unsigned char> input(static_cast<std::size_t>(bytes));
    in.seekg(static_cast<std::streamoff>(offset + 8));
    in.read(reinterpret_cast<char*>(input.data()), static_cast<std::streamsize>(bytes));
    if (!in) fail("", fmt::format("byte {}: cannot read the compressed variable", offset));
    z_stream z{};
    if (m.InflateInit2(&z, MAX_WBITS, ZLIB_VERSION, static_cast<int>(sizeof(z_stream))) != Z_OK)
      fail("", "cannot initialise zlib to check a compressed variable");
    z.next_in = input.data();
    z.avail_in = static_cast<uInt>(bytes);  // bytes came from a 32-bit tag
    std::vector<unsigned char> out(std::size_t{1} << 16);
    const std::uint64_t limit = kMaxZlibExpansion * size + kDeclaredSlackBytes;
    std::uint64_t inflated = 0;
    int rc = Z_OK;
    while (rc == Z_OK && inflated <= limit) {
      z.next_out = out.data();
      z.avail_out = static_cast<uInt>(out.size());
      rc = m.Inflate(&z, Z_NO_FLUSH);
      inflated += out.size() - z.avail_out;
    }
    const std::string zlib_message = z.msg ? z.msg : "";
    m.InflateEnd(&z);
    if (rc == Z_STREAM_END) return;
    const std::string why = inflated > limit    ? std::string("it inflates beyond any size the file could hold")
                            : rc == Z_BUF_ERROR ? std::string("its zlib stream ends before its end marker")
                                                : "zlib: " + (zlib_message.empty() ? std::to_string(rc) : zlib_message);
    fail("", fmt::format("byte {}: compressed variable is damaged: {} (file corrupted or truncated?)", offset, why));
  }

  /// MAT v7.3 goes through HDF5, which can crash on a damaged file (fuzzing found a segfault in H5HG_read under
  /// Mat_VarRead). The variables are therefore read once in a forked child first; if it dies, the file is refused
  /// and this process never touches it. The real read follows the same deterministic path. No probe when fork fails.
  void probe_v73_in_child(const fs::path& path) const {
    const std::string name = path.string();
    const pid_t pid = ::fork();
    if (pid < 0) return;
    if (pid == 0) {
      if (mat_t* m = matio().Open(name.c_str(), MAT_ACC_RDONLY)) {
        for (const char* var : {"imu", "traj", "kin", "CT", "align"}) matio().VarFree(matio().VarRead(m, var));
        matio().Close(m);
      }
      ::_exit(0);
    }
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0)
      if (errno != EINTR) return;
    if (WIFSIGNALED(status))
      fail("", fmt::format("libmatio/HDF5 crashed (signal {}) reading this MAT v7.3 file in a probe process; the file "
                           "is damaged or not a MATLAB file",
                           WTERMSIG(status)));
  }

  [[noreturn]] void fail(const std::string& field_path, const std::string& what) const {
    throw InputError(display_, 0, field_path.empty() ? what : field_path + ": " + what);
  }

  /// Reads a top-level variable that must be a 1 x 1 struct.
  MatVar read_struct(const std::string& name) {
    g_last_matio_message.clear();
    // The header first (no data): a crafted file may declare dimensions far beyond what it holds, and libmatio
    // would allocate them before finding out.
    if (MatVar info{matio().VarReadInfo(mat_.get(), name.c_str())}) {
      std::uint64_t budget = kMaxStructFields;
      const std::uint64_t declared = declared_bytes(info.get(), 0, budget);
      const std::uint64_t limit =
          std::min<std::uint64_t>(kMaxInputFileBytes, kMaxZlibExpansion * file_size_ + kDeclaredSlackBytes);
      if (declared > limit)
        fail(name, fmt::format("declares {} bytes of data, more than a {}-byte file can hold (damaged file?)",
                               declared, file_size_));
    }
    g_last_matio_message.clear();
    MatVar v(matio().VarRead(mat_.get(), name.c_str()));
    if (!v) {
      const std::string detail = matio_detail();
      const std::vector<std::string> names = variable_names();
      if (std::find(names.begin(), names.end(), name) == names.end()) {
        std::string list;
        for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
        fail("", fmt::format("missing struct '{}' (the file defines: {})", name, list.empty() ? "nothing" : list));
      }
      fail(name, "cannot read the variable (file truncated or damaged?)" + detail);
    }
    require_struct(v.get(), name);
    return v;
  }

  void require_struct(const matvar_t* v, const std::string& field_path) const {
    if (v->class_type != MAT_C_STRUCT)
      fail(field_path, fmt::format("expected a 1 x 1 struct, found {}", found_text(v)));
    if (v->rank != 2 || v->dims == nullptr || v->dims[0] != 1 || v->dims[1] != 1)
      fail(field_path, fmt::format("expected a 1 x 1 struct, found a {} struct array", dims_text(v)));
  }

  /// A field of a 1 x 1 struct; nullptr when absent and optional.
  matvar_t* field(matvar_t* parent, const std::string& parent_path, const std::string& name, bool required) const {
    matvar_t* f = has_field(parent, name) ? matio().VarGetStructFieldByName(parent, name.c_str(), 0) : nullptr;
    if (!f && required) {
      fail(parent_path + "." + name,
           fmt::format("missing field (the struct {} has: {})", parent_path, field_list(parent)));
    }
    return f;
  }

  matvar_t* struct_field(matvar_t* parent, const std::string& parent_path, const std::string& name,
                         bool required) const {
    matvar_t* f = field(parent, parent_path, name, required);
    if (f) require_struct(f, parent_path + "." + name);
    return f;
  }

  static std::vector<std::string> field_names(const matvar_t* s) {
    std::vector<std::string> out;
    const unsigned n = matio().VarGetNumberOfFields(const_cast<matvar_t*>(s));
    char* const* names = matio().VarGetStructFieldnames(s);
    for (unsigned i = 0; names && i < n; ++i)
      if (names[i]) out.emplace_back(names[i]);
    return out;
  }

  /// A real double array of rows x cols (column-major in the file); throws naming `what` on any other class,
  /// shape or size. rows/cols of -1 accept any (>= 1) extent.
  Eigen::MatrixXd doubles(const matvar_t* v, const std::string& field_path, const std::string& what, long rows,
                          long cols) const {
    const bool is_double = v->class_type == MAT_C_DOUBLE && !v->isComplex;
    const bool rank2 = v->rank == 2 && v->dims != nullptr;
    const long r = rank2 ? static_cast<long>(v->dims[0]) : -1;
    const long c = rank2 ? static_cast<long>(v->dims[1]) : -1;
    const bool shape_ok = rank2 && r >= 1 && c >= 1 && (rows < 0 || r == rows) && (cols < 0 || c == cols);
    if (!is_double || !shape_ok) fail(field_path, fmt::format("expected {}, found {}", what, found_text(v)));
    const std::size_t n = static_cast<std::size_t>(r) * static_cast<std::size_t>(c);
    if (v->data == nullptr || v->data_type != MAT_T_DOUBLE || v->data_size != static_cast<int>(sizeof(double)) ||
        v->nbytes < n * sizeof(double))
      fail(field_path,
           fmt::format("{} double array holds no readable double data (file truncated or damaged?)", dims_text(v)));
    Eigen::MatrixXd m(r, c);
    std::memcpy(m.data(), v->data, n * sizeof(double));  // both column-major
    return m;
  }

  const std::string& display() const { return display_; }

 private:
  static std::uint64_t saturating_mul(std::uint64_t a, std::uint64_t b) {
    return (a != 0 && b > std::numeric_limits<std::uint64_t>::max() / a) ? std::numeric_limits<std::uint64_t>::max()
                                                                         : a * b;
  }
  /// Bytes of data a variable's header declares (structs: the sum over their fields), saturating. `budget` counts
  /// the struct fields still to visit over the whole tree: nested struct arrays multiply (a 4 KB fuzzed file kept the
  /// walk busy for minutes with 2^20 fields per level), and a tree of more than kMaxStructFields is refused as huge.
  static std::uint64_t declared_bytes(matvar_t* v, int depth, std::uint64_t& budget) {
    constexpr std::uint64_t kHuge = std::numeric_limits<std::uint64_t>::max();
    if (v == nullptr) return 0;
    if (depth > kMaxNesting || v->rank < 0 || (v->rank > 0 && v->dims == nullptr)) return kHuge;
    std::uint64_t numel = 1;
    for (int i = 0; i < v->rank; ++i) numel = saturating_mul(numel, v->dims[i]);
    if (v->class_type == MAT_C_STRUCT) {
      const unsigned fields = matio().VarGetNumberOfFields(v);
      if (fields == 0) return 0;  // no data, however many elements (the walk below would loop over them all)
      const std::uint64_t here = saturating_mul(numel, fields);
      if (here > budget) return kHuge;
      budget -= here;
      std::uint64_t total = 0;
      for (std::uint64_t e = 0; e < numel; ++e)
        for (unsigned f = 0; f < fields; ++f) {
          const std::uint64_t b = declared_bytes(matio().VarGetStructFieldByIndex(v, f, e), depth + 1, budget);
          total = b > kHuge - total ? kHuge : total + b;
        }
      return total;
    }
    const std::uint64_t element = std::max<std::uint64_t>(1, matio().SizeOfClass(v->class_type));
    return saturating_mul(saturating_mul(numel, element), v->isComplex ? 2 : 1);
  }

  static bool has_field(const matvar_t* s, const std::string& name) {
    for (const std::string& f : field_names(s))
      if (f == name) return true;
    return false;
  }
  static std::string field_list(const matvar_t* s) {
    std::string list;
    for (const std::string& f : field_names(s)) list += (list.empty() ? "" : ", ") + f;
    return list.empty() ? "no fields" : list;
  }
  std::vector<std::string> variable_names() const {
    std::vector<std::string> names;
    MatFile again(matio().Open(path_.string().c_str(), MAT_ACC_RDONLY));
    if (!again) return names;
    for (int guard = 0; guard < 4096; ++guard) {
      MatVar info(matio().VarReadNextInfo(again.get()));
      if (!info) break;
      if (info->name) names.emplace_back(info->name);
    }
    g_last_matio_message.clear();
    return names;
  }

  std::string display_;
  fs::path path_;
  std::uint64_t file_size_ = 0;
  MatFile mat_;
};

std::string display_of(const fs::path& path, const std::string& display_name) {
  return display_name.empty() ? path.filename().string() : display_name;
}

Eigen::VectorXd column_vector(const MatReader& r, matvar_t* parent, const std::string& parent_path,
                              const std::string& name) {
  matvar_t* f = r.field(parent, parent_path, name, true);
  return r.doubles(f, parent_path + "." + name, "a double N x 1 vector", -1, 1).col(0);
}

void require_finite(const MatReader& r, const Eigen::Ref<const Eigen::MatrixXd>& m, const std::string& field_path,
                    const std::string& why) {
  for (Eigen::Index j = 0; j < m.cols(); ++j)
    for (Eigen::Index i = 0; i < m.rows(); ++i)
      if (!std::isfinite(m(i, j)))
        r.fail(field_path, fmt::format("row {}{}: expected a finite number, found {}{}", i + 1,
                                       m.cols() > 1 ? fmt::format(" column {}", j + 1) : std::string(), m(i, j), why));
}

Is2bImu read_imu(const MatReader& r, matvar_t* imu, const std::string& bone, bool fs_required) {
  const std::string path = "imu." + bone;
  matvar_t* b = r.struct_field(imu, "imu", bone, true);
  Is2bImu out;
  Eigen::VectorXd channels[6];
  const char* names[6] = {"Gyr_X", "Gyr_Y", "Gyr_Z", "Acc_X", "Acc_Y", "Acc_Z"};
  for (int k = 0; k < 6; ++k) {
    channels[k] = column_vector(r, b, path, names[k]);
    require_finite(r, channels[k], path + "." + names[k], " (gaps are not allowed in IMU data)");
    if (channels[k].size() != channels[0].size())
      r.fail(path + "." + names[k], fmt::format("{} samples, but {}.{} has {}; the channels of one sensor must have "
                                                "the same length",
                                                channels[k].size(), path, names[0], channels[0].size()));
  }
  const Eigen::Index n = channels[0].size();
  out.gyr_rad_s.resize(n, 3);
  out.acc_m_s2.resize(n, 3);
  for (int c = 0; c < 3; ++c) {
    out.gyr_rad_s.col(c) = channels[c];
    out.acc_m_s2.col(c) = channels[3 + c];
  }
  out.fs_hz = kNaN;
  if (matvar_t* f = r.field(b, path, "fs", fs_required)) {
    const double fs_hz = r.doubles(f, path + ".fs", "a double scalar (sample rate, Hz)", 1, 1)(0, 0);
    if (!std::isfinite(fs_hz) || fs_hz <= 0.0)
      r.fail(path + ".fs", fmt::format("expected a positive sample rate in Hz, found {}", fs_hz));
    if (fs_hz < kMinPlausibleRate_hz || fs_hz > kMaxPlausibleRate_hz)
      r.fail(path + ".fs", fmt::format("{} Hz is not a plausible IMU sample rate (expected {} to {} Hz; the dataset's "
                                       "is 100): a sample period or another unit?",
                                       fs_hz, kMinPlausibleRate_hz, kMaxPlausibleRate_hz));
    out.fs_hz = fs_hz;
  }
  return out;
}

/// A trajectory N x 3 mm -> m; a row with any NaN becomes a gap in all three coordinates; inf is an error.
Series3 trajectory(const MatReader& r, matvar_t* f, const std::string& field_path) {
  const Eigen::MatrixXd mm = r.doubles(f, field_path, "a double N x 3 array (mm)", -1, 3);
  Series3 out(mm.rows(), 3);
  for (Eigen::Index i = 0; i < mm.rows(); ++i) {
    bool gap = false;
    for (int c = 0; c < 3; ++c) {
      if (std::isinf(mm(i, c)))
        r.fail(field_path, fmt::format("row {}: expected a finite number or NaN (a gap), found {}", i + 1, mm(i, c)));
      gap = gap || std::isnan(mm(i, c));
    }
    for (int c = 0; c < 3; ++c) out(i, c) = gap ? kNaN : kMPerMm * mm(i, c);
  }
  return out;
}

/// O<k> field names in order; O1, O2, O3 are required.
std::vector<std::string> marker_fields(const MatReader& r, matvar_t* o, const std::string& path) {
  std::vector<std::pair<int, std::string>> found;
  for (const std::string& f : MatReader::field_names(o)) {
    if (f.size() < 2 || f[0] != 'O' || f.size() > 4) continue;
    if (!std::all_of(f.begin() + 1, f.end(), [](char ch) { return ch >= '0' && ch <= '9'; })) continue;
    found.emplace_back(std::stoi(f.substr(1)), f);
  }
  std::sort(found.begin(), found.end());
  for (int k = 1; k <= 3; ++k) (void)r.field(o, path, "O" + std::to_string(k), true);
  std::vector<std::string> names;
  for (std::size_t i = 0; i < found.size(); ++i) {
    if (found[i].first != static_cast<int>(i) + 1)
      r.fail(path, fmt::format("pin markers must be numbered O1, O2, ... without holes, found {} after O{}",
                               found[i].second, i));
    names.push_back(found[i].second);
  }
  return names;
}

Is2bBoneTrajectories read_traj(const MatReader& r, matvar_t* traj, const std::string& bone) {
  const std::string path = "traj." + bone;
  matvar_t* b = r.struct_field(traj, "traj", bone, true);
  matvar_t* o = r.struct_field(b, path, "o", true);
  Is2bBoneTrajectories out;
  for (const std::string& name : marker_fields(r, o, path + ".o"))
    out.markers.push_back({name, trajectory(r, r.field(o, path + ".o", name, true), path + ".o." + name)});
  if (matvar_t* a = r.struct_field(b, path, "a", false))
    for (const std::string& name : MatReader::field_names(a))
      out.landmarks.push_back({name, trajectory(r, r.field(a, path + ".a", name, true), path + ".a." + name)});
  for (const auto* list : {&out.markers, &out.landmarks})
    for (const Is2bTrajectory& t : *list)
      if (t.position_m.rows() != out.markers[0].position_m.rows())
        r.fail(path + (list == &out.markers ? ".o." : ".a.") + t.name,
               fmt::format("{} samples, but {}.o.O1 has {}; the optical trajectories must have one length",
                           t.position_m.rows(), path, out.markers[0].position_m.rows()));
  return out;
}

Is2bKinematics read_kin(const MatReader& r, matvar_t* kin) {
  Is2bKinematics out;
  out.flexion_deg = column_vector(r, kin, "kin", "flexion_dh");
  out.rotation_deg = column_vector(r, kin, "kin", "rotation");
  if (r.field(kin, "kin", "abduction", false)) {
    out.abduction_deg = column_vector(r, kin, "kin", "abduction");
    out.third_angle_field = "abduction";
  } else if (r.field(kin, "kin", "adduction", false)) {
    out.abduction_deg = -column_vector(r, kin, "kin", "adduction");
    out.third_angle_field = "adduction";
  } else {
    (void)r.field(kin, "kin", "abduction", true);  // the message names the missing field
  }
  const std::pair<const Eigen::VectorXd*, const char*> angles[] = {
      {&out.flexion_deg, "flexion_dh"}, {&out.rotation_deg, "rotation"}, {&out.abduction_deg, nullptr}};
  for (const auto& [v, name] : angles) {
    const std::string field_path = std::string("kin.") + (name ? name : out.third_angle_field.c_str());
    for (Eigen::Index i = 0; i < v->size(); ++i)
      if (std::isinf((*v)[i]))
        r.fail(field_path,
               fmt::format("row {}: expected a finite angle or NaN (not available), found {}", i + 1, (*v)[i]));
    if (v->size() != out.flexion_deg.size())
      r.fail(field_path, fmt::format("{} samples, but kin.flexion_dh has {}", v->size(), out.flexion_deg.size()));
  }
  return out;
}

Eigen::Vector3d ct_point(const MatReader& r, matvar_t* f, const std::string& field_path) {
  // A vector of 3 or more elements, first three used (the companion script indexes (1:3)).
  const Eigen::MatrixXd m = r.doubles(f, field_path, "a double vector of 3 or more elements (mm)", -1, -1);
  if ((m.rows() != 1 && m.cols() != 1) || m.size() < 3)
    r.fail(field_path,
           fmt::format("expected a double vector of 3 or more elements (mm), found {} x {}", m.rows(), m.cols()));
  const Eigen::Vector3d mm(m.data()[0], m.data()[1], m.data()[2]);
  require_finite(r, mm, field_path, "");
  return kMPerMm * mm;
}

Is2bCtBone read_ct_bone(const MatReader& r, matvar_t* ct, const std::string& bone) {
  const std::string path = "CT." + bone;
  matvar_t* b = r.struct_field(ct, "CT", bone, true);
  Is2bCtBone out;
  matvar_t* a = r.struct_field(b, path, "a", true);
  for (const std::string& name : MatReader::field_names(a))
    out.landmarks.push_back({name, ct_point(r, r.field(a, path + ".a", name, true), path + ".a." + name)});
  matvar_t* o = r.struct_field(b, path, "o", true);
  for (const std::string& name : marker_fields(r, o, path + ".o"))
    out.markers.push_back({name, ct_point(r, r.field(o, path + ".o", name, true), path + ".o." + name)});
  return out;
}

// ---- writing ----

MatVar double_var(const std::string& name, const Eigen::MatrixXd& m) {
  std::size_t dims[2] = {static_cast<std::size_t>(m.rows()), static_cast<std::size_t>(m.cols())};
  Eigen::MatrixXd copy = m;  // column-major, as MATLAB
  MatVar v(matio().VarCreate(name.c_str(), MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, copy.data(), 0));
  if (!v) throw RuntimeFailure(fmt::format("libmatio cannot create the variable {}{}", name, matio_detail()));
  return v;
}

using Fields = std::vector<std::pair<std::string, MatVar>>;

MatVar struct_var(const std::string& name, Fields fields) {
  std::vector<const char*> names;
  for (const auto& f : fields) names.push_back(f.first.c_str());
  names.push_back(nullptr);
  const std::size_t dims[2] = {1, 1};
  MatVar s(matio().VarCreateStruct2(name.c_str(), 2, dims, names.data()));
  if (!s) throw RuntimeFailure(fmt::format("libmatio cannot create the struct {}{}", name, matio_detail()));
  for (auto& [field_name, value] : fields) {
    matvar_t* old = matio().VarSetStructFieldByName(s.get(), field_name.c_str(), 0, value.release());
    if (old) matio().VarFree(old);
  }
  return s;
}

Eigen::MatrixXd mm_of(const Series3& m) {
  return Eigen::MatrixXd(m) * kMmPerM;
}

class MatWriter {
 public:
  MatWriter(const fs::path& path, MatVersion version) : path_(path) {
    (void)matio();
    std::error_code ec;
    fs::remove(path, ec);
    const mat_ft ft = version == MatVersion::mat73 ? MAT_FT_MAT73 : MAT_FT_MAT5;
    mat_.reset(matio().CreateVer(path.string().c_str(), nullptr, ft));
    if (!mat_) throw RuntimeFailure(fmt::format("{}: cannot create MAT file{}", path.string(), matio_detail()));
  }
  void write(MatVar v) {
    if (matio().VarWrite(mat_.get(), v.get(), MAT_COMPRESSION_NONE) != 0)
      throw RuntimeFailure(fmt::format("{}: cannot write {}{}", path_.string(), v->name, matio_detail()));
  }
  void close() {
    if (matio().Close(mat_.release()) != 0) throw RuntimeFailure(fmt::format("{}: cannot close", path_.string()));
  }

 private:
  fs::path path_;
  MatFile mat_;
};

Fields imu_fields(const Is2bImu& imu) {
  Fields f;
  const char* names[6] = {"Gyr_X", "Gyr_Y", "Gyr_Z", "Acc_X", "Acc_Y", "Acc_Z"};
  for (int c = 0; c < 3; ++c) f.emplace_back(names[c], double_var(names[c], imu.gyr_rad_s.col(c)));
  for (int c = 0; c < 3; ++c) f.emplace_back(names[3 + c], double_var(names[3 + c], imu.acc_m_s2.col(c)));
  if (std::isfinite(imu.fs_hz)) f.emplace_back("fs", double_var("fs", Eigen::MatrixXd::Constant(1, 1, imu.fs_hz)));
  return f;
}

Fields traj_fields(const Is2bBoneTrajectories& t) {
  Fields o, a;
  for (const Is2bTrajectory& m : t.markers) o.emplace_back(m.name, double_var(m.name, mm_of(m.position_m)));
  for (const Is2bTrajectory& m : t.landmarks) a.emplace_back(m.name, double_var(m.name, mm_of(m.position_m)));
  Fields f;
  f.emplace_back("o", struct_var("o", std::move(o)));
  f.emplace_back("a", struct_var("a", std::move(a)));
  return f;
}

Fields ct_bone_fields(const Is2bCtBone& b) {
  Fields o, a;
  auto row = [](const Eigen::Vector3d& p_m) { return Eigen::MatrixXd(p_m.transpose() * kMmPerM); };
  for (const NamedPoint& p : b.markers) o.emplace_back(p.name, double_var(p.name, row(p.position_in_ct)));
  for (const NamedPoint& p : b.landmarks) a.emplace_back(p.name, double_var(p.name, row(p.position_in_ct)));
  Fields f;
  f.emplace_back("o", struct_var("o", std::move(o)));
  f.emplace_back("a", struct_var("a", std::move(a)));
  return f;
}

}  // namespace

void Is2bOptions::validate() const {
  require(max_length_mismatch >= 0, "Is2bOptions.max_length_mismatch must be >= 0");
}

Is2bTrialName parse_is2b_trial_name(const std::string& file_name) {
  const std::string base = fs::path(file_name).filename().string();
  std::string stem = base;
  if (stem.size() > 4 && stem.compare(stem.size() - 4, 4, ".mat") == 0) stem.resize(stem.size() - 4);
  const std::string expected =
      "expected a trial name <plane>_<duration>_<excitation>_<rom>.mat, e.g. V_30_s_110.mat "
      "(plane V|H|M, duration in whole seconds, excitation s|f|m, range of motion in whole degrees)";
  auto refuse = [&](const std::string& why) -> Is2bTrialName {
    throw InputError(base, 0, fmt::format("not an IS2B trial name: {}; {}", why, expected));
  };
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= stem.size(); ++i)
    if (i == stem.size() || stem[i] == '_') {
      parts.push_back(stem.substr(start, i - start));
      start = i + 1;
    }
  if (parts.size() != 4) return refuse(fmt::format("{} '_'-separated parts, expected 4", parts.size()));
  if (parts[1] == "Fun") return refuse("a functional-movement trial (<plane>_Fun_...), not a plane-movement trial");
  Is2bTrialName n;
  n.stem = stem;
  if (parts[0] == "V")
    n.plane = MovementPlane::vertical;
  else if (parts[0] == "H")
    n.plane = MovementPlane::horizontal;
  else if (parts[0] == "M")
    n.plane = MovementPlane::mixed;
  else
    return refuse(fmt::format("plane '{}' is not V, H or M", parts[0]));
  if (parts[2] == "s")
    n.excitation = Excitation::slow;
  else if (parts[2] == "f")
    n.excitation = Excitation::fast;
  else if (parts[2] == "m")
    n.excitation = Excitation::mixed;
  else
    return refuse(fmt::format("excitation '{}' is not s, f or m", parts[2]));
  auto whole = [&](const std::string& text, const char* what, int lo, int hi) {
    const bool digits = !text.empty() && text.size() <= 5 &&
                        std::all_of(text.begin(), text.end(), [](char c) { return c >= '0' && c <= '9'; }) &&
                        text[0] != '0';
    const int v = digits ? std::stoi(text) : -1;
    if (!digits || v < lo || v > hi)
      refuse(fmt::format("{} '{}' is not a whole number from {} to {}", what, text, lo, hi));
    return v;
  };
  n.duration_s = whole(parts[1], "duration", 1, 3600);
  n.rom_deg = whole(parts[3], "range of motion", 1, 179);
  return n;
}

std::string is2b_trial_stem(MovementPlane plane, int duration_s, Excitation excitation, int rom_deg) {
  const char p = plane == MovementPlane::vertical ? 'V' : plane == MovementPlane::horizontal ? 'H' : 'M';
  const char e = excitation == Excitation::slow ? 's' : excitation == Excitation::fast ? 'f' : 'm';
  return fmt::format("{}_{}_{}_{}", p, duration_s, e, rom_deg);
}

Is2bTrial read_is2b_trial(const fs::path& path, const Is2bOptions& options, const std::string& display_name) {
  options.validate();
  const std::string display = display_of(path, display_name);
  Is2bTrial t;
  t.source = display;
  try {
    t.name = parse_is2b_trial_name(path.filename().string());
  } catch (const InputError& e) {
    throw InputError(display, 0, e.message());
  }
  MatReader r(path, display);
  MatVar imu = r.read_struct("imu");
  MatVar traj = r.read_struct("traj");
  MatVar kin = r.read_struct("kin");
  t.femur_imu = read_imu(r, imu.get(), "femur", true);
  t.tibia_imu = read_imu(r, imu.get(), "tibia", false);
  t.sample_rate_hz = t.femur_imu.fs_hz;
  if (std::isfinite(t.tibia_imu.fs_hz) && t.tibia_imu.fs_hz != t.sample_rate_hz)
    r.fail("imu.tibia.fs", fmt::format("{} Hz differs from imu.femur.fs {} Hz; the sensors are synchronised",
                                       t.tibia_imu.fs_hz, t.sample_rate_hz));
  t.femur_traj = read_traj(r, traj.get(), "femur");
  t.tibia_traj = read_traj(r, traj.get(), "tibia");
  t.kin = read_kin(r, kin.get());

  const std::pair<long, const char*> lengths[] = {
      {static_cast<long>(t.femur_imu.gyr_rad_s.rows()), "imu.femur"},
      {static_cast<long>(t.tibia_imu.gyr_rad_s.rows()), "imu.tibia"},
      {static_cast<long>(t.femur_traj.markers[0].position_m.rows()), "traj.femur"},
      {static_cast<long>(t.tibia_traj.markers[0].position_m.rows()), "traj.tibia"},
      {static_cast<long>(t.kin.flexion_deg.size()), "kin"}};
  const auto by_length = [](const auto& a, const auto& b) { return a.first < b.first; };
  const auto* shortest = std::min_element(std::begin(lengths), std::end(lengths), by_length);  // first shortest
  const auto* longest = std::max_element(std::begin(lengths), std::end(lengths), by_length);   // first longest
  if (longest->first - shortest->first > options.max_length_mismatch)
    r.fail(longest->second, fmt::format("{} samples, but {} has {}: more than {} samples apart", longest->first,
                                        shortest->second, shortest->first, options.max_length_mismatch));
  t.samples = shortest->first;
  if (longest->first != shortest->first)
    t.warnings.push_back(fmt::format("streams differ in length ({} has {} samples, {} has {}); all truncated to {}",
                                     longest->second, longest->first, shortest->second, shortest->first, t.samples));
  const Eigen::Index n = t.samples;
  for (Is2bImu* sensor : {&t.femur_imu, &t.tibia_imu}) {
    sensor->gyr_rad_s.conservativeResize(n, 3);
    sensor->acc_m_s2.conservativeResize(n, 3);
  }
  for (Is2bBoneTrajectories* b : {&t.femur_traj, &t.tibia_traj})
    for (auto* list : {&b->markers, &b->landmarks})
      for (Is2bTrajectory& tr : *list) tr.position_m.conservativeResize(n, 3);
  for (Eigen::VectorXd* v : {&t.kin.flexion_deg, &t.kin.rotation_deg, &t.kin.abduction_deg}) v->conservativeResize(n);
  return t;
}

Is2bCt read_is2b_ct(const fs::path& path, const std::string& display_name) {
  const std::string display = display_of(path, display_name);
  MatReader r(path, display);
  MatVar ct = r.read_struct("CT");
  Is2bCt out;
  out.source = display;
  out.femur = read_ct_bone(r, ct.get(), "femur");
  out.tibia = read_ct_bone(r, ct.get(), "tibia");
  return out;
}

Is2bAlign read_is2b_align(const fs::path& path, const std::string& display_name) {
  const std::string display = display_of(path, display_name);
  MatReader r(path, display);
  MatVar align = r.read_struct("align");
  Is2bAlign out;
  out.source = display;
  for (const char* bone : {"femur", "tibia"}) {
    const std::string field_path = std::string("align.") + bone;
    const Eigen::MatrixXd m =
        r.doubles(r.field(align.get(), "align", bone, true), field_path, "a double quaternion of 4 elements", -1, -1);
    if ((m.rows() != 1 && m.cols() != 1) || m.size() != 4)
      r.fail(field_path, fmt::format("expected a double quaternion of 4 elements, found {} x {}", m.rows(), m.cols()));
    const Eigen::Vector4d q(m.data()[0], m.data()[1], m.data()[2], m.data()[3]);
    require_finite(r, q, field_path, "");
    if (std::abs(q.norm() - 1.0) > kQuaternionNormTol)
      r.fail(field_path, fmt::format("expected a unit quaternion (w, x, y, z), found norm {}", q.norm()));
    (std::string(bone) == "femur" ? out.femur_wxyz : out.tibia_wxyz) = q;
  }
  return out;
}

bool mat73_supported() {
  static const bool supported = [] {
    (void)matio();
    const fs::path probe = fs::temp_directory_path() / fmt::format("imualign-mat73-probe-{}.mat", ::getpid());
    mat_t* m = matio().CreateVer(probe.string().c_str(), nullptr, MAT_FT_MAT73);
    const bool ok = m != nullptr;
    if (m) matio().Close(m);
    std::error_code ec;
    fs::remove(probe, ec);
    g_last_matio_message.clear();
    return ok;
  }();
  return supported;
}

void write_is2b_trial(const fs::path& path, const Is2bTrial& trial, const Is2bKinFrames* frames, MatVersion version) {
  MatWriter w(path, version);
  Fields imu;
  imu.emplace_back("femur", struct_var("femur", imu_fields(trial.femur_imu)));
  imu.emplace_back("tibia", struct_var("tibia", imu_fields(trial.tibia_imu)));
  w.write(struct_var("imu", std::move(imu)));
  Fields traj;
  traj.emplace_back("femur", struct_var("femur", traj_fields(trial.femur_traj)));
  traj.emplace_back("tibia", struct_var("tibia", traj_fields(trial.tibia_traj)));
  w.write(struct_var("traj", std::move(traj)));
  Fields kin;
  if (frames) {
    Fields femur, tibia;
    femur.emplace_back("I", double_var("I", frames->femur_i));
    femur.emplace_back("J", double_var("J", frames->femur_j));
    femur.emplace_back("K", double_var("K", frames->femur_k));
    tibia.emplace_back("i", double_var("i", frames->tibia_i));
    tibia.emplace_back("j", double_var("j", frames->tibia_j));
    tibia.emplace_back("k", double_var("k", frames->tibia_k));
    kin.emplace_back("femur", struct_var("femur", std::move(femur)));
    kin.emplace_back("tibia", struct_var("tibia", std::move(tibia)));
  }
  kin.emplace_back("flexion_dh", double_var("flexion_dh", trial.kin.flexion_deg));
  kin.emplace_back("rotation", double_var("rotation", trial.kin.rotation_deg));
  kin.emplace_back("abduction", double_var("abduction", trial.kin.abduction_deg));
  w.write(struct_var("kin", std::move(kin)));
  w.close();
}

void write_is2b_ct(const fs::path& path, const Is2bCt& ct, MatVersion version) {
  MatWriter w(path, version);
  Fields f;
  f.emplace_back("femur", struct_var("femur", ct_bone_fields(ct.femur)));
  f.emplace_back("tibia", struct_var("tibia", ct_bone_fields(ct.tibia)));
  w.write(struct_var("CT", std::move(f)));
  w.close();
}

void write_is2b_align(const fs::path& path, const Is2bAlign& align, MatVersion version) {
  MatWriter w(path, version);
  Fields f;
  f.emplace_back("femur", double_var("femur", Eigen::MatrixXd(align.femur_wxyz.transpose())));
  f.emplace_back("tibia", double_var("tibia", Eigen::MatrixXd(align.tibia_wxyz.transpose())));
  w.write(struct_var("align", std::move(f)));
  w.close();
}

}  // namespace imualign
