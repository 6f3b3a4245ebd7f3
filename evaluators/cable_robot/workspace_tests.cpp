#include "evaluators/cable_robot/workspace_tests.hpp"

#include "problems/cable_robot/tension.hpp"

namespace rehabopt::cable_robot {

bool WrenchFeasible(const CableRobotModel& m, CableRobotData& d, const Eigen::Vector3d& pose,
                    const std::vector<Eigen::Vector3d>& wrenches) {
  if (!PlacePlatform(m, d, pose)) return false;
  for (const Eigen::Vector3d& w : wrenches) {
    if (!TensionsFeasible(m, d, w)) return false;
  }
  return true;
}

unsigned ClassifyPoint(const CableRobotModel& m, CableRobotData& d, double x, double y,
                       const std::vector<double>& thetas, const std::vector<Eigen::Vector3d>& wrenches) {
  bool paper = true, closure = true, feasible = true;
  for (double t : thetas) {
    const Eigen::Vector3d pose(x, y, t);
    if (!PlacePlatform(m, d, pose)) return 0u;
    paper = paper && PaperControllable(m, d);
    closure = closure && WrenchClosure(m, d);
    // WrenchFeasible without placing the platform again: d already holds this pose.
    for (std::size_t k = 0; feasible && k < wrenches.size(); ++k) feasible = TensionsFeasible(m, d, wrenches[k]);
  }
  return (paper ? kPaperTest : 0u) | (closure ? kWrenchClosure : 0u) | (feasible ? kWrenchFeasible : 0u) |
         (paper != closure ? kTestsDisagree : 0u);
}

std::vector<double> Linspace(double lo, double hi, int n) {
  if (n <= 1 || hi == lo) return {lo};
  std::vector<double> v(n);
  for (int i = 0; i < n; ++i) v[i] = lo + (hi - lo) * i / (n - 1);
  return v;
}

}  // namespace rehabopt::cable_robot
