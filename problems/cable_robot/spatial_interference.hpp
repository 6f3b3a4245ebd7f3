#pragma once
// Interference of a spatial cable robot at one pose (issue 32): its cables with each other,
// with the platform's body and with obstacles, and the platform with the obstacles. A
// cable is the segment from its attachment to its anchor, of a diameter; two cables
// interfere when their segments come closer than one diameter. The platform's body is the
// convex hull of its attachments (an assumption, as for the planar robots; attachments in
// one plane span no body, and nothing runs through it); a cable interferes with it when a
// length of it lies inside. An obstacle is a sphere (one point) or a capsule (two: a post,
// a rail, a limb), of a radius. Against the obstacles the platform is its attachments'
// bounding sphere (about their centroid): conservative, it touches no later than the body;
// an obstacle the platform may touch (the wearer's own legs, which leave the harness) is
// checked against the cables only.
#include <Eigen/Core>
#include <utility>
#include <vector>

#include "problems/cable_robot/spatial_cable_robot.hpp"

namespace rehabopt::cable_robot {

struct SpatialObstacle {
  std::vector<Eigen::Vector3d> points;  // in the frame: one (a sphere) or two (a capsule)
  double radius = 0;
  bool cables_only = false;  // the platform may touch it
};

struct SpatialInterferenceModel {
  double cable_diameter = 0.004;
  std::vector<SpatialObstacle> obstacles;
  // Throws std::invalid_argument naming what is wrong: a diameter not > 0, an obstacle of
  // no or more than two points, a non-finite coordinate, a radius not > 0.
  void Check() const;
};

struct SpatialInterference {
  // The least clearance (m), +infinity when no pair is measured: two cables' distance less
  // one diameter; a cable and an obstacle, their distance less the radius and half the
  // diameter; the platform's bounding sphere and an obstacle, their distance less both radii.
  double clearance = INFINITY;
  double penetration = 0;  // the greatest length of a cable inside the platform's body (m)
  int penetrating = -1;    // that cable
  bool cables = false, obstacle = false;  // each kind below `threshold`
  bool cable_platform = false;            // a cable more than 1e-9 m inside the body
};

// Which parts take part in an interference at a pose (for drawing it): each cable, each
// obstacle and the platform.
struct SpatialInterferingParts {
  std::vector<char> cables, obstacles;
  bool platform = false;
};

class SpatialInterferenceChecker {
 public:
  // Throws as SpatialInterferenceModel::Check.
  SpatialInterferenceChecker(const SpatialCableRobot& robot, SpatialInterferenceModel model);

  // At the pose (position, rotation of the platform), with a pair counted as interfering
  // when its clearance is below `threshold` (m, >= 0); every part of each interference into
  // `parts` when it is given.
  SpatialInterference At(const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation, double threshold = 0.0,
                         SpatialInterferingParts* parts = nullptr) const;

  // The platform's body as drawn: the edges of the attachments' convex hull (index pairs of
  // attachments; a flat body's outline in order around it).
  std::vector<std::pair<int, int>> BodyEdges() const;

 private:
  Eigen::Matrix3Xd anchors_, attachments_;  // the robot's (frame; platform frame)
  SpatialInterferenceModel model_;
  Eigen::Matrix4Xd body_planes_;  // the body's faces (nx, ny, nz, c): inside when n . x > c; none when flat
  Eigen::Vector3d centroid_;      // of the attachments, platform frame
  double bounding_radius_ = 0;    // the attachments' farthest distance from it
};

// The faces of the convex hull of `points` (columns) as planes (nx, ny, nz, c) with a unit
// inward normal: a point is inside when n . x > c for every face. None (0 columns) when
// the points lie in one plane, within 1e-9 of their extent.
Eigen::Matrix4Xd ConvexHullPlanes(const Eigen::Matrix3Xd& points);

}  // namespace rehabopt::cable_robot
