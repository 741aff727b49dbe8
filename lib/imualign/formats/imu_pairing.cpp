#include "imualign/formats/imu_pairing.h"

#include <fmt/format.h>

#include <algorithm>
#include <stdexcept>

namespace imualign {

ImuPairing pair_imu_recordings(const ImuTable& femur, const ImuTable& tibia) {
  ImuPairing p;
  const bool by_counter = femur.first_sample_counter >= 0 && tibia.first_sample_counter >= 0 &&
                          femur.sample_counter_modulus > 0 &&
                          femur.sample_counter_modulus == tibia.sample_counter_modulus &&
                          femur.sample_counter_name == tibia.sample_counter_name;
  if (by_counter) {
    // The tibia's first sample is the femur's sample d (d < 0: the tibia started earlier), the shorter way round
    // the counter's circle.
    const long m = femur.sample_counter_modulus;
    long d = ((tibia.first_sample_counter - femur.first_sample_counter) % m + m) % m;
    if (d >= m / 2) d -= m;
    p.rule = "sample counter";
    p.femur_first = std::max(0L, d);
    p.tibia_first = std::max(0L, -d);
  } else {
    p.rule = "first samples";
  }
  p.samples = std::max(0L, std::min(femur.samples() - p.femur_first, tibia.samples() - p.tibia_first));
  if (p.samples == 0) {
    // Nothing in common: say what was skipped as all of it.
    p.femur_dropped = femur.samples();
    p.tibia_dropped = tibia.samples();
  } else {
    p.femur_dropped = femur.samples() - p.samples;
    p.tibia_dropped = tibia.samples() - p.samples;
  }
  if (by_counter && p.samples > 0)
    p.first_counter = (femur.first_sample_counter + p.femur_first) % femur.sample_counter_modulus;
  return p;
}

std::string describe(const ImuPairing& p, const ImuTable& femur) {
  const long femur_after = p.femur_dropped - (p.samples > 0 ? p.femur_first : 0);
  const long tibia_after = p.tibia_dropped - (p.samples > 0 ? p.tibia_first : 0);
  const std::string drops = fmt::format("femur file drops {} + {}, tibia file {} + {} samples (before + after)",
                                        p.samples > 0 ? p.femur_first : 0, femur_after,
                                        p.samples > 0 ? p.tibia_first : 0, tibia_after);
  if (p.rule == "sample counter")
    return p.samples > 0 ? fmt::format("paired by {} from {} = {}: {} common samples; {}", femur.sample_counter_name,
                                       femur.sample_counter_name, p.first_counter, p.samples, drops)
                         : fmt::format("paired by {}: the files share no {} value", femur.sample_counter_name,
                                       femur.sample_counter_name);
  return fmt::format("paired from the files' first samples (no sample counter in both): {} common samples; {}",
                     p.samples, drops);
}

ImuTable imu_samples(const ImuTable& table, long first, long count) {
  if (first < 0 || count < 0 || first + count > table.samples())
    throw std::out_of_range(fmt::format("imu_samples: {} samples from {} of a table of {}", count, first,
                                        table.samples()));
  ImuTable out = table;
  out.time_s = table.time_s.segment(first, count);
  const auto rows = [&](const Series3& s) -> Series3 {
    // An absent channel has zero rows and stays absent.
    return s.rows() == 0 ? Series3() : Series3(s.middleRows(first, count));
  };
  out.gyr_rad_s = rows(table.gyr_rad_s);
  out.acc_m_s2 = rows(table.acc_m_s2);
  out.mag = rows(table.mag);
  if (!table.global_from_sensor.empty())
    out.global_from_sensor.assign(table.global_from_sensor.begin() + first,
                                  table.global_from_sensor.begin() + first + count);
  if (table.first_sample_counter >= 0)
    out.first_sample_counter = (table.first_sample_counter + first) % table.sample_counter_modulus;
  return out;
}

}  // namespace imualign
