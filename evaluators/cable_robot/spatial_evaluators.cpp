#include "evaluators/cable_robot/spatial_evaluators.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "evaluators/cable_robot/interference_shared.hpp"
#include "evaluators/cable_robot/trajectory.hpp"
#include "evaluators/monte_carlo.hpp"
#include "problems/cable_robot/spatial_cable_robot.hpp"
#include "problems/cable_robot/spatial_gait.hpp"
#include "problems/cable_robot/spatial_interference.hpp"
#include "problems/cable_robot/tension_distribution.hpp"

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

// The pose box of the region_* settings: x, y, z, roll, pitch, yaw.
struct PoseBox {
  explicit PoseBox(const Settings& s) {
    int k = 0;
    for (const char* axis : {"region_x", "region_y", "region_z", "region_roll", "region_pitch", "region_yaw"}) {
      lo[k] = s.at(axis)[0], hi[k] = s.at(axis)[1];
      ++k;
    }
  }
  double lo[6], hi[6];
};

class Workspace final : public SpatialEvaluator {
 public:
  Workspace(const Settings& s, const ProblemSpec& problem)
      : SpatialEvaluator("spatial_workspace", problem,
                         {{"fraction", Quantity::kDimensionless, "share of the pose box that is wrench-feasible"},
                          {"standard_error", Quantity::kDimensionless, "Monte-Carlo standard error of fraction"}}),
        samples_(WholeValue(s, "samples")),
        seed_(static_cast<std::uint64_t>(WholeValue(s, "seed"))),
        load_(SpatialLoadOf(s)),
        box_(s) {}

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
          for (int k = 0; k < 6; ++k) pose[k][l] = rng.Uniform(box_.lo[k], box_.hi[k]);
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
  PoseBox box_;
};

}  // namespace

SpatialInterferenceModel SpatialInterferenceModelFrom(const Settings& s) {
  constexpr std::size_t kMaxObstacles = 64;  // bounds each pose's work
  SpatialInterferenceModel model;
  model.cable_diameter = s.at("cable_diameter")[0];
  // obstacle, x, y, z, radius, cables_only per row
  for (const auto& rows : ObstacleRows(s.at("obstacles_file"), 6, 4, "radius and cables_only", kMaxObstacles, kMaxObstacles)) {
    model.obstacles.push_back({{}, rows.front()[4], rows.front()[5] != 0});
    for (const double* row : rows) model.obstacles.back().points.emplace_back(row[1], row[2], row[3]);
  }
  try {
    model.Check();
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    throw SettingError(what.rfind("cable_", 0) == 0 ? "cable_diameter" : "obstacles_file", what);
  }
  return model;
}

std::vector<SettingSpec> SpatialInterferenceSettings() {
  return Requirements({NumberSetting("cable_diameter", Quantity::kLength, 0.004, "every cable's diameter (an assumption: no paper gives one)",
                        1e-4, 0.1),
          NumberSetting("min_clearance", Quantity::kLength, 0.0, "the least clearance a pair may keep: below it they interfere",
                        0, 0.5),
          TableSetting("obstacles_file",
                       {{"obstacle", Quantity::kDimensionless, 1, 1e6, std::nullopt, true},
                        {"x", Quantity::kLength, -100, 100, std::nullopt},
                        {"y", Quantity::kLength, -100, 100, std::nullopt},
                        {"z", Quantity::kLength, -100, 100, std::nullopt},
                        {"radius", Quantity::kLength, 0, 10, std::nullopt},
                        {"cables_only", Quantity::kDimensionless, 0, 1, 0.0, true}},
                       "obstacles, one point per row with the obstacle's number: one row a sphere, two a capsule (a "
                       "post, a rail, a limb), four or more a convex solid (their hull: a box's 8 corners), grown by "
                       "its radius; cables_only = 1: the platform may touch it (the wearer's legs)")});
}

namespace {

class InterferenceShares final : public SpatialEvaluator {
 public:
  InterferenceShares(const Settings& s, const ProblemSpec& problem)
      : SpatialEvaluator("spatial_interference", problem, InterferenceOutputs("the pose box", "two cables")),
        samples_(WholeValue(s, "samples")),
        seed_(static_cast<std::uint64_t>(WholeValue(s, "seed"))),
        load_(SpatialLoadOf(s)),
        box_(s),
        min_clearance_(s.at("min_clearance")[0]),
        width_(s.at("smooth_length")[0]),
        model_(SpatialInterferenceModelFrom(s)) {}

