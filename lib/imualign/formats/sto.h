#pragma once
// Reader for OpenSim STO/MOT tables: the version-1 header (`name`, `version=1`, `nRows=`, `nColumns=`, `inDegrees=`),
// the old SIMM .mot header (`name`, `datacolumns N`, `datarows N`, `range a b`) and version 3 (`DataRate=`,
// `DataType=double|Vec3|Quaternion`, `version=3`, `OpenSimVersion=`), each closed by `endheader`, then a line of
// column labels starting with `time` and one row per time. Vec3/Quaternion cells hold comma-separated numbers inside
// the tab-separated fields.
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "imualign/formats/imu_table.h"

namespace imualign {

struct StoTable {
  std::string source;                                       ///< the file as named in messages
  std::string name;                                         ///< the first header line when it is a name ("Results")
  std::string header_form;                                  ///< "version 1", "version 3", "SIMM", "unversioned"
  std::vector<std::pair<std::string, std::string>> header;  ///< header key/values as written (trimmed)
  std::string data_type = "double";                         ///< DataType (version 3), else "double"
  int components = 1;                                       ///< numbers per cell: 1 (double), 3 (Vec3), 4 (Quaternion)
  bool in_degrees = false;                                  ///< inDegrees=yes (angles in degrees; not converted)
  double rate_hz = 0.0;                                     ///< DataRate, else (rows - 1) / time span; 0 when unknown
  std::string rate_source;                                  ///< "header", "time column" or ""
  Eigen::VectorXd time_s;                                   ///< the time column, one per row
  std::vector<std::string> columns;                         ///< labels after `time`, trimmed
  /// rows x (columns x components): component k of column c is column c * components + k; NaN where missing.
  Eigen::MatrixXd values;
  long labels_line = 0;               ///< line of the column labels (for later messages)
  std::vector<std::string> warnings;  ///< header counts that disagree with the data, ...

  long rows() const { return static_cast<long>(time_s.size()); }
  /// Index of a column label (not counting time), or -1.
  int column(std::string_view label) const;
};

/// Reads an STO/MOT table. Where nRows/nColumns/datarows/datacolumns or DataRate disagree with the data, the data
/// win and a warning says so. Throws InputError(file, line, ...) on broken input.
StoTable read_sto(const std::filesystem::path& path);
StoTable parse_sto(std::string_view text, const std::string& display_name);

/// The orientation column `column` of a DataType=Quaternion table as an ImuTable (orientation only, w x y z,
/// normalised, sign kept). Throws InputError naming the columns present when `column` is not there.
ImuTable read_sto_orientation(const std::filesystem::path& path, const std::string& column);
ImuTable sto_orientation(const StoTable& table, const std::string& column);

}  // namespace imualign
