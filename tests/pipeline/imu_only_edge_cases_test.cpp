// estimate_imu_only on degenerate and broken inputs: empty and short recordings, mismatched series, non-finite and
// overflowing samples, sample rates and options at and beyond their limits. Each gives a clear exception naming
// the problem or a result whose fields say what happened; none a crash or a plausible axis from garbage.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "imualign/core/physical_limits.h"
#include "imualign/orientation/vqf_basic.h"
#include "imualign/pipeline/imu_only.h"
#include "imualign/simulation/phantom.h"
#include "support/matchers.h"

namespace imualign {
namespace {

constexpr double kRateHz = 100.0;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Pair {
  ImuRecording femur, tibia;
};

/// The noise-free pure hinge's first trial (3000 samples at 100 Hz), simulated once.
const Pair& hinge_pair() {
  static const Pair pair = [] {
    const PhantomStudy study = simulate_phantom(phantom_preset("hinge"), 4);
    return Pair{study.study.trials[0].imu_femur, study.study.trials[0].imu_tibia};
  }();
  return pair;
}

Pair first_rows(Eigen::Index n) {
  Pair p = hinge_pair();
  for (ImuRecording* r : {&p.femur, &p.tibia}) {
    r->time_s.conservativeResize(n);
    r->gyr_rad_s.conservativeResize(n, 3);
    r->acc_m_s2.conservativeResize(n, 3);
  }
  return p;
}

ImuOnlyOptions consecutive() {
  ImuOnlyOptions o;
  o.windows = ImuOnlyWindows::consecutive;
  return o;
}

/// The message of the exception (std::invalid_argument or InputError) that f throws; "" when it throws none.
template <class F>
std::string message_of(F&& f) {
  return testing::thrown_message(std::forward<F>(f));
}

bool any_finite(const std::vector<double>& v) {
  for (double x : v)
    if (std::isfinite(x)) return true;
  return false;
}

/// A dropped sample (NaN on one gyroscope) and a run of them: the windows fit on their finite rows, the flexion is
/// unknown at the dropped samples only, and the gyroscope-accelerometer cross-check still runs (its joint fit
/// leaves out the samples beside a gap, where the angular acceleration is unknown).
constexpr int kDroppedSample = 1234;
TEST(ImuOnlyEdgeCases, DroppedGyroscopeSamplesAreSkippedNotFatal) {
  Pair p = hinge_pair();
  p.femur.gyr_rad_s.row(kDroppedSample).setConstant(kNaN);
  for (int run : {0, 200}) {
    if (run > 0) p.tibia.gyr_rad_s.middleRows(600, run).setConstant(kNaN);
    ImuOnlyResult r;
    ASSERT_NO_THROW(r = estimate_imu_only(p.femur, p.tibia, kRateHz, consecutive())) << "run " << run;
    EXPECT_TRUE(r.hinge_norm().femur.found && r.hinge_norm().tibia.found);
    EXPECT_FALSE(r.sign_ambiguous);
    ASSERT_EQ(r.flexion_deg.size(), 3000u);
    EXPECT_FALSE(std::isfinite(r.flexion_deg[kDroppedSample]));
    EXPECT_TRUE(std::isfinite(r.flexion_deg[kDroppedSample + 1]));
    EXPECT_TRUE(r.fusion_note.empty()) << r.fusion_note;
    EXPECT_GT(r.fusion_windows, 0);
  }
}

/// flexion_deg has one entry per input sample (NaN where unknown) also when the path stops before the flexion:
/// too short for one window, no motion, no window at all.
TEST(ImuOnlyEdgeCases, FlexionHasOneEntryPerSampleWhenThePathStopsEarly) {
  for (Eigen::Index n : {Eigen::Index{0}, Eigen::Index{300}}) {
    const Pair p = first_rows(n);
    for (const ImuOnlyOptions& o : {consecutive(), ImuOnlyOptions{}}) {
      const ImuOnlyResult r = estimate_imu_only(p.femur, p.tibia, kRateHz, o);
      EXPECT_EQ(r.samples, n);
      EXPECT_TRUE(r.hinge_norm().windows.empty());
      EXPECT_FALSE(r.hinge_norm().femur.found);
      ASSERT_EQ(r.flexion_deg.size(), static_cast<std::size_t>(n));
      EXPECT_FALSE(any_finite(r.flexion_deg));
      EXPECT_EQ(r.fusion_note, "not computed: no consensus axes (no window ok for Eq. (2))");
    }
  }
  Pair still = hinge_pair();
  for (ImuRecording* r : {&still.femur, &still.tibia}) r->gyr_rad_s.setZero(), r->acc_m_s2.setZero();
  const ImuOnlyResult r = estimate_imu_only(still.femur, still.tibia, kRateHz, consecutive());
  EXPECT_EQ(r.windows_without_motion, 6);
  ASSERT_EQ(r.flexion_deg.size(), 3000u);
  EXPECT_FALSE(any_finite(r.flexion_deg));
}

/// Exactly one window's samples: one window, fitted, as in a longer recording.
TEST(ImuOnlyEdgeCases, ExactlyOneWindow) {
  const Pair p = first_rows(500);
  const ImuOnlyResult r = estimate_imu_only(p.femur, p.tibia, kRateHz, consecutive());
  ASSERT_EQ(r.hinge_norm().windows.size(), 1u);
  EXPECT_TRUE(r.hinge_norm().femur.found);
  EXPECT_EQ(r.flexion_deg.size(), 500u);
}

/// A sample rate whose still-period blocks (1 s) are longer than the recording: no still estimate, the stated
/// noise density, and no allocation of a block of 10^9 samples.
TEST(ImuOnlyEdgeCases, AHugeSampleRateDoesNotExhaustMemory) {
  for (double rate : {1e9, 1e300}) {
    ImuOnlyResult r;
    ASSERT_NO_THROW(r = estimate_imu_only(hinge_pair().femur, hinge_pair().tibia, rate, consecutive())) << rate;
    EXPECT_EQ(r.gyro_noise_source, "stated") << rate;
    EXPECT_EQ(r.flexion_deg.size(), 3000u);
  }
}

/// Sample rates that are no rate: refused with a message naming sample_rate_hz, also when the low-pass would
/// otherwise be blamed.
TEST(ImuOnlyEdgeCases, InvalidSampleRatesAreRefusedByName) {
  ImuOnlyOptions lowpass = consecutive();
  lowpass.lowpass_hz = 5.0;
  for (double rate : {0.0, -100.0, kNaN, kInf, -kInf})
    for (const ImuOnlyOptions& o : {consecutive(), lowpass}) {
      const std::string m =
          message_of([&] { (void)estimate_imu_only(hinge_pair().femur, hinge_pair().tibia, rate, o); });
      EXPECT_NE(m.find("sample_rate_hz"), std::string::npos) << rate << ": " << m;
    }
}

/// Mismatched series: refused, the message giving the lengths.
TEST(ImuOnlyEdgeCases, MismatchedSeriesAreRefusedWithTheirLengths) {
  Pair p = hinge_pair();
  p.tibia.acc_m_s2.resize(0, 3);  // accelerometer missing
  const std::string m = message_of([&] { (void)estimate_imu_only(p.femur, p.tibia, kRateHz, consecutive()); });
  EXPECT_NE(m.find("acc_m_s2 0"), std::string::npos) << m;
  Pair q = hinge_pair();
  q.femur.acc_m_s2.conservativeResize(2999, 3);
  EXPECT_THROW(estimate_imu_only(q.femur, q.tibia, kRateHz, consecutive()), std::invalid_argument);
  Pair shorter_tibia = first_rows(2000);
  EXPECT_THROW(estimate_imu_only(hinge_pair().femur, shorter_tibia.tibia, kRateHz, consecutive()),
               std::invalid_argument);
}

/// An ImuOnlyWindows value outside the enum is refused, not run as consecutive windows.
TEST(ImuOnlyEdgeCases, AnUnknownWindowPlacementIsRefused) {
  ImuOnlyOptions o = consecutive();
  o.windows = static_cast<ImuOnlyWindows>(7);
  const std::string m = message_of([&] { (void)estimate_imu_only(hinge_pair().femur, hinge_pair().tibia, kRateHz, o); });
  EXPECT_NE(m.find("windows"), std::string::npos) << m;
}

/// Options at and beyond their limits: refused with std::invalid_argument.
TEST(ImuOnlyEdgeCases, OptionsBeyondTheirLimitsAreRefused) {
  const auto refused = [](const ImuOnlyOptions& o) {
    EXPECT_THROW(estimate_imu_only(hinge_pair().femur, hinge_pair().tibia, kRateHz, o), std::invalid_argument);
  };
  for (int length : {0, 1, 9, -5}) {
    ImuOnlyOptions o = consecutive();
    o.window_length = length;
    refused(o);
  }
  for (double hz : {-1.0, 50.0, 60.0, kNaN, kInf}) {
    ImuOnlyOptions o = consecutive();
    o.lowpass_hz = hz;
    refused(o);
  }
  for (int order : {0, -1, 9, 1000}) {
    ImuOnlyOptions o = consecutive();
    o.lowpass_hz = 5.0;
    o.lowpass_order = order;
    refused(o);
  }
  for (int sign : {2, -2, 100}) {
    ImuOnlyOptions o = consecutive();
    o.tibia_sign = sign;
    refused(o);
    o = consecutive();
    o.flexion_sign = sign;
    refused(o);
  }
  for (const std::vector<int>& starts : std::vector<std::vector<int>>{
           {-1}, {2501}, {1000, 500}, {500, 500}, {std::numeric_limits<int>::max()}, {0, 2600}}) {
    ImuOnlyOptions o = consecutive();
    o.windows = ImuOnlyWindows::given;
    o.starts = starts;
    refused(o);
  }
}

/// A window length beyond the recording, and no given window: no window, no axis, said so.
TEST(ImuOnlyEdgeCases, NoWindowAtAllIsAResultNotACrash) {
  for (ImuOnlyWindows placement : {ImuOnlyWindows::consecutive, ImuOnlyWindows::active, ImuOnlyWindows::given}) {
    ImuOnlyOptions o;
    o.windows = placement;
    o.window_length = placement == ImuOnlyWindows::given ? 500 : std::numeric_limits<int>::max();
    const ImuOnlyResult r = estimate_imu_only(hinge_pair().femur, hinge_pair().tibia, kRateHz, o);
    EXPECT_TRUE(r.hinge_norm().windows.empty()) << to_string(placement);
    EXPECT_FALSE(r.hinge_norm().femur.found) << to_string(placement);
    EXPECT_FALSE(r.fusion_note.empty()) << to_string(placement);
  }
}

/// No accelerometer at all (all NaN): Eq. (2)'s axes come from the gyroscopes, but without 6D orientations there
/// is no relative orientation, so no flexion, and the tibia sign is said to be undetermined.
TEST(ImuOnlyEdgeCases, AllNaNAccelerometerGivesAxesButNoFlexion) {
  Pair p = hinge_pair();
  p.femur.acc_m_s2.setConstant(kNaN);
  const ImuOnlyResult r = estimate_imu_only(p.femur, p.tibia, kRateHz, consecutive());
  EXPECT_TRUE(r.hinge_norm().femur.found);
  EXPECT_TRUE(r.sign_ambiguous);
  EXPECT_EQ(r.sign_rule, "ambiguous");
  EXPECT_FALSE(any_finite(r.flexion_deg));
  EXPECT_TRUE(r.flexion_fusion_deg.empty());
  EXPECT_FALSE(r.fusion_note.empty());
}

/// An overflowing gyroscope sample (its square is infinite) is refused, naming the recording's series and sample.
TEST(ImuOnlyEdgeCases, AnOverflowingGyroscopeSampleIsRefused) {
  Pair p = hinge_pair();
  p.femur.gyr_rad_s.row(kDroppedSample).setConstant(1e300);
  const std::string m = message_of([&] { (void)estimate_imu_only(p.femur, p.tibia, kRateHz, consecutive()); });
  EXPECT_NE(m.find("femur.gyr_rad_s sample 1234 (0-based) has 1e+300 rad/s"), std::string::npos) << m;
}

/// A finite sample whose squared norm overflows, outside every window (so the hinge model never sees it): the
/// orientation filter refuses it, naming the sample, instead of continuing with NaN orientations marked valid (all
/// flexion after it was lost). The same for the accelerometer, which silently tilted the orientation by 144 deg
/// for the rest of the recording.
constexpr int kOverflowSample = 2000;
TEST(ImuOnlyEdgeCases, AnOverflowingSampleIsRefusedByTheOrientationFilter) {
  ImuOnlyOptions o = consecutive();
  o.windows = ImuOnlyWindows::given;
  o.starts = {0, 500, 1000};
  for (double big : {1e155, 1e300, 1.7e308})
    for (bool gyroscope : {true, false}) {
      Pair p = hinge_pair();
      (gyroscope ? p.femur.gyr_rad_s : p.femur.acc_m_s2).row(kOverflowSample).setConstant(big);
      const std::string direct = message_of(
          [&] { (void)estimate_orientation_vqf_basic(p.femur.gyr_rad_s, p.femur.acc_m_s2, kRateHz); });
      EXPECT_NE(direct.find("sample 2000"), std::string::npos) << big << " " << gyroscope << ": " << direct;
      EXPECT_THROW(estimate_imu_only(p.femur, p.tibia, kRateHz, o), std::invalid_argument) << big << " " << gyroscope;
    }
}

/// A reading no IMU records, passed straight to the library (the readers' limits never saw it): a 1e150 gyroscope
/// sample, whose square does not overflow, was fitted by Eq. (2) and integrated by the orientation filter, and the
/// flexion curve moved by up to 66 deg from the clean recording's with nothing said (100 rad/s: 71 deg; a 1e150
/// m/s^2 accelerometer sample: 342 deg, measured on this recording with the consecutive windows); +-Inf was read
/// as a gap.
/// Each is refused with std::invalid_argument naming the recording's series and the sample, for both bones and
/// both sensors; a sample at the physical limits themselves is a reading, and runs.
TEST(ImuOnlyEdgeCases, AReadingBeyondThePhysicalRangeIsRefusedByNameNotFitted) {
  struct Case {
    bool femur, gyroscope;
    double value;
    const char* named;
  };
  for (const Case& c : {Case{true, true, 1e150, "femur.gyr_rad_s sample 1234 (0-based) has 1e+150 rad/s"},
                        Case{false, true, -1e154, "tibia.gyr_rad_s sample 1234 (0-based) has -1e+154 rad/s"},
                        Case{true, true, kInf, "femur.gyr_rad_s sample 1234 (0-based) has inf rad/s"},
                        Case{false, true, 100.0, "tibia.gyr_rad_s sample 1234 (0-based) has 100 rad/s"},
                        Case{true, false, 1e150, "femur.acc_m_s2 sample 1234 (0-based) has 1e+150 m/s^2"},
                        Case{false, false, -kInf, "tibia.acc_m_s2 sample 1234 (0-based) has -inf m/s^2"}}) {
    SCOPED_TRACE(c.named);
    Pair p = hinge_pair();
    ImuRecording& r = c.femur ? p.femur : p.tibia;
    (c.gyroscope ? r.gyr_rad_s : r.acc_m_s2)(kDroppedSample, 1) = c.value;
    for (const ImuOnlyOptions& o : {consecutive(), ImuOnlyOptions{}}) {
      std::string m;
      try {
        (void)estimate_imu_only(p.femur, p.tibia, kRateHz, o);
      } catch (const std::invalid_argument& e) {
        m = e.what();
      }
      EXPECT_NE(m.find(c.named), std::string::npos) << m;
      EXPECT_NE(m.find("physical range"), std::string::npos) << m;
    }
  }
  Pair p = hinge_pair();
  p.femur.gyr_rad_s(kDroppedSample, 0) = kMaxGyroscope_rad_s;
  p.tibia.acc_m_s2(kDroppedSample, 2) = -kMaxAccelerometer_m_s2;
  EXPECT_NO_THROW(estimate_imu_only(p.femur, p.tibia, kRateHz, consecutive()));
}

/// An accelerometer gap (3 s of NaN on the tibia's) while the knee moves: the orientation filter carries the
/// orientation over it with the gyroscope, so the flexion after the gap is that of the clean recording; it used to
/// hold its state over the gap, missing the rotation in it, and the flexion after the gap was off by up to 14 deg
/// (4.2 deg RMSE) with nothing saying so. At the gap's samples themselves there is no 6D orientation: NaN.
constexpr Eigen::Index kGapStart = 700, kGapLength = 300;
/// After the gap the two differ only by how the accelerometer low-pass settles after it, and by the heading
/// average over windows that include the gap: measured 0.05 deg RMSE; bound with margin, far below the 4.2 deg.
constexpr double kAfterAccelerometerGapRmseDeg = 0.5;
TEST(ImuOnlyEdgeCases, AnAccelerometerGapDoesNotLoseTheRotationInIt) {
  const ImuOnlyResult clean = estimate_imu_only(hinge_pair().femur, hinge_pair().tibia, kRateHz, consecutive());
  Pair p = hinge_pair();
  p.tibia.acc_m_s2.middleRows(kGapStart, kGapLength).setConstant(kNaN);
  const ImuOnlyResult r = estimate_imu_only(p.femur, p.tibia, kRateHz, consecutive());
  ASSERT_TRUE(r.hinge_norm().femur.found);
  ASSERT_EQ(r.flexion_deg.size(), clean.flexion_deg.size());
  for (Eigen::Index k = kGapStart; k < kGapStart + kGapLength; ++k)
    EXPECT_FALSE(std::isfinite(r.flexion_deg[static_cast<std::size_t>(k)])) << k;
  double se = 0.0;
  int n = 0;
  for (std::size_t k = kGapStart + kGapLength; k < r.flexion_deg.size(); ++k) {
    ASSERT_TRUE(std::isfinite(r.flexion_deg[k])) << k;
    se += std::pow(r.flexion_deg[k] - clean.flexion_deg[k], 2);
    ++n;
  }
  EXPECT_LT(std::sqrt(se / n), kAfterAccelerometerGapRmseDeg);
  RecordProperty("after_gap_rmse_deg", std::to_string(std::sqrt(se / n)));
}

/// A sample rate so low that the orientation filter's accelerometer cut-off (0.075 Hz for tau_acc 3 s) lies above
/// fs/2: refused, and the message gives the sample rate, not only tau_acc_s.
TEST(ImuOnlyEdgeCases, ATinySampleRateIsRefusedWithTheRate) {
  const std::string m =
      message_of([&] { (void)estimate_imu_only(hinge_pair().femur, hinge_pair().tibia, 1e-3, consecutive()); });
  EXPECT_NE(m.find("sample rate 0.001 Hz"), std::string::npos) << m;
}

/// The off-axis residual of a sign that was not tried (tibia_sign given) or of none (no consensus axes) is NaN,
/// not 0, which would read as a perfect hinge fit of that sign (as sign_minor_excursion_deg is NaN there).
TEST(ImuOnlyEdgeCases, SignResidualsNotComputedAreNaN) {
  for (int sign : {1, -1}) {
    ImuOnlyOptions o = consecutive();
    o.tibia_sign = sign;
    const ImuOnlyResult r = estimate_imu_only(hinge_pair().femur, hinge_pair().tibia, kRateHz, o);
    EXPECT_EQ(r.sign_rule, "given");
    EXPECT_EQ(r.consensus_sign, sign);
    const int tried = sign > 0 ? 0 : 1;
    EXPECT_TRUE(std::isfinite(r.sign_residual_rad_s[tried])) << sign;
    EXPECT_TRUE(std::isnan(r.sign_residual_rad_s[1 - tried])) << sign << ": " << r.sign_residual_rad_s[1 - tried];
    EXPECT_TRUE(std::isnan(r.sign_minor_excursion_deg[1 - tried])) << sign;
  }
  Pair still = hinge_pair();
  for (ImuRecording* r : {&still.femur, &still.tibia}) r->gyr_rad_s.setZero();
  const ImuOnlyResult r = estimate_imu_only(still.femur, still.tibia, kRateHz, consecutive());
  EXPECT_TRUE(std::isnan(r.sign_residual_rad_s[0]) && std::isnan(r.sign_residual_rad_s[1]));
}

}  // namespace
}  // namespace imualign

