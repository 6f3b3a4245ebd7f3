#pragma once
// atan2, inline, for the Monte-Carlo kernels (the wrist's three angles per posture: issue
// 31): the ratio of the smaller to the larger magnitude, reduced to |t| < 7/16 with
// atan(t) = atan(c) + atan((t - c) / (1 + t c)) for c = 1/2 and 1, and the odd polynomial
// of fdlibm's atan on it (error about 1 ulp; tested against the standard library). The
// library's call costs as much as the rest of the wrist.
#include <cmath>
#include <numbers>

namespace rehabopt {

// atan(lo / hi) for 0 <= lo <= hi, hi > 0, with one division and no branch (the interval
// is picked by selects, so random directions cost no mispredictions).
inline double FastAtanRatio(double lo, double hi) {
  constexpr double kAtanHalfHi = 4.63647609000806093515e-01, kAtanHalfLo = 2.26987774529616870924e-17;
  constexpr double kAtanOneHi = 7.85398163397448278999e-01, kAtanOneLo = 3.06161699786838301793e-17;
  // t = lo / hi, (2 lo - hi) / (2 hi + lo) (c = 1/2) or (lo - hi) / (lo + hi) (c = 1).
  const bool one = lo >= 0.6875 * hi, half = !one && lo >= 0.4375 * hi;
  const double num = half ? 2 * lo - hi : (one ? lo - hi : lo);
  const double den = half ? 2 * hi + lo : (one ? lo + hi : hi);
  const double base_hi = one ? kAtanOneHi : (half ? kAtanHalfHi : 0.0);
  const double base_lo = one ? kAtanOneLo : (half ? kAtanHalfLo : 0.0);
  const double t = num / den;
  const double z = t * t, w = z * z;
  // atan(t) = t - t (s1 + s2), the even and odd halves of the polynomial in t^2.
  const double s1 = z * (3.33333333333329318027e-01 +
                         w * (1.42857142725034663711e-01 +
                              w * (9.09088713343650656196e-02 +
                                   w * (6.66107313738753120669e-02 +
                                        w * (4.97687799461593236017e-02 + w * 1.62858201153657823623e-02)))));
  const double s2 = w * (-1.99999999998764832476e-01 +
                         w * (-1.11111104054623557880e-01 +
                              w * (-7.69187620504482999495e-02 +
                                   w * (-5.83357013379057348645e-02 + w * -3.65315727442169155270e-02))));
  return base_hi - ((t * (s1 + s2) - base_lo) - t);  // t - t (s1 + s2) where c = 0
}

// atan2(y, x) in [-pi, pi] for finite y and x, as the standard library's at (+-0, +-0);
// without a branch, so that a loop over several pairs compiles to vector instructions.
inline double FastAtan2(double y, double x) {
  const double ax = std::abs(x), ay = std::abs(y);
  const bool steep = ay > ax;
  const double hi = steep ? ay : ax;
  const double a = FastAtanRatio(steep ? ax : ay, hi > 0 ? hi : 1.0);  // 0 / 1 at the origin
  double r = steep ? std::numbers::pi / 2 - a : a;
  r = std::signbit(x) ? std::numbers::pi - r : r;
  return std::copysign(r, y);
}

}  // namespace rehabopt
