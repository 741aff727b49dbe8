#pragma once
// Ground truth of a phantom study (see phantom.h); filled in by the simulation stage.
namespace imualign {
struct PhantomTruth {};
}  // namespace imualign