 protected:
  EvalStatus Compute(const SpatialCableRobot& robot, std::span<double> out) const override {
    const SpatialInterferenceChecker checker(robot, model_);
    // The poses are drawn as spatial_workspace draws them (x, y, z, roll, pitch, yaw): with
    // the same seed and region both see the same poses.
    const std::vector<InterferenceTally> tallies = ChunkResults<InterferenceTally>(
        samples_, seed_, 6, [&](long long first, long long last, CounterRng& rng, InterferenceTally& t) {
          SpatialCableData d(robot);
          for (long long i = first; i < last; ++i) {
            double q[6];
            for (int k = 0; k < 6; ++k) q[k] = rng.Uniform(box_.lo[k], box_.hi[k]);
            const Eigen::Vector3d position(q[0], q[1], q[2]);
            const Eigen::Matrix3d rotation = RollPitchYaw(q[3], q[4], q[5]);
            const SpatialInterference f = checker.At(position, rotation, min_clearance_);
            t.Count(f.cables, f.cable_platform, f.obstacle, f.clearance, f.penetration, min_clearance_, width_, [&] {
              return InverseKinematics(robot, d, position, rotation) && WrenchBoxFeasible(robot, d, load_.centre, load_.half);
            });
          }
        });
    InterferenceTally all;
    for (const InterferenceTally& t : tallies) all.Add(t);
    all.Write(out);
    return EvalStatus::Ok();
  }

 private:
  long long samples_;
  std::uint64_t seed_;
  WrenchBox load_;
  PoseBox box_;
  double min_clearance_, width_;
  SpatialInterferenceModel model_;
};

// A trajectory of a spatial platform: the rows of trajectory_file (t, x, y, z, roll, pitch,
// yaw, Fx, Fy, Fz, Mx, My, Mz; trajectory.hpp), or the gait of spatial_gait.hpp at
// gait_samples + 1 times over a stride (as the cable_robot.spatial_gait analysis samples it).
struct SpatialTrajectoryPoint {
  double t;
  SpatialGaitState state;
  Wrench6 wrench;
};

std::vector<SpatialTrajectoryPoint> SpatialTrajectoryFrom(const Settings& s) {
  std::vector<SpatialTrajectoryPoint> out;
  const std::vector<double>& cells = s.at("trajectory_file");
  if (cells.empty()) {
    const SpatialGait gait = SpatialGaitOf(s);
    const int n = static_cast<int>(WholeValue(s, "gait_samples"));
    for (int k = 0; k <= n; ++k) {
      const double t = gait.period * k / n;
      out.push_back({t, gait.At(t), Wrench6::Zero()});
    }
    return out;
  }
  for (const TrajectoryRow& r : ReadTrajectory(cells, 6, 6, "trajectory_file")) {
    SpatialTrajectoryPoint p{r.t, {}, Wrench6(r.wrench.data())};
    SpatialGaitState& g = p.state;
    g.position = Eigen::Vector3d(r.pose.data()), g.velocity = Eigen::Vector3d(r.rate.data());
    g.acceleration = Eigen::Vector3d(r.acceleration.data());
    g.angles = Eigen::Vector3d(r.pose.data() + 3);
    g.rotation = RollPitchYaw(g.angles[0], g.angles[1], g.angles[2]);
    AngularRates(g.angles, Eigen::Vector3d(r.rate.data() + 3), Eigen::Vector3d(r.acceleration.data() + 3), g.omega, g.alpha);
    out.push_back(p);
  }
  return out;
}

class Trajectory final : public SpatialEvaluator {
 public:
  Trajectory(const Settings& s, const ProblemSpec& problem)
      : SpatialEvaluator("spatial_trajectory", problem, TrajectoryOutputs(/*with_accelerations=*/true)),
        points_(SpatialTrajectoryFrom(s)),
        body_(s),
        max_speed_(s.at("max_cable_speed")[0]),
        max_acceleration_(s.at("max_cable_acceleration")[0]),
        min_clearance_(s.at("min_clearance")[0]),
        model_(SpatialInterferenceModelFrom(s)) {}

