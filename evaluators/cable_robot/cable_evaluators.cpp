#include "evaluators/cable_robot/cable_evaluators.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "evaluators/cable_robot/interference_shared.hpp"
#include "evaluators/cable_robot/trajectory.hpp"
#include "evaluators/cable_robot/workspace_tests.hpp"
#include "evaluators/monte_carlo.hpp"
#include "problems/cable_robot/gait.hpp"
#include "problems/cable_robot/interference.hpp"
#include "problems/cable_robot/tension.hpp"

namespace rehabopt::cable_robot {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kMm = 1e-3;

std::string PoseText(const Eigen::Vector3d& pose) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.1f mm, %.1f mm, %.2f deg)", pose.x() / kMm, pose.y() / kMm, pose.z() / kDeg);
  return buf;
}

// The smallest tension margin over the wrenches at one pose; a failure status when the
// pose leaves the frame or the structure matrix is singular there.
EvalStatus PoseMargin(const CableRobotModel& m, CableRobotData& d, const Eigen::Vector3d& pose,
                      const std::vector<Eigen::Vector3d>& wrenches, double& margin) {
  if (!PlacePlatform(m, d, pose)) {
    return EvalStatus::Failure("the platform leaves the frame at pose " + PoseText(pose));
  }
  const std::optional<double> smallest = SmallestTensionMargin(m, d, wrenches);
  if (!smallest) return EvalStatus::Failure("singular structure matrix at pose " + PoseText(pose));
  margin = std::min(margin, *smallest);
  return EvalStatus::Ok();
}

// The base of every cable evaluator: the robot from the parameters, failures as status.
class CableEvaluator : public Evaluator {
 public:
  CableEvaluator(std::string name, const ProblemSpec& problem, std::vector<OutputSpec> outputs)
      : Evaluator(std::move(name), static_cast<int>(problem.parameters.size()), std::move(outputs),
                  ThreadSafety::kFull),
        layout_(PlanarLayoutOf(problem)) {}

 protected:
  EvalStatus DoEval(std::span<const double> p, std::span<double> out) const final {
    CableRobotModel model;
    try {
      model = layout_.RobotFrom(p);
    } catch (const std::invalid_argument& e) {
      return EvalStatus::Failure(name() + ": " + e.what());
    }
    return Compute(model, out);
  }
  virtual EvalStatus Compute(const CableRobotModel& model, std::span<double> out) const = 0;

 private:
  PlanarLayout layout_;
};

class Geometry final : public CableEvaluator {
 public:
  explicit Geometry(const ProblemSpec& problem)
      : CableEvaluator("cable_geometry", problem,
                       {{"footprint", Quantity::kArea, "area of the frame (the anchors' convex hull)"},
                        {"width", Quantity::kLength, "frame extent in x"},
                        {"depth", Quantity::kLength, "frame extent in y"}}) {}

 protected:
  EvalStatus Compute(const CableRobotModel& m, std::span<double> out) const override {
    double area = 0;
    for (Eigen::Index k = 0; k < m.hull.cols(); ++k) {
      const Eigen::Vector2d a = m.hull.col(k), b = m.hull.col((k + 1) % m.hull.cols());
      area += 0.5 * (a.x() * b.y() - a.y() * b.x());
    }
    out[0] = area;
    out[1] = m.hull.row(0).maxCoeff() - m.hull.row(0).minCoeff();
    out[2] = m.hull.row(1).maxCoeff() - m.hull.row(1).minCoeff();
    return EvalStatus::Ok();
  }
};

// Settings shared by the evaluators that load the platform.
struct Loads {
  std::vector<Eigen::Vector3d> corners;
  double mass, inertia, factor;
  int gait_samples;

  explicit Loads(const Settings& s)
      : corners(LoadCorners(s.at("load"), s.at("load_moment")[0])),
        mass(s.at("mass")[0]),
        inertia(s.at("inertia")[0]),
        factor(s.at("load_factor")[0]),
        gait_samples(static_cast<int>(WholeValue(s, "gait_samples"))) {}

  Eigen::Vector3d GaitWrench(const GaitState& g) const {
    return factor * Eigen::Vector3d(mass * g.acceleration.x(), mass * g.acceleration.y(), inertia * g.acceleration.z());
  }
};

