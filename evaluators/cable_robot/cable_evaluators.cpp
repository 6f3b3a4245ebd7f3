#include "evaluators/cable_robot/cable_evaluators.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "evaluators/cable_robot/workspace_tests.hpp"
#include "evaluators/monte_carlo.hpp"
#include "problems/cable_robot/gait.hpp"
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
  return {NumbersSetting("load", Quantity::kForce, {20.0, 20.0}, "external load box +-Fx, +-Fy on the platform", 0),
          NumberSetting("load_moment", Quantity::kTorque, 2.0, "external moment +-Mz on the platform", 0),
          NumberSetting("mass", Quantity::kMass, 15.0, "effective pelvis mass moved along the gait (assumption)", 0),
          NumberSetting("inertia", Quantity::kInertia, 0.5, "pelvis moment of inertia about the vertical (assumption)", 0),
          NumberSetting("load_factor", Quantity::kDimensionless, 1.5, "margin factor on the gait's inertial wrench", 0, 100),
          CountSetting("gait_samples", 200, 1, "time samples over one gait period (2 s)", 1e5)};
}

std::vector<SettingSpec> RegionSettings() {
  return {IntervalSetting("region_x", Quantity::kLength, -12.5 * kMm, 12.5 * kMm,
                          "required region in x (the paper's ~25 mm square)"),
          IntervalSetting("region_y", Quantity::kLength, -12.5 * kMm, 12.5 * kMm, "required region in y"),
          IntervalSetting("region_theta", Quantity::kAngle, -5 * kDeg, 5 * kDeg, "required orientations")};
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
      : CableEvaluator("workspace_area", problem,
                       {{"paper_area", Quantity::kArea, "the paper's controllable workspace (section 2.2)"},
                        {"closure_area", Quantity::kArea, "wrench-closure workspace"},
                        {"feasible_area", Quantity::kArea, "wrench-feasible workspace under the load box"},
                        {"disagreement_area", Quantity::kArea, "where the paper's test and wrench closure differ"},
                        {"paper_area_se", Quantity::kArea, "standard error of paper_area"},
                        {"closure_area_se", Quantity::kArea, "standard error of closure_area"},
                        {"feasible_area_se", Quantity::kArea, "standard error of feasible_area"},
                        {"disagreement_area_se", Quantity::kArea, "standard error of disagreement_area"}}),
        corners_(LoadCorners(s.at("load"), s.at("load_moment")[0])),
        thetas_(Linspace(s.at("theta")[0], s.at("theta")[1], static_cast<int>(WholeValue(s, "theta_steps")))),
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
    for (int e = 0; e < 4; ++e) {  // event bits in order: paper, closure, feasible, disagree
      out[e] = box * c.Fraction(e);
      out[4 + e] = box * c.StandardError(e);
    }
    return EvalStatus::Ok();
  }

 private:
  std::vector<Eigen::Vector3d> corners_;
  std::vector<double> thetas_;
  long long samples_;
  std::uint64_t seed_;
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

}  // namespace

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
                                    {NumbersSetting("load", Quantity::kForce, {20.0, 20.0}, "external load box +-Fx, +-Fy", 0),
                                     NumberSetting("load_moment", Quantity::kTorque, 2.0, "external moment +-Mz", 0)}),
                       MonteCarloSettings(4096, "Monte-Carlo samples")),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<Coverage>(s, p); }, /*monte_carlo=*/true};
}

EvaluatorSpec WorkspaceAreaSpec() {
  return {"workspace_area",
          "Monte-Carlo areas of the paper's, the wrench-closure and the wrench-feasible workspace",
          PlanarProblemKinds(),
          JoinSettings(
              {IntervalSetting("theta", Quantity::kAngle, 0.0, 0.0, "orientations every point must pass [lower, upper]"),
               CountSetting("theta_steps", 1, 1, "orientations checked across the range", 1000),
               NumbersSetting("load", Quantity::kForce, {20.0, 20.0}, "external load box +-Fx, +-Fy (feasible workspace)", 0),
               NumberSetting("load_moment", Quantity::kTorque, 2.0, "external moment +-Mz", 0)},
              MonteCarloSettings(4000, "Monte-Carlo samples (standard error ~1 % of the frame)")),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<WorkspaceArea>(s, p); }, /*monte_carlo=*/true};
}

EvaluatorSpec GaitCableRatesSpec() {
  return {"gait_cable_rates", "peak cable speed, acceleration and tensions along the gait (Eq. 12)",
          PlanarProblemKinds(), LoadSettings(),
          [](const Settings& s, const ProblemSpec& p) { return std::make_unique<GaitRates>(s, p); }};
}

}  // namespace rehabopt::cable_robot