 protected:
  EvalStatus Compute(const SpatialCableRobot& robot, std::span<double> out) const override {
    const SpatialInterferenceChecker checker(robot, model_);
    SpatialCableData d(robot);
    double margin = INFINITY, vmax = 0, amax = 0, tmax = 0, clearance = INFINITY, penetration = 0;
    long long feasible = 0, free = 0;
    for (const SpatialTrajectoryPoint& p : points_) {
      const SpatialGaitState& g = p.state;
      if (!InverseKinematics(robot, d, g.position, g.rotation)) {
        return EvalStatus::Failure("a cable has zero length at t = " + std::to_string(p.t) + " s");
      }
      vmax = std::max(vmax, CableSpeeds(d, g.velocity, g.omega).cwiseAbs().maxCoeff());
      amax = std::max(amax, CableAccelerations(d, g.velocity, g.omega, g.acceleration, g.alpha).cwiseAbs().maxCoeff());
      const Wrench6 w = body_.WrenchAlong(g) + p.wrench;  // as cable_robot.spatial_gait, and the row's
      const TensionResult tr = DistributeTensions(Eigen::MatrixXd(d.structure), w, robot.t_lower, robot.t_upper);
      margin = std::min(margin, tr.margin);
      feasible += tr.feasible();
      if (tr.feasible()) tmax = std::max(tmax, tr.tensions.maxCoeff());
      const SpatialInterference f = checker.At(g.position, g.rotation, min_clearance_);
      free += !(f.cables || f.cable_platform || f.obstacle);
      clearance = std::min(clearance, f.clearance);
      penetration = std::max(penetration, f.penetration);
    }
    const double n = static_cast<double>(points_.size());
    out[0] = margin, out[1] = feasible / n, out[2] = free / n;
    out[3] = std::isfinite(clearance) ? clearance : 0.0, out[4] = penetration;
    out[5] = vmax, out[6] = amax, out[7] = max_speed_ - vmax, out[8] = max_acceleration_ - amax, out[9] = tmax;
    return EvalStatus::Ok();
  }

 private:
  std::vector<SpatialTrajectoryPoint> points_;
  PlatformBody body_;
  double max_speed_, max_acceleration_, min_clearance_;
  SpatialInterferenceModel model_;
};

std::vector<SettingSpec> PoseBoxSettings() {
  return Requirements({IntervalSetting("region_x", Quantity::kLength, -25 * kMm, 25 * kMm, "required positions in x"),
          IntervalSetting("region_y", Quantity::kLength, -25 * kMm, 25 * kMm, "required positions in y"),
          IntervalSetting("region_z", Quantity::kLength, -25 * kMm, 25 * kMm, "required positions in z"),
          IntervalSetting("region_roll", Quantity::kAngle, -5 * kDeg, 5 * kDeg, "required roll (about x)"),
          IntervalSetting("region_pitch", Quantity::kAngle, -5 * kDeg, 5 * kDeg, "required pitch (about y)"),
          IntervalSetting("region_yaw", Quantity::kAngle, -5 * kDeg, 5 * kDeg, "required yaw (about z)")});
}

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
              PoseBoxSettings(),
              JoinSettings(SpatialLoadSettings(), MonteCarloSettings(4096, "Monte-Carlo samples of the pose box"))),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<Workspace>(s, p); }, /*monte_carlo=*/true};
}

EvaluatorSpec SpatialInterferenceSpec() {
  return {"spatial_interference",
          "Monte-Carlo share of a pose box where cables interfere with each other, the platform or obstacles (spheres, "
          "capsules), the least clearance and a smooth companion (common random numbers)",
          SpatialProblemKinds(),
          JoinSettings(
              JoinSettings(PoseBoxSettings(),
                           JoinSettings(SpatialInterferenceSettings(),
                                        {NumberSetting("smooth_length", Quantity::kLength, 0.005,
                                                       "the smooth output's sigmoid width", 1e-5, 1)})),
              JoinSettings(SpatialLoadSettings(), MonteCarloSettings(4096, "Monte-Carlo poses"))),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<InterferenceShares>(s, p); },
          /*monte_carlo=*/true};
}

