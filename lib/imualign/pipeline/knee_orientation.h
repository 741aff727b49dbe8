#pragma once
// Whether a trial's optical knee angles are a knee's: the check of specimen.yaml's `side:` and condyle labels.
//
// A knee flexes one way and turns about its long axis by tens of degrees at most, so the Grood & Suntay angles of a
// tracked trial (the markers' poses through the CT landmarks' anatomical frames, geometry/joint_angles.h) show
// flexion as positive and an axial rotation far from half a turn. Two mistakes in specimen.yaml break this while
// every other check passes, and each flips the sign of an anatomical plane in every error: `side:` not the knee's
// (flexion runs negative: -113 to -2 deg on the sample study declared right), and one bone's medial and lateral
// condyle centres swapped (its frame turns half a turn about its long axis: axial rotation near 180 deg; the
// femur's also turns flexion negative).
#include <string>
#include <vector>

#include "imualign/core/study.h"

namespace imualign {

/// At least this many angle samples are judged (fewer: nothing to say).
constexpr std::size_t kKneeCheckMinFrames = 30;
/// The flexion is backwards when its 5th percentile lies further below 0 than its 95th lies above, over a range of
/// at least this (a hyperextension of a few degrees has less); degrees.
constexpr double kKneeCheckMinRange_deg = 20.0;
/// ... or when its median lies below minus this: a knee held flexed has no range to judge, and no knee hyperextends
/// this far (10-20 deg in the laxest); degrees.
constexpr double kKneeCheckMaxHyperextension_deg = 30.0;
/// The frames are turned half a turn when the median axial rotation exceeds this either way (the sample study: -2
/// to 7 deg); degrees.
constexpr double kKneeCheckMaxRotation_deg = 90.0;

/// The problem with a trial's flexion and internal rotation samples (degrees, Grood & Suntay, clinical signs), with
/// the figures and the landmarks or `side:` to check; "" when they are a knee's or there are fewer than
/// kKneeCheckMinFrames samples. Throws std::invalid_argument when the two series differ in length.
std::string knee_orientation_problem(const std::vector<double>& flexion_deg,
                                     const std::vector<double>& internal_rotation_deg, Side side);

}  // namespace imualign
