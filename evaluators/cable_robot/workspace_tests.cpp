#include "evaluators/cable_robot/workspace_tests.hpp"

#include "problems/cable_robot/tension.hpp"

namespace rehabopt::cable_robot {

bool WrenchFeasible(const CableRobotModel& m, CableRobotData& d, const Eigen::Vector3d& pose,
                    const std::vector<Eigen::Vector3d>& wrenches) {
  return PlacePlatform(m, d, pose) && AllTensionsFeasible(m, d, wrenches);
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
    feasible = feasible && AllTensionsFeasible(m, d, wrenches);
  }
  return (paper ? kPaperTest : 0u) | (closure ? kWrenchClosure : 0u) | (feasible ? kWrenchFeasible : 0u) |
         (paper != closure ? kTestsDisagree : 0u);
}

WorkspaceSampler::WorkspaceSampler(const CableRobotModel& m) : model_(m) {
  if (m.num_cables() == 4) lanes_.emplace(m);
}

void WorkspaceSampler::ClassifyBlock(CounterRng& rng, long long n, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                                     const std::vector<double>& thetas, const std::vector<Eigen::Vector3d>& wrenches,
                                     unsigned* events, std::array<double, 2>* xy, bool stop_on_interrupt) const {
  constexpr int kLanes = FourCableLanes::kLanes;
  if (!lanes_) {
    CableRobotData d(model_);
    for (long long i = 0; i < n; ++i) {
      if (stop_on_interrupt && InterruptRequested()) return;  // a sample of many cables takes milliseconds
      const double x = rng.Uniform(lo.x(), hi.x());
      const double y = rng.Uniform(lo.y(), hi.y());
      if (xy) xy[i] = {x, y};
      events[i] = ClassifyPoint(model_, d, x, y, thetas, wrenches);
    }
    return;
  }
  FourCableLanes::Lanes x{}, y{}, theta{};
  FourCableLanes::Verdicts v;
  for (long long first = 0; first < n; first += kLanes) {
    const int count = static_cast<int>(std::min<long long>(kLanes, n - first));
    for (int l = 0; l < count; ++l) {
      x[l] = rng.Uniform(lo.x(), hi.x());
      y[l] = rng.Uniform(lo.y(), hi.y());
    }
    FourCableLanes::Flags placed, paper, closure, feasible;
    placed.fill(1), paper.fill(1), closure.fill(1), feasible.fill(1);
    for (double t : thetas) {
      theta.fill(t);
      lanes_->Test(x, y, theta, wrenches, v);
      for (int l = 0; l < kLanes; ++l) {
        placed[l] &= v.placed[l], paper[l] &= v.paper[l], closure[l] &= v.closure[l], feasible[l] &= v.feasible[l];
      }
    }
    for (int l = 0; l < count; ++l) {
      if (xy) xy[first + l] = {x[l], y[l]};
      events[first + l] = placed[l] ? (paper[l] ? kPaperTest : 0u) | (closure[l] ? kWrenchClosure : 0u) |
                                          (feasible[l] ? kWrenchFeasible : 0u) |
                                          (paper[l] != closure[l] ? kTestsDisagree : 0u)
                                    : 0u;
    }
  }
}

void WorkspaceSampler::FeasibleBlock(CounterRng& rng, long long n, const std::array<double, 2>& x_range,
                                     const std::array<double, 2>& y_range, const std::array<double, 2>& theta_range,
                                     const std::vector<Eigen::Vector3d>& wrenches, unsigned* events) const {
  constexpr int kLanes = FourCableLanes::kLanes;
  auto draw = [&](double& x, double& y, double& t) {
    x = rng.Uniform(x_range[0], x_range[1]);
    y = rng.Uniform(y_range[0], y_range[1]);
    t = rng.Uniform(theta_range[0], theta_range[1]);
  };
  if (!lanes_) {
    CableRobotData d(model_);
    for (long long i = 0; i < n; ++i) {
      double x, y, t;
      draw(x, y, t);
      events[i] = WrenchFeasible(model_, d, {x, y, t}, wrenches) ? 1u : 0u;
    }
    return;
  }
  FourCableLanes::Lanes x{}, y{}, theta{};
  FourCableLanes::Verdicts v;
  for (long long first = 0; first < n; first += kLanes) {
    const int count = static_cast<int>(std::min<long long>(kLanes, n - first));
    for (int l = 0; l < count; ++l) draw(x[l], y[l], theta[l]);
    lanes_->Test(x, y, theta, wrenches, v);
    for (int l = 0; l < count; ++l) events[first + l] = v.placed[l] && v.feasible[l] ? 1u : 0u;
  }
}

std::vector<double> Linspace(double lo, double hi, int n) {
  if (n <= 1 || hi == lo) return {lo};
  std::vector<double> v(n);
  for (int i = 0; i < n; ++i) v[i] = lo + (hi - lo) * i / (n - 1);
  return v;
}

}  // namespace rehabopt::cable_robot
