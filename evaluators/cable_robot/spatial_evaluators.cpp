#include "evaluators/cable_robot/spatial_evaluators.hpp"

#include <algorithm>
#include <array>
#include <numbers>
#include <stdexcept>

#include "evaluators/monte_carlo.hpp"
#include "problems/cable_robot/spatial_cable_robot.hpp"

namespace rehabopt::cable_robot {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kMm = 1e-3;

// The base of the spatial evaluators: the robot from the parameters, failures as status.
class SpatialEvaluator : public Evaluator {
 public:
  SpatialEvaluator(std::string name, const ProblemSpec& problem, std::vector<OutputSpec> outputs)
      : Evaluator(std::move(name), static_cast<int>(problem.parameters.size()), std::move(outputs),
                  ThreadSafety::kFull),
        shape_(SpatialShapeOf(problem)) {}

 protected:
  EvalStatus DoEval(std::span<const double> p, std::span<double> out) const final {
    SpatialCableRobot robot;
    try {
      robot = SpatialRobotFrom(shape_, p);
    } catch (const std::invalid_argument& e) {
      return EvalStatus::Failure(name() + ": " + e.what());
    }
    return Compute(robot, out);
  }
  virtual EvalStatus Compute(const SpatialCableRobot& robot, std::span<double> out) const = 0;

 private:
  SpatialShape shape_;
};

class Frame final : public SpatialEvaluator {
 public:
  explicit Frame(const ProblemSpec& problem)
      : SpatialEvaluator("spatial_frame", problem,
                         {{"volume", Quantity::kVolume, "volume of the anchors' bounding box"},
                          {"width", Quantity::kLength, "frame extent in x"},
                          {"depth", Quantity::kLength, "frame extent in y"},
                          {"height", Quantity::kLength, "frame extent in z"}}) {}

 protected:
  EvalStatus Compute(const SpatialCableRobot& robot, std::span<double> out) const override {
    const Eigen::Vector3d extent = robot.anchors.rowwise().maxCoeff() - robot.anchors.rowwise().minCoeff();
    out[0] = extent.prod();
    out[1] = extent.x(), out[2] = extent.y(), out[3] = extent.z();
    return EvalStatus::Ok();
  }
};

class Workspace final : public SpatialEvaluator {
 public:
  Workspace(const Settings& s, const ProblemSpec& problem)
      : SpatialEvaluator("spatial_workspace", problem,
                         {{"fraction", Quantity::kDimensionless, "share of the pose box that is wrench-feasible"},
                          {"standard_error", Quantity::kDimensionless, "Monte-Carlo standard error of fraction"}}),
        samples_(WholeValue(s, "samples")),
        seed_(static_cast<std::uint64_t>(WholeValue(s, "seed"))),
        load_(SpatialLoadOf(s)) {
    int k = 0;
    for (const char* axis : {"region_x", "region_y", "region_z", "region_roll", "region_pitch", "region_yaw"}) {
      lo_[k] = s.at(axis)[0], hi_[k] = s.at(axis)[1];
      ++k;
    }
  }

 protected:
  EvalStatus Compute(const SpatialCableRobot& robot, std::span<double> out) const override {
    const SpatialLanes lanes(robot, load_.centre, load_.half);
    constexpr int kLanes = SpatialLanes::kLanes;
    const EventCounts c = CountEventsInRanges(samples_, seed_, 6, [&](CounterRng& rng, long long n, unsigned* events) {
      // kLanes samples at a time, each drawing its 6 coordinates in turn (as one at a time would).
      SpatialLanes::Poses pose{};
      std::array<bool, kLanes> feasible;
      for (long long first = 0; first < n; first += kLanes) {
        const int count = static_cast<int>(std::min<long long>(kLanes, n - first));
        for (int l = 0; l < count; ++l) {
          for (int k = 0; k < 6; ++k) pose[k][l] = rng.Uniform(lo_[k], hi_[k]);
        }
        lanes.Test(pose, count, feasible);
        for (int l = 0; l < count; ++l) events[first + l] = feasible[l] ? 1u : 0u;
      }
    });
    out[0] = c.Fraction(0);
    out[1] = c.StandardError(0);
    return EvalStatus::Ok();
  }

 private:
  long long samples_;
  std::uint64_t seed_;
  WrenchBox load_;
  double lo_[6], hi_[6];
};

}  // namespace

std::vector<std::string> SpatialProblemKinds() { return {"cable_robot.spatial", "cable_robot.spatial_suspended"}; }

EvaluatorSpec SpatialFrameSpec() {
  return {"spatial_frame", "frame volume, width, depth and height (the anchors' bounding box)", SpatialProblemKinds(), {},
          [](const Settings&, const ProblemSpec& p) { return std::make_unique<Frame>(p); }};
}

EvaluatorSpec SpatialWorkspaceSpec() {
  return {"spatial_workspace",
          "Monte-Carlo share of a pose box that is wrench-feasible under a load box (capacity hyperplanes, common random "
          "numbers)",
          SpatialProblemKinds(),
          JoinSettings(
              {IntervalSetting("region_x", Quantity::kLength, -25 * kMm, 25 * kMm, "required positions in x"),
               IntervalSetting("region_y", Quantity::kLength, -25 * kMm, 25 * kMm, "required positions in y"),
               IntervalSetting("region_z", Quantity::kLength, -25 * kMm, 25 * kMm, "required positions in z"),
               IntervalSetting("region_roll", Quantity::kAngle, -5 * kDeg, 5 * kDeg, "required roll (about x)"),
               IntervalSetting("region_pitch", Quantity::kAngle, -5 * kDeg, 5 * kDeg, "required pitch (about y)"),
               IntervalSetting("region_yaw", Quantity::kAngle, -5 * kDeg, 5 * kDeg, "required yaw (about z)")},
              JoinSettings(SpatialLoadSettings(), MonteCarloSettings(4096, "Monte-Carlo samples of the pose box"))),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<Workspace>(s, p); }, /*monte_carlo=*/true};
}

std::vector<SettingSpec> SpatialLoadSettings() {
  return {NumbersSetting("load_centre", Quantity::kForce, {0.0, 0.0, 0.0},
                         "centre of the force box the cables apply (e.g. body-weight support along +z)"),
          NumbersSetting("load_centre_moment", Quantity::kTorque, {0.0, 0.0, 0.0}, "centre of the moment box"),
          NumbersSetting("load", Quantity::kForce, {20.0, 20.0, 20.0}, "force box half-widths +-Fx, +-Fy, +-Fz", 0),
          NumbersSetting("load_moment", Quantity::kTorque, {2.0, 2.0, 2.0}, "moment box half-widths +-Mx, +-My, +-Mz", 0)};
}

WrenchBox SpatialLoadOf(const Settings& s) {
  WrenchBox box;
  for (int k = 0; k < 3; ++k) {
    box.centre[k] = s.at("load_centre")[k], box.centre[3 + k] = s.at("load_centre_moment")[k];
    box.half[k] = s.at("load")[k], box.half[3 + k] = s.at("load_moment")[k];
  }
  return box;
}

}  // namespace rehabopt::cable_robot