std::vector<SettingSpec> LoadSettings() {
  return JoinSettings(
      Requirements(
          {NumbersSetting("load", Quantity::kForce, {20.0, 20.0}, "external load box +-Fx, +-Fy on the platform", 0),
           NumberSetting("load_moment", Quantity::kTorque, 2.0, "external moment +-Mz on the platform", 0),
           NumberSetting("mass", Quantity::kMass, 15.0, "effective pelvis mass moved along the gait (assumption)", 0),
           NumberSetting("inertia", Quantity::kInertia, 0.5, "pelvis moment of inertia about the vertical (assumption)", 0),
           NumberSetting("load_factor", Quantity::kDimensionless, 1.5, "margin factor on the gait's inertial wrench", 0,
                         100)}),
      {CountSetting("gait_samples", 200, 1, "time samples over one gait period (2 s)", 1e5)});
}

std::vector<SettingSpec> RegionSettings() {
  return Requirements({IntervalSetting("region_x", Quantity::kLength, -12.5 * kMm, 12.5 * kMm,
                          "required region in x (the paper's ~25 mm square)"),
          IntervalSetting("region_y", Quantity::kLength, -12.5 * kMm, 12.5 * kMm, "required region in y"),
          IntervalSetting("region_theta", Quantity::kAngle, -5 * kDeg, 5 * kDeg, "required orientations")});
}

class TensionFeasibility final : public CableEvaluator {
 public:
  TensionFeasibility(const Settings& s, const ProblemSpec& problem)
      : CableEvaluator("tension_feasibility", problem,
                       {{"margin", Quantity::kForce, "smallest tension margin, region and gait (negative: infeasible)"},
                        {"region_margin", Quantity::kForce, "smallest margin over the region grid under the load box"},
                        {"gait_margin", Quantity::kForce, "smallest margin along the gait"}}),
        loads_(s) {
    const int nodes = static_cast<int>(WholeValue(s, "region_nodes"));
    for (double x : Linspace(s.at("region_x")[0], s.at("region_x")[1], nodes)) {
      for (double y : Linspace(s.at("region_y")[0], s.at("region_y")[1], nodes)) {
        for (double t : Linspace(s.at("region_theta")[0], s.at("region_theta")[1], nodes)) region_.emplace_back(x, y, t);
      }
    }
  }

 protected:
  EvalStatus Compute(const CableRobotModel& m, std::span<double> out) const override {
    CableRobotData d(m);
    double region = INFINITY, gait = INFINITY;
    for (const Eigen::Vector3d& pose : region_) {
      if (EvalStatus st = PoseMargin(m, d, pose, loads_.corners, region); !st.ok()) return st;
    }
    for (int k = 0; k < loads_.gait_samples; ++k) {
      const GaitState g = PaperGait(kPaperGaitPeriod * k / loads_.gait_samples);
      if (EvalStatus st = PoseMargin(m, d, g.pose, {loads_.GaitWrench(g)}, gait); !st.ok()) return st;
    }
    out[0] = std::min(region, gait);
    out[1] = region;
    out[2] = gait;
    return EvalStatus::Ok();
  }

 private:
  Loads loads_;
  std::vector<Eigen::Vector3d> region_;
};

class Coverage final : public CableEvaluator {
 public:
  Coverage(const Settings& s, const ProblemSpec& problem)
      : CableEvaluator("cable_workspace_coverage", problem,
                       {{"fraction", Quantity::kDimensionless, "share of the required region that is wrench-feasible"},
                        {"standard_error", Quantity::kDimensionless, "Monte-Carlo standard error of fraction"}}),
        corners_(LoadCorners(s.at("load"), s.at("load_moment")[0])),
        x_(s.at("region_x")),
        y_(s.at("region_y")),
        theta_(s.at("region_theta")),
        samples_(WholeValue(s, "samples")),
        seed_(static_cast<std::uint64_t>(WholeValue(s, "seed"))) {}