EvaluatorSpec SpatialTrajectorySpec() {
  return {"spatial_trajectory",
          "a trajectory of the platform (a CSV of timed 6-D poses and wrenches, or the 3-D gait): tension margin, "
          "interference and cable speeds and accelerations against the motors' limits at every pose",
          SpatialProblemKinds(),
          JoinSettings(
              Requirements({TableSetting("trajectory_file",
                            {{"t", Quantity::kTime, 0, 1e5, std::nullopt},
                             {"x", Quantity::kLength, -100, 100, std::nullopt},
                             {"y", Quantity::kLength, -100, 100, std::nullopt},
                             {"z", Quantity::kLength, -100, 100, std::nullopt},
                             {"roll", Quantity::kAngle, -4 * std::numbers::pi, 4 * std::numbers::pi, std::nullopt},
                             {"pitch", Quantity::kAngle, -4 * std::numbers::pi, 4 * std::numbers::pi, std::nullopt},
                             {"yaw", Quantity::kAngle, -4 * std::numbers::pi, 4 * std::numbers::pi, std::nullopt},
                             {"Fx", Quantity::kForce, -1e6, 1e6, 0.0},
                             {"Fy", Quantity::kForce, -1e6, 1e6, 0.0},
                             {"Fz", Quantity::kForce, -1e6, 1e6, 0.0},
                             {"Mx", Quantity::kTorque, -1e5, 1e5, 0.0},
                             {"My", Quantity::kTorque, -1e5, 1e5, 0.0},
                             {"Mz", Quantity::kTorque, -1e5, 1e5, 0.0}},
                            "the platform's poses in time order (3 to 100,000 rows) and the wrench the cables must "
                            "apply besides its weight, inertia and support (0 when left out); none: the 3-D gait below"),
                            NumberSetting("max_cable_speed", Quantity::kSpeed, 1.0, "the motors' largest cable speed", 0),
                            NumberSetting("max_cable_acceleration", Quantity::kAcceleration, 10.0,
                                          "the motors' largest cable acceleration", 0)}),
              JoinSettings({CountSetting("gait_samples", 200, 2, "time steps of the gait over one stride (without a file)", 1e5)},
                           JoinSettings(SpatialGaitSettings(" of the gait without a file"), SpatialInterferenceSettings()))),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<Trajectory>(s, p); }};
}

std::vector<SettingSpec> SpatialGaitSettings(const std::string& which) {
  return Requirements({NumbersSetting("amplitude", Quantity::kLength, {25 * kMm, 25 * kMm, 25 * kMm},
                         "amplitudes of x (lateral), y (forward), z (vertical)" + which, 0, 0.5),
          NumbersSetting("angle_amplitude", Quantity::kAngle, {5 * kDeg, 5 * kDeg, 5 * kDeg},
                         "amplitudes of roll, pitch, yaw" + which, 0, 45 * kDeg),
          NumberSetting("period", Quantity::kTime, 2.0, "one stride (Eq. 12: 2 s)" + which, 0.1, 100),
          NumberSetting("mass", Quantity::kMass, 15.0, "platform (pelvis and harness) mass (assumption)", 0, 1000),
          NumbersSetting("inertia", Quantity::kInertia, {0.2, 0.2, 0.5},
                         "principal moments of inertia about the platform's x, y, z (assumption)", 0, 100),
          NumbersSetting("gravity", Quantity::kAcceleration, {0.0, 0.0, -9.81}, "gravity in the frame (z up)"),
          NumbersSetting("support", Quantity::kForce, {0.0, 0.0, 0.0},
                         "a constant force the cables apply besides the platform's weight (e.g. body-weight support)")});
}

SpatialGait SpatialGaitOf(const Settings& s) {
  SpatialGait gait;
  gait.amplitude << s.at("amplitude")[0], s.at("amplitude")[1], s.at("amplitude")[2];
  gait.angle_amplitude << s.at("angle_amplitude")[0], s.at("angle_amplitude")[1], s.at("angle_amplitude")[2];
  gait.period = s.at("period")[0];
  return gait;
}

PlatformBody::PlatformBody(const Settings& s) : mass(s.at("mass")[0]) {
  inertia = Eigen::Vector3d(s.at("inertia")[0], s.at("inertia")[1], s.at("inertia")[2]).asDiagonal();
  gravity << s.at("gravity")[0], s.at("gravity")[1], s.at("gravity")[2];
  support << s.at("support")[0], s.at("support")[1], s.at("support")[2];
}

Wrench6 PlatformBody::WrenchAlong(const SpatialGaitState& g) const {
  const Eigen::Matrix3d in_frame = g.rotation * inertia * g.rotation.transpose();
  Wrench6 w;
  w << mass * (g.acceleration - gravity) + support, in_frame * g.alpha + g.omega.cross(in_frame * g.omega);
  return w;
}

std::vector<SettingSpec> SpatialLoadSettings() {
  return Requirements({NumbersSetting("load_centre", Quantity::kForce, {0.0, 0.0, 0.0},
                         "centre of the force box the cables apply (e.g. body-weight support along +z)"),
          NumbersSetting("load_centre_moment", Quantity::kTorque, {0.0, 0.0, 0.0}, "centre of the moment box"),
          NumbersSetting("load", Quantity::kForce, {20.0, 20.0, 20.0}, "force box half-widths +-Fx, +-Fy, +-Fz", 0),
          NumbersSetting("load_moment", Quantity::kTorque, {2.0, 2.0, 2.0}, "moment box half-widths +-Mx, +-My, +-Mz", 0)});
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
