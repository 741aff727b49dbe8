#pragma once
// What an IMU file holds once read, for one sensor: time base, rate and channels in SI units. Every IMU reader
// (Xsens MT Manager, APDM, STO tables, the study CSV) returns this type. A channel the file does not have is empty
// (zero rows); a missing sample inside a channel (an empty field, NaN, a dropped packet) is a NaN row.
#include <Eigen/Core>
#include <string>
#include <utility>
#include <vector>

#include "imualign/core/series.h"

namespace imualign {

/// |norm - 1| of an orientation quaternion read from a file (STO, Xsens Quat_q0..q3, APDM Orientation S,X,Y,Z): a
/// unit quaternion printed with only 2 decimals is off by at most 4 x 0.005 = 0.02 (the exports print 6 to 16
/// digits: 1e-6 to 1e-9), so 0.05 accepts every printed rotation, and refuses four numbers of another meaning (a
/// norm of 2, 1e300) that normalising would silently turn into a rotation. An all-zero quaternion is a writer's
/// placeholder for a missing sample, read as a gap.
inline constexpr double kQuaternionNormTolerance = 0.05;

struct ImuTable {
  std::string source;                ///< the file as named in messages
  std::string format;                ///< "xsens", "apdm", "sto", "csv"
  std::string sensor;                ///< the sensor's name or id in the file ("" when the file holds one unnamed)
  double rate_hz = 0.0;              ///< sample rate; 0 when neither the file nor its time column gives one
  std::string rate_source;           ///< where rate_hz came from: "header", "time column", "SampleTimeFine", "option", ""
  Eigen::VectorXd time_s;            ///< one per sample (NaN where the file has no time for a sample)
  Series3 gyr_rad_s;                 ///< angular velocity in the sensor frame, rad/s; 0 rows when absent
  Series3 acc_m_s2;                  ///< specific force in the sensor frame, m/s^2 (gravity included); 0 rows when absent
  Series3 mag;                       ///< magnetometer as stored (unit in `info`); 0 rows when absent
  /// Orientation global_from_sensor per sample (w, x, y, z Hamilton, active); empty when absent, NaN where missing.
  std::vector<Eigen::Quaterniond> global_from_sensor;
  long dropped_samples = 0;          ///< samples inserted as NaN rows for dropped packets / missing counter values
  /// A sample counter that the sensors of one recording share (Xsens PacketCounter), at the first sample, counted
  /// modulo sample_counter_modulus; -1 when the file has none. Rows follow the counter one to one (a dropped packet
  /// is a NaN row), so sample i has counter (first_sample_counter + i) mod the modulus. formats/imu_pairing.h
  /// pairs two files by it.
  long first_sample_counter = -1;
  long sample_counter_modulus = 0;   ///< the counter's wrap (65536 for a 16-bit PacketCounter); 0 without a counter
  std::string sample_counter_name;   ///< the counter's name in the file, for messages ("PacketCounter")
  /// Format-specific facts for `imualign check FILE` (e.g. {"header", "MT Manager 2019+"}, {"delimiter", "tab"}).
  std::vector<std::pair<std::string, std::string>> info;
  std::vector<std::string> warnings;

  long samples() const { return static_cast<long>(time_s.size()); }
};

}  // namespace imualign
