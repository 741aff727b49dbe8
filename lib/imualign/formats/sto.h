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

/// |norm - 1| of an orientation quaternion read from a table: formats/imu_table.h, kQuaternionNormTolerance (OpenSim
/// prints 16 digits: ~1e-9).
inline constexpr double kStoQuaternionNormTolerance = kQuaternionNormTolerance;
/// A time step may deviate from a whole number of sample periods by this fraction of a period (printing and clock
/// jitter stay far below; half a period would make the count of dropped samples ambiguous).
inline constexpr double kStoStepJitterPeriods = 0.25;
/// Most NaN rows inserted for dropped samples per row read (the Xsens reader's limit): beyond it the time column is
/// not a sampled recording with gaps.
inline constexpr long kStoMaxInsertedPerRow = 4;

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
  std::vector<long> row_lines;        ///< the file line of each data row (for later messages)
  long labels_line = 0;               ///< line of the column labels (for later messages)
  std::vector<std::string> warnings;  ///< header counts that disagree with the data, ...

  long rows() const { return static_cast<long>(time_s.size()); }
  /// Index of a column label (not counting time), or -1.
  int column(std::string_view label) const;
};

/// Reads an STO/MOT table. Where nRows/nColumns/datarows/datacolumns or DataRate disagree with the data, the data
/// win and a warning says so. Throws InputError(file, line, ...) on broken input, among it a time column that does
/// not strictly increase (as OpenSim's TimeSeriesTable) and a Vec3/Quaternion cell with some components missing.
StoTable read_sto(const std::filesystem::path& path);
StoTable parse_sto(std::string_view text, const std::string& display_name);

/// The orientation column `column` of a DataType=Quaternion table as an ImuTable (orientation only, w x y z,
/// normalised, sign kept) on a uniform time base: a time step of k sample periods inserts k - 1 NaN rows
/// (dropped_samples); empty, NaN and all-zero cells are gaps, counted in a warning. Throws InputError naming the
/// file and line when `column` is not there (listing the columns present), when the table has no rows, when a
/// quaternion's norm is not 1 within kStoQuaternionNormTolerance (not a rotation: a wrong column or unit) and when
/// a time step is not a whole number of sample periods.
ImuTable read_sto_orientation(const std::filesystem::path& path, const std::string& column);
ImuTable sto_orientation(const StoTable& table, const std::string& column);

}  // namespace imualign