 protected:
  EvalStatus Compute(const CableRobotModel& m, std::span<double> out) const override {
    const WorkspaceSampler sampler(m);
    const EventCounts c = CountEventsInRanges(samples_, seed_, WorkspaceSampler::kFeasibleDraws,
                                              [&](CounterRng& rng, long long n, unsigned* events) {
      sampler.FeasibleBlock(rng, n, {x_[0], x_[1]}, {y_[0], y_[1]}, {theta_[0], theta_[1]}, corners_, events);
    });
    out[0] = c.Fraction(0);
    out[1] = c.StandardError(0);
    return EvalStatus::Ok();
  }

 private:
  std::vector<Eigen::Vector3d> corners_;
  std::vector<double> x_, y_, theta_;
  long long samples_;
  std::uint64_t seed_;
};

class WorkspaceArea final : public CableEvaluator {
 public:
  WorkspaceArea(const Settings& s, const ProblemSpec& problem)
      : CableEvaluator("workspace_area", problem, Outputs(PaperOutputs(s, problem))),
        paper_(PaperOutputs(s, problem)),
        corners_(LoadCorners(s.at("load"), s.at("load_moment")[0])),
        thetas_(Linspace(s.at("region_theta")[0], s.at("region_theta")[1], static_cast<int>(WholeValue(s, "theta_steps")))),
        samples_(WholeValue(s, "samples")),
        seed_(static_cast<std::uint64_t>(WholeValue(s, "seed"))) {}

 protected:
  EvalStatus Compute(const CableRobotModel& m, std::span<double> out) const override {
    const Eigen::Vector2d lo = m.hull.rowwise().minCoeff(), hi = m.hull.rowwise().maxCoeff();
    const double box = (hi - lo).prod();
    const WorkspaceSampler sampler(m);
    const EventCounts c = CountEventsInRanges(samples_, seed_, WorkspaceSampler::kClassifyDraws,
                                              [&](CounterRng& rng, long long n, unsigned* events) {
      sampler.ClassifyBlock(rng, n, lo, hi, thetas_, corners_, events);
    });
    // Event bits in order: paper, closure, feasible, disagree; without the paper's outputs
    // only closure and feasible.
    const std::vector<int> events = paper_ ? std::vector<int>{0, 1, 2, 3} : std::vector<int>{1, 2};
    const std::size_t n = events.size();
    for (std::size_t k = 0; k < n; ++k) {
      out[k] = box * c.Fraction(events[k]);
      out[n + k] = box * c.StandardError(events[k]);
    }
    return EvalStatus::Ok();
  }

 private:
  static std::vector<OutputSpec> Outputs(bool paper) {
    std::vector<OutputSpec> areas, errors;
    auto add = [&](const char* name, const char* description) {
      areas.push_back({name, Quantity::kArea, description});
      errors.push_back({std::string(name) + "_se", Quantity::kArea, std::string("standard error of ") + name});
    };
    if (paper) add("paper_area", "the paper's controllable workspace (section 2.2)");
    add("closure_area", "wrench-closure workspace");
    add("feasible_area", "wrench-feasible workspace under the load box");
    if (paper) add("disagreement_area", "where the paper's test and wrench closure differ");
    areas.insert(areas.end(), errors.begin(), errors.end());
    return areas;
  }

  bool paper_;
  std::vector<Eigen::Vector3d> corners_;
  std::vector<double> thetas_;
  long long samples_;
  std::uint64_t seed_;
};

class CableInterference final : public CableEvaluator {
 public:
  CableInterference(const Settings& s, const ProblemSpec& problem)
      : CableEvaluator("cable_interference", problem,
                       InterferenceOutputs("the required region's poses", "two cables of one layer")),
        corners_(LoadCorners(s.at("load"), s.at("load_moment")[0])),
        x_(s.at("region_x")),
        y_(s.at("region_y")),
        theta_(s.at("region_theta")),
        samples_(WholeValue(s, "samples")),
        seed_(static_cast<std::uint64_t>(WholeValue(s, "seed"))),
        min_clearance_(s.at("min_clearance")[0]),
        width_(s.at("smooth_length")[0]),
        model_(InterferenceModelFrom(s, PlanarLayoutOf(problem))) {}

