#pragma once
// The per-pose workspace tests that the cable evaluators and analyses share.
#include <vector>

#include "problems/cable_robot/planar_cable_robot.hpp"

namespace rehabopt::cable_robot {

enum WorkspaceEvent : unsigned {
  kPaperTest = 1u,      // the paper's controllable-workspace test (section 2.2)
  kWrenchClosure = 2u,  // positive tensions balance any wrench
  kWrenchFeasible = 4u, // tensions within [t_min, t_max] balance every load corner
  kTestsDisagree = 8u,  // paper's test != wrench closure
};

// Every wrench balanced within the limits, and the platform inside the frame.
bool WrenchFeasible(const CableRobotModel& m, CableRobotData& d, const Eigen::Vector3d& pose,
                    const std::vector<Eigen::Vector3d>& wrenches);

// The events of point (x, y) over every orientation in `thetas` (a point passes a test
// when it passes at each orientation); 0 when the platform leaves the frame at one.
unsigned ClassifyPoint(const CableRobotModel& m, CableRobotData& d, double x, double y,
                       const std::vector<double>& thetas, const std::vector<Eigen::Vector3d>& wrenches);

// n evenly spaced values from lo to hi (just lo when n <= 1 or lo == hi).
std::vector<double> Linspace(double lo, double hi, int n);

}  // namespace rehabopt::cable_robot
