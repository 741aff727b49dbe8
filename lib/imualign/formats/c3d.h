#pragma once
// C3D motion-capture files (C3D.org, "The C3D File Format User Guide") -> MarkerTable. Reads the header, the
// parameter section and the 3-D point data of all three processor types (Intel, DEC, SGI/MIPS) in 16-bit integer
// or 32-bit float storage; analog samples are skipped. Samples with a negative residual word are gaps (NaN).
#include <cstddef>
#include <filesystem>
#include <string>
#include <string_view>

#include "imualign/core/file_read.h"
#include "imualign/formats/marker_table.h"

namespace imualign {

struct C3dOptions {
  /// Largest file read into memory, bytes (default kMaxInputFileBytes, 1 GiB).
  std::size_t max_file_bytes = kMaxInputFileBytes;

  /// Throws InputError when an option is out of range.
  void validate() const;
};

/// Reads a C3D file; `display_name` names it in messages and MarkerTable::source (default: the path).
/// Throws InputError(file, 0, "byte N: ...") for a file that is not a readable C3D file.
MarkerTable read_c3d(const std::filesystem::path& path, const C3dOptions& options = {},
                     const std::string& display_name = {});

/// Parses the bytes of a whole C3D file. Never reads outside `bytes`; every malformed input throws InputError.
MarkerTable parse_c3d(std::string_view bytes, const std::string& display_name, const C3dOptions& options = {});

}  // namespace imualign