 protected:
  EvalStatus Compute(const CableRobotModel& m, std::span<double> out) const override {
    const InterferenceChecker checker(m, model_);  // the model was checked for this many cables
    // The poses are drawn as cable_workspace_coverage draws them (x, y, theta): with the same
    // seed and region both see the same poses.
    const std::vector<InterferenceTally> tallies = ChunkResults<InterferenceTally>(
        samples_, seed_, WorkspaceSampler::kFeasibleDraws, [&](long long first, long long last, CounterRng& rng, InterferenceTally& t) {
          CableRobotData d(m);
          for (long long i = first; i < last; ++i) {
            const double x = rng.Uniform(x_[0], x_[1]), y = rng.Uniform(y_[0], y_[1]), theta = rng.Uniform(theta_[0], theta_[1]);
            const Eigen::Vector3d pose(x, y, theta);
            if (!PlacePlatform(m, d, pose)) {
              t.CountOutside();
              continue;
            }
            const Interference f = checker.At(d, pose, min_clearance_);
            t.Count(f.cables, f.cable_platform, f.obstacle, f.clearance, f.penetration, min_clearance_, width_,
                    [&] { return AllTensionsFeasible(m, d, corners_); });
          }
        });
    InterferenceTally all;
    for (const InterferenceTally& t : tallies) all.Add(t);
    all.Write(out);
    return EvalStatus::Ok();
  }

 private:
  std::vector<Eigen::Vector3d> corners_;
  std::vector<double> x_, y_, theta_;
  long long samples_;
  std::uint64_t seed_;
  double min_clearance_, width_;
  InterferenceModel model_;
};

class GaitRates final : public CableEvaluator {
 public:
  GaitRates(const Settings& s, const ProblemSpec& problem)
      : CableEvaluator("gait_cable_rates", problem,
                       {{"peak_speed", Quantity::kSpeed, "largest |cable speed| along the gait"},
                        {"peak_acceleration", Quantity::kAcceleration, "largest |cable acceleration| along the gait"},
                        {"peak_tension", Quantity::kForce, "largest minimum-norm tension along the gait"},
                        {"lowest_tension", Quantity::kForce, "smallest minimum-norm tension along the gait"}}),
        loads_(s) {}

 protected:
  EvalStatus Compute(const CableRobotModel& m, std::span<double> out) const override {
    CableRobotData d(m);
    Eigen::VectorXd v(m.num_cables()), a(m.num_cables());
    double vmax = 0, amax = 0, tmax = 0, tmin = INFINITY;
    for (int k = 0; k < loads_.gait_samples; ++k) {
      const GaitState g = PaperGait(kPaperGaitPeriod * k / loads_.gait_samples);
      if (!PlacePlatform(m, d, g.pose)) {
        return EvalStatus::Failure("the platform leaves the frame at gait pose " + PoseText(g.pose));
      }
      CableRates(d, g.twist, g.acceleration, v, a);
      vmax = std::max(vmax, v.cwiseAbs().maxCoeff());
      amax = std::max(amax, a.cwiseAbs().maxCoeff());
      const TensionResult t = DistributeTensions(m, d, loads_.GaitWrench(g));
      if (t.status == TensionResult::Status::kSingular) return EvalStatus::Failure("singular structure matrix on the gait");
      if (t.tensions.size() == 0) {  // a tension solver that failed: nothing to report at this pose
        return EvalStatus::Failure("no tensions at gait pose " + PoseText(g.pose) + ": " + t.message);
      }
      tmax = std::max(tmax, t.tensions.maxCoeff());
      tmin = std::min(tmin, t.tensions.minCoeff());
    }
    out[0] = vmax, out[1] = amax, out[2] = tmax, out[3] = tmin;
    return EvalStatus::Ok();
  }

 private:
  Loads loads_;
};

// One row of a trajectory: the pose, its first and second time derivatives, and the wrench
// the cables must apply besides the platform's inertia.
struct TrajectoryPoint {
  double t;
  GaitState state;
  Eigen::Vector3d wrench;
};

