#pragma once
// Interference of a planar cable robot at one pose (issue 32): its cables with each other,
// with the platform's body and with obstacles, and the platform with the obstacles. A
// cable is the segment from its attachment P_i to its anchor A_i, of a diameter; cables
// of different layers (heights) pass over each other, and only they may share an
// attachment point or a post. The platform's body is the convex
// hull of its attachments (an assumption: the paper draws no platform outline); a cable
// interferes with it when any length of the cable lies inside it, which also catches an
// attachment inside the hull. An obstacle is a disc (one point), a capsule (two) or a
// simple polygon (three or more, in order), each grown by its radius; the obstacles and
// the platform span every layer.
#include <Eigen/Core>
#include <string>
#include <vector>

#include "problems/cable_robot/planar_cable_robot.hpp"

namespace rehabopt::cable_robot {

struct Obstacle {
  std::vector<Eigen::Vector2d> points;  // in the frame
  double radius = 0;                    // a disc's; what a capsule or polygon is grown by
};

struct InterferenceModel {
  double cable_diameter = 0.004;
  std::vector<int> layers;            // one per cable; empty: every cable in one layer
  std::vector<Obstacle> obstacles;
  // Throws std::invalid_argument naming what is wrong: a diameter not > 0, layers of another
  // count than the cables, an obstacle of no points, a non-finite coordinate, a disc or
  // capsule of radius <= 0, a polygon with a repeated vertex, zero area or crossing edges.
  void Check(int cables) const;
};

// What the pose's least clearance is, and between what; and how far a cable runs through
// the platform. The two are apart because every cable touches the platform where it is
// attached: a cable through it is measured by the length inside, which grows from 0 as it
// starts to cross (so that an optimiser sees it coming), not as a clearance.
struct Interference {
  enum Kind { kNone, kCables, kCableObstacle, kPlatformObstacle };
  // The least clearance (m) over the pairs checked, +infinity when there are none: between
  // two cables their distance less one diameter; a cable and an obstacle, their distance less
  // the obstacle's radius and half the diameter; the platform and an obstacle, their distance
  // less the radius.
  double clearance = INFINITY;
  Kind kind = kNone;
  int first = -1, second = -1;  // the cables or obstacle of that least clearance (a cable, then an obstacle)
  double penetration = 0;       // the greatest length of a cable inside the platform's body (m)
  int penetrating = -1;         // that cable
  bool cables = false, obstacle = false;  // each kind below `threshold`
  bool cable_platform = false;            // a cable more than 1e-9 m inside the body
};

// Which parts take part in an interference at a pose (for drawing it): each cable, each
// obstacle and the platform.
struct InterferingParts {
  std::vector<char> cables, obstacles;
  bool platform = false;
};

class InterferenceChecker {
 public:
  // Throws as InterferenceModel::Check.
  InterferenceChecker(const CableRobotModel& robot, InterferenceModel model);

  // At the pose whose cables `data` holds (after InverseKinematics), with a pair counted as
  // interfering when its clearance is below `threshold` (m, >= 0); every part of each
  // interference into `parts` when it is given.
  Interference At(const CableRobotData& data, const Eigen::Vector3d& pose, double threshold = 0.0,
                  InterferingParts* parts = nullptr) const;

  const InterferenceModel& model() const { return model_; }
  static const char* KindName(Interference::Kind kind);

  // An axis-aligned box around a part: no points of two parts are closer than their boxes'
  // gap, so a pair whose boxes are too far apart to lower the least clearance (or to fall
  // below the threshold) skips the exact distance, with the same result to the bit.
  struct Box {
    Eigen::Array2d lo, hi;
  };

 private:
  Eigen::Matrix2Xd anchors_, attachments_;  // the robot's (frame; platform frame)
  InterferenceModel model_;
  Eigen::Matrix2Xd body_;        // the attachments' convex hull, platform frame (fewer than 3 columns: no body)
  Eigen::Matrix3Xd body_lines_;  // its edges as (nx, ny, c): inside when nx x + ny y > c
  std::vector<Box> obstacle_boxes_;  // each obstacle's points' box (before its radius)
};

// The least distance from the segment a-b to an obstacle's points (a point, a segment, or the
// region of a simple polygon: 0 when the segment meets or lies in it), before its radius.
double DistanceToObstacle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const std::vector<Eigen::Vector2d>& obstacle);

}  // namespace rehabopt::cable_robot
