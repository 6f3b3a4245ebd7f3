#pragma once
// The parameter vector of `cable_robot.planar` that describes a given planar robot.
#include <vector>

#include "problems/cable_robot/planar_cable_robot.hpp"

namespace rehabopt_test {

// Each cable's anchor and attachment, then the common limits, then each cable's.
inline std::vector<double> GeneralParameters(const rehabopt::cable_robot::CableRobotModel& m) {
  std::vector<double> p;
  for (int i = 0; i < m.num_cables(); ++i) {
    p.insert(p.end(), {m.anchors(0, i), m.anchors(1, i), m.attachments(0, i), m.attachments(1, i)});
  }
  p.insert(p.end(), {m.t_min, m.t_max});
  for (int i = 0; i < m.num_cables(); ++i) p.insert(p.end(), {m.t_lower[i], m.t_upper[i]});
  return p;
}

}  // namespace rehabopt_test
