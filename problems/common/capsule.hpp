#pragma once
// Capsules (a segment swept by a sphere) and the distance between two: what the body
// clearance of the exoskeleton is measured with. A capsule's surface is the points at its
// radius from its segment, so two capsules' clearance is their segments' distance less both
// radii: exact, and negative where they overlap.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

namespace rehabopt {

struct Capsule {
  Eigen::Vector3d a, b;  // the segment's ends (equal: a sphere)
  double radius;
};

// The least distance between the segments p0-p1 and q0-q1 (either may be a point), in
// space or in the plane (the planar cable robots' cables). Inline: the interference tests
// call it for every pair of cables at every pose.
template <int N>
inline double SegmentDistanceOf(const Eigen::Matrix<double, N, 1>& p0, const Eigen::Matrix<double, N, 1>& p1,
                                const Eigen::Matrix<double, N, 1>& q0, const Eigen::Matrix<double, N, 1>& q1) {
  // Points p0 + s u and q0 + t v, s and t in [0, 1]: the squared distance is a convex
  // quadratic in (s, t), least either inside (both derivatives 0) or on an edge of the
  // square. Take s from the unconstrained minimum (or 0 for parallel segments), t as the
  // best for that s clamped, then s as the best for that t clamped: on a convex quadratic
  // over a square this reaches the minimum (the edge the clamped t names holds it).
  const Eigen::Matrix<double, N, 1> u = p1 - p0, v = q1 - q0, w = p0 - q0;
  const double uu = u.squaredNorm(), vv = v.squaredNorm(), uv = u.dot(v), uw = u.dot(w), vw = v.dot(w);
  constexpr double kTiny = 1e-300;
  if (uu <= kTiny && vv <= kTiny) return w.norm();
  double s = 0, t = 0;
  if (uu <= kTiny) {  // p is a point
    t = std::clamp(vw / vv, 0.0, 1.0);
  } else if (vv <= kTiny) {  // q is a point
    s = std::clamp(-uw / uu, 0.0, 1.0);
  } else {
    const double det = uu * vv - uv * uv;  // >= 0; 0 for parallel segments
    s = det > 1e-12 * uu * vv ? std::clamp((uv * vw - vv * uw) / det, 0.0, 1.0) : 0.0;
    t = (uv * s + vw) / vv;
    if (t < 0) {
      t = 0, s = std::clamp(-uw / uu, 0.0, 1.0);
    } else if (t > 1) {
      t = 1, s = std::clamp((uv - uw) / uu, 0.0, 1.0);
    }
  }
  return (w + s * u - t * v).norm();
}

inline double SegmentDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                              const Eigen::Vector3d& q1) {
  return SegmentDistanceOf<3>(p0, p1, q0, q1);
}
inline double PlanarSegmentDistance(const Eigen::Vector2d& p0, const Eigen::Vector2d& p1, const Eigen::Vector2d& q0,
                                    const Eigen::Vector2d& q1) {
  return SegmentDistanceOf<2>(p0, p1, q0, q1);
}

inline double Clearance(const Capsule& x, const Capsule& y) {
  return SegmentDistance(x.a, x.b, y.a, y.b) - x.radius - y.radius;
}

}  // namespace rehabopt
