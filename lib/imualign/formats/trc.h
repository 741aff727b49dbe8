#pragma once
// Reader for OpenSim/Motion Analysis TRC marker files: the five header lines (PathFileType, keys, values, marker names,
// X1/Y1/Z1), then one row per frame (Frame#, Time, X Y Z per marker). Coordinates are converted to metres.
#include <filesystem>
#include <string>
#include <string_view>

#include "imualign/formats/marker_table.h"

namespace imualign {

/// Reads a TRC file. Blank or NaN coordinates and rows shorter than the header (missing trailing markers) are gaps.
/// Where NumFrames or DataRate disagree with the data rows, the data win and a warning says so.
/// Throws InputError(file, line, ...) on broken input.
MarkerTable read_trc(const std::filesystem::path& path);

/// The same on text in memory; `display_name` names the file in messages.
MarkerTable parse_trc(std::string_view text, const std::string& display_name);

}  // namespace imualign
