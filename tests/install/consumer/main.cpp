// Uses an installed imualign: the femur flexion error of an axis 3 deg off in the transverse plane.
#include <cmath>
#include <cstdio>

#include "imualign/evaluation/axis_error.h"
#include "imualign/geometry/rotation.h"

int main() {
  const double a = imualign::rad_from_deg(3.0);
  const auto e = imualign::axis_error(imualign::AnatomicalAxis::femur_flexion, {std::cos(a), std::sin(a), 0.0});
  std::printf("%.6f\n", *e.transverse_deg);
  return std::abs(*e.transverse_deg - 3.0) < 1e-9 ? 0 : 1;
}
