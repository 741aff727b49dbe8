// Pairing a femur and a tibia IMU file: by their shared sample counter (an Xsens export per sensor of one recording
// need not start at the same packet), with the 16-bit counter's wrap, else from the first samples.
#include <gtest/gtest.h>

#include <stdexcept>

#include "imualign/formats/imu_pairing.h"
#include "imualign/formats/xsens.h"
#include "support/real_data.h"

namespace imualign {
namespace {

constexpr long kPacketCounterModulus = 65536;

/// A table of n samples whose gyroscope x holds the sample's counter value (so a pairing can be checked by value),
/// with a counter from `first_counter` (-1: none).
ImuTable table(long n, long first_counter) {
  ImuTable t;
  t.source = "t.txt";
  t.rate_hz = 100.0;
  t.time_s.resize(n);
  t.gyr_rad_s.setZero(n, 3);
  t.acc_m_s2.setZero(n, 3);
  for (long i = 0; i < n; ++i) {
    t.time_s(i) = static_cast<double>(i) / t.rate_hz;
    t.gyr_rad_s(i, 0) = first_counter >= 0 ? static_cast<double>((first_counter + i) % kPacketCounterModulus) : i;
    t.global_from_sensor.emplace_back(Eigen::AngleAxisd(0.001 * static_cast<double>(i), Eigen::Vector3d::UnitZ()));
  }
  if (first_counter >= 0) {
    t.first_sample_counter = first_counter;
    t.sample_counter_modulus = kPacketCounterModulus;
    t.sample_counter_name = "PacketCounter";
  }
  return t;
}

/// Every kept sample of the femur and the tibia has the same counter value.
void expect_same_instants(const ImuTable& femur, const ImuTable& tibia, const ImuPairing& p) {
  const ImuTable f = imu_samples(femur, p.femur_first, p.samples);
  const ImuTable t = imu_samples(tibia, p.tibia_first, p.samples);
  ASSERT_EQ(f.samples(), p.samples);
  ASSERT_EQ(t.samples(), p.samples);
  for (long i = 0; i < p.samples; ++i) ASSERT_EQ(f.gyr_rad_s(i, 0), t.gyr_rad_s(i, 0)) << "sample " << i;
  EXPECT_EQ(f.first_sample_counter, p.first_counter);
  EXPECT_EQ(t.first_sample_counter, p.first_counter);
}

TEST(ImuPairing, SameFirstPacketKeepsTheShorterLength) {
  const ImuTable femur = table(2474, 472), tibia = table(2505, 472);  // the OpenSense walk's two files
  const ImuPairing p = pair_imu_recordings(femur, tibia);
  EXPECT_EQ(p.rule, "sample counter");
  EXPECT_EQ(p.femur_first, 0);
  EXPECT_EQ(p.tibia_first, 0);
  EXPECT_EQ(p.samples, 2474);
  EXPECT_EQ(p.femur_dropped, 0);
  EXPECT_EQ(p.tibia_dropped, 31);
  EXPECT_EQ(p.first_counter, 472);
  expect_same_instants(femur, tibia, p);
}

TEST(ImuPairing, ALaterTibiaDropsTheFemursFirstSamples) {
  const ImuTable femur = table(1000, 100), tibia = table(1000, 137);
  const ImuPairing p = pair_imu_recordings(femur, tibia);
  EXPECT_EQ(p.femur_first, 37);
  EXPECT_EQ(p.tibia_first, 0);
  EXPECT_EQ(p.samples, 963);
  EXPECT_EQ(p.femur_dropped, 37);
  EXPECT_EQ(p.tibia_dropped, 37);
  expect_same_instants(femur, tibia, p);
  EXPECT_NE(describe(p, femur).find("paired by PacketCounter from PacketCounter = 137: 963 common samples"),
            std::string::npos)
      << describe(p, femur);
}

TEST(ImuPairing, ALaterFemurDropsTheTibiasFirstSamples) {
  const ImuTable femur = table(500, 250), tibia = table(800, 200);
  const ImuPairing p = pair_imu_recordings(femur, tibia);
  EXPECT_EQ(p.femur_first, 0);
  EXPECT_EQ(p.tibia_first, 50);
  EXPECT_EQ(p.samples, 500);
  expect_same_instants(femur, tibia, p);
}

TEST(ImuPairing, TheCounterWrapsAt65536) {
  // The femur starts 40 packets before the wrap, the tibia 10 packets after it: the tibia is 50 samples later.
  const ImuTable femur = table(300, kPacketCounterModulus - 40), tibia = table(300, 10);
  const ImuPairing p = pair_imu_recordings(femur, tibia);
  EXPECT_EQ(p.femur_first, 50);
  EXPECT_EQ(p.tibia_first, 0);
  EXPECT_EQ(p.samples, 250);
  EXPECT_EQ(p.first_counter, 10);
  expect_same_instants(femur, tibia, p);
  // And the other way round: the tibia before the wrap, the femur after it.
  const ImuPairing q = pair_imu_recordings(tibia, femur);
  EXPECT_EQ(q.femur_first, 0);
  EXPECT_EQ(q.tibia_first, 50);
  expect_same_instants(tibia, femur, q);
}

TEST(ImuPairing, FilesThatShareNoPacketHaveNoCommonSample) {
  const ImuPairing p = pair_imu_recordings(table(100, 1000), table(100, 1100));
  EXPECT_EQ(p.samples, 0);
  EXPECT_EQ(p.first_counter, -1);
  EXPECT_NE(describe(p, table(100, 1000)).find("share no PacketCounter value"), std::string::npos);
}

TEST(ImuPairing, WithoutACounterInBothTheFirstSamplesArePaired) {
  for (const auto& [femur, tibia] : {std::pair{table(400, -1), table(300, 50)}, std::pair{table(400, 7), table(300, -1)}}) {
    const ImuPairing p = pair_imu_recordings(femur, tibia);
    EXPECT_EQ(p.rule, "first samples");
    EXPECT_EQ(p.femur_first, 0);
    EXPECT_EQ(p.tibia_first, 0);
    EXPECT_EQ(p.samples, 300);
    EXPECT_EQ(p.femur_dropped, 100);
    EXPECT_EQ(p.first_counter, -1);
  }
}

TEST(ImuPairing, CountersOfDifferentKindsAreNotCompared) {
  ImuTable femur = table(400, 10), tibia = table(400, 20);
  tibia.sample_counter_name = "SampleCounter";
  EXPECT_EQ(pair_imu_recordings(femur, tibia).rule, "first samples");
}

TEST(ImuPairing, SlicingKeepsEveryChannelAndTheOrientationAndRefusesOutsideSpans) {
  ImuTable t = table(50, 65530);
  const ImuTable s = imu_samples(t, 10, 20);
  EXPECT_EQ(s.samples(), 20);
  EXPECT_EQ(s.time_s(0), t.time_s(10));  // the file's own time, not re-based
  EXPECT_EQ(s.gyr_rad_s(0, 0), 4.0);     // 65530 + 10 wraps to 4
  EXPECT_EQ(s.first_sample_counter, 4);
  EXPECT_EQ(s.acc_m_s2.rows(), 20);
  EXPECT_EQ(s.mag.rows(), 0);  // absent stays absent
  ASSERT_EQ(s.global_from_sensor.size(), 20u);
  EXPECT_TRUE(s.global_from_sensor[19].isApprox(t.global_from_sensor[29]));
  EXPECT_THROW(imu_samples(t, 40, 11), std::out_of_range);
  EXPECT_THROW(imu_samples(t, -1, 5), std::out_of_range);
}

TEST(ImuPairingReal, TheOpenSenseThighAndShankExportsShareTheirPacketsFrom472) {
  // ../shared/real-data/README.md: thigh packets 472-2945 (2474 samples), shank 472-2976 (2505), no dropped packets.
  IMUALIGN_REAL_DATA_OR_SKIP(thigh, "xsens/opensim-opensense-walk/MT_012005D6_009-001_00B4227C.txt");
  IMUALIGN_REAL_DATA_OR_SKIP(shank, "xsens/opensim-opensense-walk/MT_012005D6_009-001_00B4227D.txt");
  const ImuTable femur = read_xsens(thigh), tibia = read_xsens(shank);
  EXPECT_EQ(femur.first_sample_counter, 472);
  EXPECT_EQ(tibia.first_sample_counter, 472);
  const ImuPairing p = pair_imu_recordings(femur, tibia);
  EXPECT_EQ(p.rule, "sample counter");
  EXPECT_EQ(p.femur_first, 0);
  EXPECT_EQ(p.tibia_first, 0);
  EXPECT_EQ(p.samples, 2474);
  EXPECT_EQ(p.tibia_dropped, 31);  // packets 2946-2976
  // The shank export cut to start at its packet 572 pairs with the thigh's sample 100.
  const ImuTable late = imu_samples(tibia, 100, tibia.samples() - 100);
  const ImuPairing q = pair_imu_recordings(femur, late);
  EXPECT_EQ(q.femur_first, 100);
  EXPECT_EQ(q.tibia_first, 0);
  EXPECT_EQ(q.first_counter, 572);
  EXPECT_EQ(q.samples, 2374);
  EXPECT_EQ(q.femur_dropped, 100);
}

}  // namespace
}  // namespace imualign
