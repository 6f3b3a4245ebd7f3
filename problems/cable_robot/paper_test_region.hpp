#pragma once
// The region the paper's controllable-workspace test accepts (section 2.2), exactly. For a
// fixed orientation the sign of cable i's moment about P, (R r_i) x (A_i - P), is linear in
// P, and so is "every attachment P + R r_i inside the frame's hull": the region is the
// intersection of half-planes, a convex polygon, and so is its intersection over several
// orientations. Its area and extents need no sampling (the Monte-Carlo estimates are checked
// against it).
#include <span>
#include <vector>

#include <Eigen/Core>

#include "problems/cable_robot/planar_cable_robot.hpp"

namespace rehabopt::cable_robot {

struct ConvexPolygon {
  std::vector<Eigen::Vector2d> vertices;  // counter-clockwise; empty when the region is

  double Area() const;
  Eigen::Vector2d Lower() const;  // the bounding box's corners
  Eigen::Vector2d Upper() const;
};

// The poses (x, y) at which PaperControllable holds, and every attachment is inside the
// frame, for every orientation of `thetas` (rad). Boundaries (a moment exactly 0) are the
// polygon's edges, a set of zero area.
ConvexPolygon PaperTestRegion(const CableRobotModel& model, std::span<const double> thetas);

}  // namespace rehabopt::cable_robot
