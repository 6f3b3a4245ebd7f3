#pragma once
// Capsules (a segment swept by a sphere) and the distance between two: what the body
// clearance of the exoskeleton is measured with. A capsule's surface is the points at its
// radius from its segment, so two capsules' clearance is their segments' distance less both
// radii: exact, and negative where they overlap.
#include <Eigen/Core>

namespace rehabopt {

struct Capsule {
  Eigen::Vector3d a, b;  // the segment's ends (equal: a sphere)
  double radius;
};

// The least distance between the segments p0-p1 and q0-q1 (either may be a point), in
// space or in the plane (the planar cable robots' cables).
double SegmentDistance(const Eigen::Vector3d& p0, const Eigen::Vector3d& p1, const Eigen::Vector3d& q0,
                       const Eigen::Vector3d& q1);
double PlanarSegmentDistance(const Eigen::Vector2d& p0, const Eigen::Vector2d& p1, const Eigen::Vector2d& q0,
                             const Eigen::Vector2d& q1);

inline double Clearance(const Capsule& x, const Capsule& y) {
  return SegmentDistance(x.a, x.b, y.a, y.b) - x.radius - y.radius;
}

}  // namespace rehabopt
