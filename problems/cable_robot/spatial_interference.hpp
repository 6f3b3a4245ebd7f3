#pragma once
// Interference of a spatial cable robot at one pose (issue 32): its cables with each other,
// with the platform's body and with obstacles, and the platform with the obstacles. A
// cable is the segment from its attachment to its anchor, of a diameter; two cables
// interfere when their segments come closer than one diameter. The platform's body is the
// convex hull of its attachments (an assumption, as for the planar robots; attachments in
// one plane span no body, and nothing runs through it); a cable interferes with it when a
// length of it lies inside. An obstacle is a sphere (one point), a capsule (two: a post, a
// rail, a limb) or a convex solid (four or more points: their convex hull, e.g. a box's
// eight corners for a treadmill's deck or a seat), grown by its radius. Against the
// obstacles the platform is its body, exactly; a flat platform (no body) is its attachments'
// bounding sphere about their centroid (conservative). An obstacle the platform may touch
// (the wearer's own legs, which leave the harness) is checked against the cables only.
#include <Eigen/Core>
#include <array>
#include <optional>
#include <utility>
#include <vector>

#include "problems/cable_robot/interference.hpp"  // InterferingParts
#include "problems/cable_robot/spatial_cable_robot.hpp"

namespace rehabopt::cable_robot {

struct SpatialObstacle {
  std::vector<Eigen::Vector3d> points;  // in the frame: one (a sphere), two (a capsule), four or more (a convex solid)
  double radius = 0;                    // > 0 for a sphere or capsule; >= 0 what a solid is grown by
  bool cables_only = false;             // the platform may touch it
};

struct SpatialInterferenceModel {
  double cable_diameter = 0.004;
  std::vector<SpatialObstacle> obstacles;
  // Throws std::invalid_argument naming what is wrong: a diameter not > 0, an obstacle of
  // no or three points, a non-finite coordinate, a sphere's or capsule's radius not > 0, a
  // negative radius, a solid's points in one plane.
  void Check() const;
};

// A convex solid as its faces (planes, inside: n . x > c, and their corners in turn), for
// the distance from a segment to it: 0 when the segment meets it, else the least over the
// faces the segment sees (an end of it has the face's plane between it and the solid: the
// nearest point lies on one of them) of an end against the face and an edge of the face
// against the segment.
struct ConvexSolid {
  explicit ConvexSolid(const std::vector<Eigen::Vector3d>& points);
  explicit ConvexSolid(const Eigen::Matrix3Xd& points);
  // The distance from the segment a-b, or a value of at least `bound` when it is no less
  // (its bounding box's gap to the solid's says so).
  double DistanceTo(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double bound = INFINITY) const;

  Eigen::Matrix3Xd points;
  Eigen::Matrix4Xd planes;
  std::vector<std::vector<Eigen::Vector3d>> faces;  // each plane's corners in turn round it
  std::vector<std::pair<int, int>> edges;           // the hull's (HullEdges), as indices into points
  Eigen::Vector3d lo, hi;                           // the bounding box
};

struct SpatialInterference {
  // The least clearance (m), +infinity when no pair is measured: two cables' distance less
  // one diameter; a cable and an obstacle, their distance less the radius and half the
  // diameter; the platform and an obstacle, their distance less the radius (a flat
  // platform's bounding sphere: less its radius too).
  double clearance = INFINITY;
  double penetration = 0;  // the greatest length of a cable inside the platform's body (m)
  int penetrating = -1;    // that cable
  bool cables = false, obstacle = false;  // each kind below `threshold`
  bool cable_platform = false;            // a cable more than 1e-9 m inside the body
};

class SpatialInterferenceChecker {
 public:
  // Throws as SpatialInterferenceModel::Check.
  SpatialInterferenceChecker(const SpatialCableRobot& robot, SpatialInterferenceModel model);

  // At the pose (position, rotation of the platform), with a pair counted as interfering
  // when its clearance is below `threshold` (m, >= 0); every part of each interference into
  // `parts` when it is given.
  SpatialInterference At(const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation, double threshold = 0.0,
                         InterferingParts* parts = nullptr) const;

  // The platform's body as drawn: the edges of the attachments' convex hull (index pairs of
  // attachments; a flat body's outline in order around it).
  std::vector<std::pair<int, int>> BodyEdges() const;
  const SpatialInterferenceModel& model() const { return model_; }

 private:
  Eigen::Matrix3Xd anchors_, attachments_;  // the robot's (frame; platform frame)
  SpatialInterferenceModel model_;
  Eigen::Matrix4Xd body_planes_;  // the body's faces (nx, ny, nz, c): inside when n . x > c; none when flat
  Eigen::Vector3d centroid_;      // of the attachments, platform frame
  double bounding_radius_ = 0;    // the attachments' farthest distance from it
  std::vector<std::optional<ConvexSolid>> solids_;  // each obstacle's, when it is a solid
  std::optional<ConvexSolid> body_;                 // the platform's body, platform frame (none when flat)
};

// The edges of the convex hull of `points` (columns) whose faces are `planes`
// (ConvexHullPlanes): the index pairs on two faces; for points in one plane (no faces) the
// outline in turn around them, or the farthest two when they lie on a line.
std::vector<std::pair<int, int>> HullEdges(const Eigen::Matrix3Xd& points, const Eigen::Matrix4Xd& planes);

// The faces of the convex hull of `points` (columns) as planes (nx, ny, nz, c) with a unit
// inward normal: a point is inside when n . x > c for every face. None (0 columns) when
// the points lie in one plane, within 1e-9 of their extent.
Eigen::Matrix4Xd ConvexHullPlanes(const Eigen::Matrix3Xd& points);

}  // namespace rehabopt::cable_robot
