#pragma once
// Which samples of a femur and a tibia IMU file are the same instants. Two files exported per sensor from one
// recording need not start or end together (an Xsens MT Manager export per sensor: a sensor that joined the
// recording later starts at a later packet). Where both files carry a sample counter that the sensors of one
// recording share (Xsens PacketCounter: the Awinda station and a synchronised MT Manager session give simultaneous
// samples of all sensors the same counter), the files are paired by it; otherwise sample i of one is sample i of the
// other, from the first samples. Either way the pair is cut to its common span.
#include <string>

#include "imualign/formats/imu_table.h"

namespace imualign {

struct ImuPairing {
  long femur_first = 0;  ///< the femur file's first sample of the common span (samples before it are dropped)
  long tibia_first = 0;  ///< the tibia file's first sample of the common span
  long samples = 0;      ///< samples in the common span (0: the files share none)
  /// "sample counter" (paired by the files' shared counter) or "first samples" (no shared counter in both files).
  std::string rule;
  long first_counter = -1;  ///< the counter of the span's first sample when paired by counter, else -1
  /// Samples of either file outside the common span (before it and after it), for messages.
  long femur_dropped = 0;
  long tibia_dropped = 0;
};

/// Pairs two recordings. By counter only when both files carry one of the same kind (same modulus); the counters'
/// difference is taken modulo that (a 16-bit counter wraps), as the shorter way round. Never throws: a pair with
/// no common sample has samples == 0, which the caller reports.
ImuPairing pair_imu_recordings(const ImuTable& femur, const ImuTable& tibia);

/// One line for messages and inventories, e.g. "paired by PacketCounter from PacketCounter = 472: 2474 common
/// samples; femur file drops 0 + 0, tibia file 0 + 31 samples (before + after)".
std::string describe(const ImuPairing& pairing, const ImuTable& femur);

/// The table's samples first .. first + count - 1: every channel and the orientation, and time_s as the file gave
/// it (so still counted from the file's own first sample); first_sample_counter moves with the first sample.
/// Throws std::out_of_range when the span is not inside the table.
ImuTable imu_samples(const ImuTable& table, long first, long count);

}  // namespace imualign
