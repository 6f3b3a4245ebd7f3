#pragma once
// atan2, inline, for the Monte-Carlo kernels (the wrist's three angles per posture: issue
// 31): the ratio of the smaller to the larger magnitude, reduced to |t| <= tan(pi/8) with
// atan(t) = atan(1) + atan((t - 1) / (t + 1)), and the odd polynomial of fdlibm's atan,
// which holds on |t| < 7/16 (error about 1 ulp; tested against the standard library). The
// library's call costs as much as the rest of the wrist.
#include <cmath>
#include <numbers>

namespace rehabopt {

// atan(lo / hi) for 0 <= lo <= hi, hi > 0, with one division and no branch (the interval
// is picked by selects, so random directions cost no mispredictions).
inline double FastAtanRatio(double lo, double hi) {
  constexpr double kAtanOneHi = 7.85398163397448278999e-01, kAtanOneLo = 3.06161699786838301793e-17;
  // t = lo / hi, or (lo - hi) / (lo + hi) with atan(1) added above tan(pi/8): |t| <= tan(pi/8)
  // either way, inside the polynomial's |t| < 7/16.
  const bool one = lo >= 0.41421356237309503 * hi;
  const double num = one ? lo - hi : lo, den = one ? lo + hi : hi;
  const double base_hi = one ? kAtanOneHi : 0.0, base_lo = one ? kAtanOneLo : 0.0;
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
  return base_hi - ((t * (s1 + s2) - base_lo) - t);  // t - t (s1 + s2) below tan(pi/8)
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
