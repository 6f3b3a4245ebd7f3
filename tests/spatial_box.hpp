#pragma once
// The spatial robot the tests and the benchmarks share: 8 cables from the corners of a
// 1.2 x 1.0 x 1.4 m box to a 0.36 x 0.24 x 0.1 m harness, upper anchors to upper
// attachments, lower to lower (cable_spatial_pelvis.toml's reference), and the parameter
// vector of a spatial robot in cable_robot.spatial's order (the common limits, then each
// cable's).
#include <utility>
#include <vector>

#include "problems/cable_robot/spatial_cable_robot.hpp"

namespace rehabopt::cable_robot {

inline SpatialCableRobot SpatialBox() {
  Eigen::Matrix3Xd a(3, 8), b(3, 8);
  int i = 0;
  for (double z : {0.8, -0.6}) {
    for (auto [sx, sy] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
      a.col(i) << 0.6 * sx, 0.5 * sy, z;
      b.col(i) << 0.18 * sx, 0.12 * sy, z > 0 ? 0.05 : -0.05;
      ++i;
    }
  }
  return SpatialCableRobot::Make(a, b, 10, 500);
}

inline std::vector<double> SpatialParameterVector(const SpatialCableRobot& robot) {
  std::vector<double> p;
  for (int i = 0; i < robot.num_cables(); ++i) {
    p.insert(p.end(), {robot.anchors(0, i), robot.anchors(1, i), robot.anchors(2, i), robot.attachments(0, i),
                       robot.attachments(1, i), robot.attachments(2, i)});
  }
  p.insert(p.end(), {robot.t_min, robot.t_max});
  for (int i = 0; i < robot.num_cables(); ++i) p.insert(p.end(), {robot.t_lower[i], robot.t_upper[i]});
  return p;
}

}  // namespace rehabopt::cable_robot
