#pragma once
// sin and cos together, inline, for the Monte-Carlo kernels: Cody-Waite reduction to
// [-pi/4, pi/4] and the fdlibm kernel polynomials (error about 1 ulp; tested against the
// standard library). Inline and branch-light, so a loop over several angles can overlap them.
#include <bit>
#include <cmath>
#include <cstdint>

namespace rehabopt {

// Without a branch: the quadrant is read from the rounding constant's low bits and picked
// with masks, so that a loop over many angles compiles to vector instructions.
inline void FastSinCos(double x, double& s, double& c) {
  constexpr double kTwoOverPi = 0.63661977236758134308;
  constexpr double kPiOver2Hi = 1.57079632673412561417e+00;
  constexpr double kPiOver2Lo = 6.07710050650619224932e-11;
  // Round to the nearest quadrant by adding 1.5 * 2^52 (exact for |x| < 2^50 in the default
  // rounding mode), avoiding a library call for nearbyint on baseline x86-64; t's low bits
  // then hold k mod 4.
  constexpr double kRound = 6755399441055744.0;
  const double t = x * kTwoOverPi + kRound;
  const double k = t - kRound;
  const std::uint64_t quadrant = std::bit_cast<std::uint64_t>(t) & 3;
  const double r = (x - k * kPiOver2Hi) - k * kPiOver2Lo;
  const double z = r * r;
  const double sr = r + r * z * (-1.66666666666666324348e-01 +
                                 z * (8.33333333332248946124e-03 +
                                      z * (-1.98412698298579493134e-04 +
                                           z * (2.75573137070700676789e-06 +
                                                z * (-2.50507602534068634195e-08 + z * 1.58969099521155010221e-10)))));
  const double cr = 1.0 - 0.5 * z +
                    z * z * (4.16666666666666019037e-02 +
                             z * (-1.38888888888741095749e-03 +
                                  z * (2.48015872894767294178e-05 +
                                       z * (-2.75573143513906633035e-07 +
                                            z * (2.08757232129817482790e-09 + z * -1.13596475577881948265e-11)))));
  const std::uint64_t swap = 0 - (quadrant & 1);  // odd quadrants exchange sin and cos
  const std::uint64_t sb = std::bit_cast<std::uint64_t>(sr), cb = std::bit_cast<std::uint64_t>(cr);
  const std::uint64_t s0 = (cb & swap) | (sb & ~swap), c0 = (sb & swap) | (cb & ~swap);
  s = std::bit_cast<double>(s0 ^ ((quadrant & 2) << 62));        // negative in quadrants 2, 3
  c = std::bit_cast<double>(c0 ^ (((quadrant + 1) & 2) << 62));  // negative in quadrants 1, 2
}

}  // namespace rehabopt
