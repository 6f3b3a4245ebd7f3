#pragma once
// The workspace tests of a 4-cable robot (m = n + 1) for kLanes points at once: loops over
// the points, without branches, that the compiler turns into vector instructions (an AVX2
// copy is picked at load time on CPUs that have it). The arithmetic is the one-pose
// functions' own (four_cable_math.hpp), so the verdicts are theirs, bit for bit (tested).
#include <array>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "problems/cable_robot/planar_cable_robot.hpp"

namespace rehabopt::cable_robot {

class FourCableLanes {
 public:
  static constexpr int kLanes = 8;
  using Lanes = std::array<double, kLanes>;
  using Flags = std::array<std::int64_t, kLanes>;  // 0 or 1 per point

  // Throws std::invalid_argument unless the model has 4 cables.
  explicit FourCableLanes(const CableRobotModel& model);

  struct Verdicts {
    Flags placed;    // PlacePlatform: inside the frame, no zero-length cable
    Flags paper;     // PaperControllable
    Flags closure;   // WrenchClosure
    Flags feasible;  // TensionsFeasible for every wrench
  };
  // At the poses (x[l], y[l], theta[l]). Where `placed` is 0 the other verdicts mean
  // nothing (the one-pose functions are not called there).
  void Test(const Lanes& x, const Lanes& y, const Lanes& theta, const std::vector<Eigen::Vector3d>& wrenches,
            Verdicts& v) const;

 private:
  double attachments_[8], anchors_[8];
  double edges_[12];  // 4 frame edges (nx, ny, c); a 3-edge frame gets one that always holds
  bool home_positive_[4];
  double lo_[4], hi_[4];  // each cable's tension limits widened by the tolerance of TensionsFeasible
};

}  // namespace rehabopt::cable_robot
