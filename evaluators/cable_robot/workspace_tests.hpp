#pragma once
// The per-pose workspace tests that the cable evaluators and analyses share.
#include <array>
#include <optional>
#include <vector>

#include "evaluators/monte_carlo.hpp"
#include "problems/cable_robot/four_cable_lanes.hpp"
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

// Monte-Carlo samples of the workspaces, one block at a time: sample i draws its x, then its
// y (then, for SampleFeasibleBlock, its theta) from rng in turn. For 4 cables the points go
// through FourCableLanes 8 at a time (the same events as one at a time, tested); otherwise
// through ClassifyPoint / WrenchFeasible.
class WorkspaceSampler {
 public:
  explicit WorkspaceSampler(const CableRobotModel& m);
  // Random numbers each sample draws (for ForEachRange / CountEventsInRanges).
  static constexpr int kClassifyDraws = 2, kFeasibleDraws = 3;

  // ClassifyPoint's events of n points uniform in [lo, hi] (x and y); their coordinates
  // into xy when it is given. `stop_on_interrupt`: a block of a sum that an interrupt drops
  // anyway (ForEachRange's, never one shared by MPI ranks) ends at the next sample.
  void ClassifyBlock(CounterRng& rng, long long n, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                     const std::vector<double>& thetas, const std::vector<Eigen::Vector3d>& wrenches,
                     unsigned* events, std::array<double, 2>* xy = nullptr, bool stop_on_interrupt = false) const;
  // WrenchFeasible (as event bit 0) of n poses uniform in the box x_range x y_range x theta_range.
  void FeasibleBlock(CounterRng& rng, long long n, const std::array<double, 2>& x_range,
                     const std::array<double, 2>& y_range, const std::array<double, 2>& theta_range,
                     const std::vector<Eigen::Vector3d>& wrenches, unsigned* events) const;

 private:
  const CableRobotModel& model_;
  std::optional<FourCableLanes> lanes_;
};

// n evenly spaced values from lo to hi (just lo when n <= 1 or lo == hi).
std::vector<double> Linspace(double lo, double hi, int n);

}  // namespace rehabopt::cable_robot