// The points of trajectory_file (t, x, y, theta, Fx, Fy, Mz per row; trajectory.hpp); the
// paper's gait (Eq. 12, exact derivatives) at gait_samples times when the file is not given.
std::vector<TrajectoryPoint> TrajectoryFrom(const Settings& s) {
  const std::vector<double>& cells = s.at("trajectory_file");
  std::vector<TrajectoryPoint> out;
  if (cells.empty()) {
    const int n = static_cast<int>(WholeValue(s, "gait_samples"));
    for (int k = 0; k < n; ++k) {
      const double t = kPaperGaitPeriod * k / n;
      out.push_back({t, PaperGait(t), Eigen::Vector3d::Zero()});
    }
    return out;
  }
  for (const TrajectoryRow& r : ReadTrajectory(cells, 3, 3, "trajectory_file")) {
    out.push_back({r.t,
                   {Eigen::Vector3d(r.pose.data()), Eigen::Vector3d(r.rate.data()), Eigen::Vector3d(r.acceleration.data())},
                   Eigen::Vector3d(r.wrench.data())});
  }
  return out;
}

class CableTrajectory final : public CableEvaluator {
 public:
  CableTrajectory(const Settings& s, const ProblemSpec& problem)
      : CableEvaluator("cable_trajectory", problem, TrajectoryOutputs(/*with_accelerations=*/true)),
        points_(TrajectoryFrom(s)),
        mass_(s.at("mass")[0]),
        inertia_(s.at("inertia")[0]),
        factor_(s.at("load_factor")[0]),
        max_speed_(s.at("max_cable_speed")[0]),
        max_acceleration_(s.at("max_cable_acceleration")[0]),
        min_clearance_(s.at("min_clearance")[0]),
        model_(InterferenceModelFrom(s, PlanarLayoutOf(problem))) {}

