#pragma once
// Reads results/windows.csv (the pipeline's per-window error table) into stats::WindowsTable.
// Required columns (by name; the pipeline writes them first, in this order, and more may follow):
//   trial,plane,excitation,rom_deg,window,start,model,axis,x,y,z,err_deg,err_transverse_deg,err_frontal_deg,
//   err_sagittal_deg,sensor_x,sensor_y,sensor_z,cost,iterations,converged
// Plane errors may be empty where they do not apply; `converged` is 0/1 or true/false.
#include <filesystem>
#include <string>
#include <string_view>

#include "imualign/stats/windows_table.h"

namespace imualign {

/// Parses CSV text; every problem is an InputError naming `file` and the 1-based line.
stats::WindowsTable parse_windows_table(std::string_view text, const std::string& file);

/// Reads a file; `display_name` (default: the path) names it in messages.
stats::WindowsTable read_windows_table(const std::filesystem::path& path, const std::string& display_name = {});

}  // namespace imualign
