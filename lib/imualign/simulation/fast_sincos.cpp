#include "imualign/simulation/fast_sincos.h"

namespace imualign {

SinCos fast_sincos(double x) {
  constexpr double kTwoOverPi = 6.36619772367581382433e-01;
  constexpr double kPio2Hi = 1.57079632673412561417e+00;  // first 33 bits of pi/2: k * kPio2Hi is exact
  constexpr double kPio2Lo = 6.07710050650619224932e-11;  // pi/2 - kPio2Hi
  // Round to nearest by the 1.5 * 2^52 shift (exact for |x| < 2^50 under the default rounding mode).
  constexpr double kShift = 6755399441055744.0;
  const double k = (x * kTwoOverPi + kShift) - kShift;
  const double r = (x - k * kPio2Hi) - k * kPio2Lo;
  const double z = r * r;
  // fdlibm __kernel_sin / __kernel_cos minimax coefficients on [-pi/4, pi/4].
  const double s = r + r * z *
                           (-1.66666666666666324348e-01 +
                            z * (8.33333333332248946124e-03 +
                                 z * (-1.98412698298579493134e-04 +
                                      z * (2.75573137070700676789e-06 +
                                           z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
  const double w = 1.0 - 0.5 * z;
  const double c = w + (((1.0 - w) - 0.5 * z) +
                        z * z *
                            (4.16666666666666019037e-02 +
                             z * (-1.38888888888741095749e-03 +
                                  z * (2.48015872894767294178e-05 +
                                       z * (-2.75573143513906633035e-07 +
                                            z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11))))));
  switch (static_cast<long long>(k) & 3) {
    case 0:
      return {s, c};
    case 1:
      return {c, -s};
    case 2:
      return {-s, -c};
    default:
      return {-c, s};
  }
}

}  // namespace imualign