 protected:
  EvalStatus Compute(const CableRobotModel& m, std::span<double> out) const override {
    const InterferenceChecker checker(m, model_);  // the model was checked for this many cables
    CableRobotData d(m);
    Eigen::VectorXd v(m.num_cables()), a(m.num_cables());
    double margin = INFINITY, vmax = 0, amax = 0, tmax = 0, clearance = INFINITY, penetration = 0;
    long long feasible = 0, free = 0;
    for (const TrajectoryPoint& p : points_) {
      const GaitState& g = p.state;
      const Eigen::Vector3d wrench =
          factor_ * Eigen::Vector3d(mass_ * g.acceleration.x(), mass_ * g.acceleration.y(), inertia_ * g.acceleration.z()) +
          p.wrench;
      double here = INFINITY;
      if (EvalStatus st = PoseMargin(m, d, g.pose, {wrench}, here); !st.ok()) {
        return EvalStatus::Failure(st.message + " (t = " + std::to_string(p.t) + " s)");
      }
      margin = std::min(margin, here);
      feasible += here >= 0;
      CableRates(d, g.twist, g.acceleration, v, a);
      vmax = std::max(vmax, v.cwiseAbs().maxCoeff());
      amax = std::max(amax, a.cwiseAbs().maxCoeff());
      const TensionResult t = DistributeTensions(m, d, wrench);
      if (t.tensions.size()) tmax = std::max(tmax, t.tensions.maxCoeff());
      const Interference f = checker.At(d, g.pose, min_clearance_);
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
  std::vector<TrajectoryPoint> points_;
  double mass_, inertia_, factor_, max_speed_, max_acceleration_, min_clearance_;
  InterferenceModel model_;
};

}  // namespace

SettingSpec PaperOutputsSetting() {
  return ChoiceSetting("paper_outputs", {"auto", "on", "off"}, 0,
                       "the paper's test (section 2.2) and its areas: auto reports them for the paper's robot "
                       "(cable_robot.planar_rectangle) only");
}

bool PaperOutputs(const Settings& s, const ProblemSpec& problem) {
  const int choice = static_cast<int>(s.at("paper_outputs")[0]);
  return choice == 1 || (choice == 0 && problem.kind == "cable_robot.planar_rectangle");
}

std::vector<std::string> PlanarProblemKinds() { return {"cable_robot.planar_rectangle", "cable_robot.planar"}; }

std::vector<Eigen::Vector3d> LoadCorners(const std::vector<double>& load, double moment) {
  std::vector<Eigen::Vector3d> corners;
  for (double sx : {-1.0, 1.0}) {
    for (double sy : {-1.0, 1.0}) {
      for (double sm : {-1.0, 1.0}) corners.emplace_back(sx * load[0], sy * load[1], sm * moment);
    }
  }
  return corners;
}

InterferenceModel InterferenceModelFrom(const Settings& s, const PlanarLayout& layout) {
  constexpr std::size_t kMaxObstacles = 64, kMaxObstaclePoints = 64;  // bounds each pose's work
  InterferenceModel model;
  model.cable_diameter = s.at("cable_diameter")[0];
  const std::vector<double>& layers = s.at("cable_layers");
  for (const double l : layers) {
    if (l != std::floor(l) || l < 0 || l > 63) {
      throw SettingError("cable_layers", "cable_layers must be whole numbers from 0 to 63, got " + std::to_string(l));
    }
  }
  if (layers.size() == 1) {
    model.layers.assign(layout.cables, static_cast<int>(layers[0]));
  } else {
    model.layers.assign(layers.begin(), layers.end());
  }
  // obstacle, x, y, radius per row
  for (const auto& rows : ObstacleRows(s.at("obstacles_file"), 4, 3, "radius", kMaxObstacles, kMaxObstaclePoints)) {
    model.obstacles.push_back({{}, rows.front()[3]});
    for (const double* row : rows) model.obstacles.back().points.emplace_back(row[1], row[2]);
  }
  try {
    model.Check(layout.cables);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    throw SettingError(what.rfind("cable_", 0) == 0 ? what.substr(0, what.find(' ')) : "obstacles_file", what);
  }
  return model;
}

std::vector<SettingSpec> InterferenceSettings() {
  return Requirements({NumberSetting("cable_diameter", Quantity::kLength, 0.004, "every cable's diameter (an assumption: the paper gives none)",
                        1e-4, 0.1),
          ListSetting("cable_layers", Quantity::kDimensionless, {0},
                      "each cable's layer (a height; cables of different layers pass over each other): one for every "
                      "cable, or one per cable, whole numbers 0-63",
                      0, 63),
          NumberSetting("min_clearance", Quantity::kLength, 0.0, "the least clearance a pair may keep: below it they interfere",
                        0, 0.5),
          TableSetting("obstacles_file",
                       {{"obstacle", Quantity::kDimensionless, 1, 1e6, std::nullopt, true},
                        {"x", Quantity::kLength, -100, 100, std::nullopt},
                        {"y", Quantity::kLength, -100, 100, std::nullopt},
                        {"radius", Quantity::kLength, 0, 10, 0.0}},
                       "obstacles, one point per row with the obstacle's number: one row a disc, two a capsule, three or "
                       "more a simple polygon in order, each grown by its radius")});
}

EvaluatorSpec CableGeometrySpec() {
  return {"cable_geometry", "frame footprint, width and depth", PlanarProblemKinds(), {},
          [](const Settings&, const ProblemSpec& p) { return std::make_unique<Geometry>(p); }};
}

EvaluatorSpec TensionFeasibilitySpec() {
  return {"tension_feasibility",
          "smallest tension margin over the required region (grid, load box) and along the gait (Eq. 12)",
          PlanarProblemKinds(),
          JoinSettings(JoinSettings(RegionSettings(), {CountSetting("region_nodes", 5, 1, "grid nodes per region axis (nodes^3 poses)", 100)}),
               LoadSettings()),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<TensionFeasibility>(s, p); }};
}

EvaluatorSpec CableWorkspaceCoverageSpec() {
  return {"cable_workspace_coverage",
          "Monte-Carlo share of the required region that is wrench-feasible (common random numbers)",
          PlanarProblemKinds(),
          JoinSettings(JoinSettings(RegionSettings(),
                                    Requirements({NumbersSetting("load", Quantity::kForce, {20.0, 20.0},
                                                                 "external load box +-Fx, +-Fy", 0),
                                                  NumberSetting("load_moment", Quantity::kTorque, 2.0,
                                                                "external moment +-Mz", 0)})),
                       MonteCarloSettings(4096, "Monte-Carlo samples")),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<Coverage>(s, p); }, /*monte_carlo=*/true};
}

