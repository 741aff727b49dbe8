#pragma once
// Parameters of the digital cadaver phantom (see phantom.h); filled in by the simulation stage.
namespace imualign {
struct PhantomConfig {};
}  // namespace imualign