EvaluatorSpec WorkspaceAreaSpec() {
  return {"workspace_area",
          "Monte-Carlo areas of the wrench-closure and the wrench-feasible workspace (and the paper's, for its robot)",
          PlanarProblemKinds(),
          JoinSettings(
              JoinSettings(
                  Requirements({Formerly("theta", IntervalSetting("region_theta", Quantity::kAngle, -5 * kDeg, 5 * kDeg,
                                                                  "required orientations: every point must pass them all")),
                                NumbersSetting("load", Quantity::kForce, {20.0, 20.0},
                                               "external load box +-Fx, +-Fy (feasible workspace)", 0),
                                NumberSetting("load_moment", Quantity::kTorque, 2.0, "external moment +-Mz", 0)}),
                  {CountSetting("theta_steps", 11, 1, "orientations checked across region_theta", 1000),
                   PaperOutputsSetting()}),
              MonteCarloSettings(4000, "Monte-Carlo samples (standard error ~1 % of the frame)")),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<WorkspaceArea>(s, p); }, /*monte_carlo=*/true};
}

EvaluatorSpec CableInterferenceSpec() {
  return {"cable_interference",
          "Monte-Carlo share of the required region where cables interfere with each other, the platform or obstacles "
          "(common random numbers), the least clearance and a smooth companion",
          PlanarProblemKinds(),
          JoinSettings(
              JoinSettings(JoinSettings(JoinSettings(RegionSettings(), InterferenceSettings()),
                                        {NumberSetting("smooth_length", Quantity::kLength, 0.005,
                                                       "the smooth output's sigmoid width", 1e-5, 1)}),
                           Requirements({NumbersSetting("load", Quantity::kForce, {20.0, 20.0},
                                                        "external load box +-Fx, +-Fy (free_and_feasible)", 0),
                                         NumberSetting("load_moment", Quantity::kTorque, 2.0, "external moment +-Mz", 0)})),
              MonteCarloSettings(4096, "Monte-Carlo poses")),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<CableInterference>(s, p); },
          /*monte_carlo=*/true};
}

EvaluatorSpec CableTrajectorySpec() {
  return {"cable_trajectory",
          "a trajectory of the platform (a CSV of timed poses and wrenches, or the paper's gait): tension margin, "
          "interference and cable speeds and accelerations against the motors' limits at every pose",
          PlanarProblemKinds(),
          JoinSettings(
                  Requirements({TableSetting("trajectory_file",
                                {{"t", Quantity::kTime, 0, 1e5, std::nullopt},
                                 {"x", Quantity::kLength, -100, 100, std::nullopt},
                                 {"y", Quantity::kLength, -100, 100, std::nullopt},
                                 {"theta", Quantity::kAngle, -4 * std::numbers::pi, 4 * std::numbers::pi, std::nullopt},
                                 {"Fx", Quantity::kForce, -1e6, 1e6, 0.0},
                                 {"Fy", Quantity::kForce, -1e6, 1e6, 0.0},
                                 {"Mz", Quantity::kTorque, -1e5, 1e5, 0.0}},
                                "the platform's poses in time order (3 to 100,000 rows) and the wrench the cables must "
                                "apply besides its inertia (Fx, Fy, Mz; 0 when left out); none: the paper's gait (Eq. 12) "
                                "at gait_samples times"),
                   NumberSetting("mass", Quantity::kMass, 15.0, "the platform's moved mass (the pelvis's; assumption)", 0),
                   NumberSetting("inertia", Quantity::kInertia, 0.5, "its moment of inertia about the vertical (assumption)", 0),
                   NumberSetting("load_factor", Quantity::kDimensionless, 1.5, "margin factor on the inertial wrench", 0, 100),
                   NumberSetting("max_cable_speed", Quantity::kSpeed, 1.0, "the motors' largest cable speed", 0),
                   NumberSetting("max_cable_acceleration", Quantity::kAcceleration, 10.0,
                                 "the motors' largest cable acceleration", 0)}),
                  JoinSettings({CountSetting("gait_samples", 200, 1, "time samples of the paper's gait when no file is given", 1e5)},
                               InterferenceSettings())),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<CableTrajectory>(s, p); }};
}

EvaluatorSpec GaitCableRatesSpec() {
  return {"gait_cable_rates", "peak cable speed, acceleration and tensions along the gait (Eq. 12)",
          PlanarProblemKinds(), LoadSettings(),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<GaitRates>(s, p); }};
}

}  // namespace rehabopt::cable_robot
