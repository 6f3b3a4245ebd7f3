// `cable_trajectory`: the paper's gait as its built-in trajectory gives tension_feasibility's
// gait margin and gait_cable_rates's peaks bit for bit; the gait written as a CSV of poses
// (on uneven times) gives them within the finite differences' error; a row's wrench is
// balanced as the tension test balances it pose by pose; bad trajectories are refused by row.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "evaluators/analysis.hpp"
#include "evaluators/registry.hpp"
#include "problems/cable_robot/gait.hpp"
#include "problems/cable_robot/interference.hpp"
#include "problems/cable_robot/planar_cable_robot.hpp"
#include "problems/cable_robot/spatial_cable_robot.hpp"
#include "problems/cable_robot/spatial_gait.hpp"
#include "problems/cable_robot/tension.hpp"
#include "problems/registry.hpp"
#include "spatial_box.hpp"

namespace rehabopt::cable_robot {
namespace {

const std::vector<double> kPaper{1, 1, 0.1, 0.25, 10, 500};  // cable_paper.toml's robot (b = 1000 mm)

std::vector<double> Eval(const std::string& evaluator, const Settings& overrides = {}) {
  const EvaluatorSpec* spec = FindEvaluator(evaluator);
  Settings s = spec->Defaults();
  for (const auto& [k, v] : overrides) s[k] = v;
  const auto e = spec->Make(s, *SmallestProblem("cable_robot.planar_rectangle"));
  std::vector<double> out(e->outputs().size());
  const EvalStatus status = e->Eval(kPaper, out);
  EXPECT_TRUE(status.ok()) << status.message;
  return out;
}

std::size_t Output(const std::string& evaluator, const std::string& name) {
  const auto e = FindEvaluator(evaluator)->Make(FindEvaluator(evaluator)->Defaults());
  for (std::size_t k = 0; k < e->outputs().size(); ++k) {
    if (e->outputs()[k].name == name) return k;
  }
  ADD_FAILURE() << name;
  return 0;
}

// The gait's rows (t, x, y, theta, Fx, Fy, Mz) at `times`.
std::vector<double> GaitRows(const std::vector<double>& times, const Eigen::Vector3d& wrench = Eigen::Vector3d::Zero()) {
  std::vector<double> cells;
  for (const double t : times) {
    const Eigen::Vector3d p = PaperGait(t).pose;
    cells.insert(cells.end(), {t, p.x(), p.y(), p.z(), wrench.x(), wrench.y(), wrench.z()});
  }
  return cells;
}

TEST(CableTrajectory, ThePapersGaitIsItsBuiltInTrajectoryWithItsNumbersUnchanged) {
  const std::vector<double> gait = Eval("cable_trajectory");
  EXPECT_EQ(gait[Output("cable_trajectory", "margin")], Eval("tension_feasibility")[2]);  // gait_margin
  const std::vector<double> rates = Eval("gait_cable_rates");
  EXPECT_EQ(gait[Output("cable_trajectory", "peak_speed")], rates[0]);
  EXPECT_EQ(gait[Output("cable_trajectory", "peak_acceleration")], rates[1]);
  EXPECT_EQ(gait[Output("cable_trajectory", "feasible")], 1.0);
  EXPECT_EQ(gait[Output("cable_trajectory", "interference_free")], 1.0);
  EXPECT_NEAR(gait[Output("cable_trajectory", "speed_reserve")], 1.0 - rates[0], 1e-15);
}

// Two periods of the gait, sampled every 1 ms with each time moved by up to 0.3 ms: the
// speeds from the quadratic through neighbouring rows are within O(h^2) of the exact ones
// (about 1e-6 m/s here), the accelerations within O(h) at the ends (about 1e-2 m/s^2).
TEST(CableTrajectory, TheGaitAsACsvOfPosesGivesItsNumbersWithinTheDifferencesError) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-3e-4, 3e-4);
  std::vector<double> times;
  for (int k = 0; k <= 4000; ++k) times.push_back(1e-3 * k + (k > 0 && k < 4000 ? jitter(rng) : 0.0));
  const std::vector<double> csv = Eval("cable_trajectory", {{"trajectory_file", GaitRows(times)}});
  const std::vector<double> exact = Eval("cable_trajectory", {{"gait_samples", {4000}}});
  EXPECT_NEAR(csv[Output("cable_trajectory", "peak_speed")], exact[Output("cable_trajectory", "peak_speed")], 1e-5);
  EXPECT_NEAR(csv[Output("cable_trajectory", "peak_acceleration")], exact[Output("cable_trajectory", "peak_acceleration")],
              2e-2);
  EXPECT_NEAR(csv[Output("cable_trajectory", "margin")], exact[Output("cable_trajectory", "margin")], 0.05);
  EXPECT_EQ(csv[Output("cable_trajectory", "feasible")], 1.0);
}

// A row's wrench (60 N along x and 4 N m, without inertia: mass and inertia 0) is what the
// tension test balances at each pose: the margin is the least of SmallestTensionMargin's.
TEST(CableTrajectory, ARowsWrenchIsBalancedAsTheTensionTestBalancesIt) {
  std::vector<double> times;
  for (int k = 0; k < 50; ++k) times.push_back(0.04 * k);
  const Eigen::Vector3d w(60, 0, 4);
  const std::vector<double> out =
      Eval("cable_trajectory", {{"trajectory_file", GaitRows(times, w)}, {"mass", {0}}, {"inertia", {0}}});
  const CableRobotModel m = CableRobotModel::Rectangle(1, 1, 0.1, 0.25, 10, 500);
  CableRobotData d(m);
  double least = INFINITY;
  for (const double t : times) {
    ASSERT_TRUE(PlacePlatform(m, d, PaperGait(t).pose));
    least = std::min(least, *SmallestTensionMargin(m, d, {w}));
  }
  EXPECT_EQ(out[Output("cable_trajectory", "margin")], least);
  EXPECT_LT(least, Eval("cable_trajectory", {{"trajectory_file", GaitRows(times)}, {"mass", {0}}, {"inertia", {0}}})[0]);
}

TEST(CableTrajectory, BadTrajectoriesAreRefusedByRow) {
  auto refused = [](const std::vector<double>& cells) {
    Settings s = FindEvaluator("cable_trajectory")->Defaults();
    s["trajectory_file"] = cells;
    try {
      FindEvaluator("cable_trajectory")->Make(s, *SmallestProblem("cable_robot.planar_rectangle"));
    } catch (const SettingError& e) {
      return e.setting() + ": " + e.what();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(refused(GaitRows({0.0, 0.1, 0.1, 0.3})),
            "trajectory_file: trajectory_file: data row 3: t = 0.100000 s is not after data row 2's 0.100000 s (time must "
            "increase)");
  EXPECT_EQ(refused(GaitRows({0.0, 0.1})), "trajectory_file: trajectory_file: a trajectory needs at least 3 rows, got 2");
  EXPECT_EQ(refused(GaitRows({0.0, 0.1, 0.2})), "accepted");
}

// The spatial evaluator on tests/spatial_box.hpp's robot.
std::vector<double> SpatialEval(const Settings& overrides = {}) {
  const EvaluatorSpec* spec = FindEvaluator("spatial_trajectory");
  Settings s = spec->Defaults();
  for (const auto& [k, v] : overrides) s[k] = v;
  const auto e = spec->Make(s, *FindProblem("cable_robot.spatial")->MakeProblem({{"cables", 8}}));
  std::vector<double> out(e->outputs().size());
  const EvalStatus status = e->Eval(SpatialParameterVector(SpatialBox()), out);
  EXPECT_TRUE(status.ok()) << status.message;
  return out;
}

// Without a file, spatial_trajectory follows the 3-D gait as the cable_robot.spatial_gait
// analysis does (its defaults, 201 steps): the same margin, bit for bit, and peak speed. The
// gait written as a CSV (6-D poses every 1 ms, times moved by up to 0.3 ms) gives them within
// the differences' error, the angular rates through the roll-pitch-yaw rates.
TEST(SpatialTrajectory, TheGaitBuiltInAndAsACsvGiveTheGaitAnalysissNumbers) {
  const AnalysisSpec* gait = FindAnalysis("cable_robot.spatial_gait");
  const auto problem = FindProblem("cable_robot.spatial")->MakeProblem({{"cables", 8}});
  const AnalysisOutput a = gait->Make(gait->Defaults(), *problem)->Run(SpatialParameterVector(SpatialBox()));
  const std::map<std::string, double> v(a.values.begin(), a.values.end());
  const std::vector<double> built_in = SpatialEval();
  EXPECT_EQ(built_in[0], v.at("tension_margin_N"));
  EXPECT_NEAR(built_in[5] * 1e3, v.at("peak_speed_mm_s"), 1e-9);
  EXPECT_EQ(built_in[2], 1.0);  // the box robot's cables interfere nowhere along it

  SpatialGait g;
  g.amplitude = Eigen::Vector3d::Constant(0.025), g.angle_amplitude = Eigen::Vector3d::Constant(5 * M_PI / 180);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> jitter(-3e-4, 3e-4);
  std::vector<double> cells;
  for (int k = 0; k <= 2000; ++k) {
    const double t = 1e-3 * k + (k > 0 && k < 2000 ? jitter(rng) : 0.0);
    const SpatialGaitState s = g.At(t);
    cells.insert(cells.end(), {t, s.position.x(), s.position.y(), s.position.z(), s.angles[0], s.angles[1], s.angles[2]});
    cells.insert(cells.end(), 6, 0.0);
  }
  const std::vector<double> csv = SpatialEval({{"trajectory_file", cells}});
  const std::vector<double> fine = SpatialEval({{"gait_samples", {2000}}});
  EXPECT_NEAR(csv[5], fine[5], 1e-5);   // peak speed, m/s
  EXPECT_NEAR(csv[6], fine[6], 1e-3 * fine[6]);  // peak acceleration, m/s^2 (from second differences)
  EXPECT_NEAR(csv[0], fine[0], 0.05);   // margin, N (the inertial wrench from second differences)
}

// The spatial cable speeds and accelerations against central differences of the cable
// lengths (inverse kinematics alone) along the 3-D gait, at 40 times of a stride: a step of
// 1e-4 s leaves truncation errors of h^2 / 6 = 2e-9 of the third derivative (speeds) and
// h^2 / 12 of the fourth (accelerations), and round-off of about 1e-16 / h^2 = 1e-8 m/s^2.
TEST(SpatialTrajectory, CableSpeedsAndAccelerationsAreTheLengthsDerivatives) {
  const SpatialCableRobot robot = SpatialBox();
  SpatialGait g;
  g.amplitude << 0.03, 0.05, 0.02;
  g.angle_amplitude << 0.1, 0.08, 0.12;
  SpatialCableData d(robot);
  auto lengths = [&](double t) {
    const SpatialGaitState s = g.At(t);
    EXPECT_TRUE(InverseKinematics(robot, d, s.position, s.rotation));
    return Eigen::VectorXd(d.length);
  };
  constexpr double h = 1e-4;
  double largest = 0;
  for (int k = 0; k < 40; ++k) {
    const double t = g.period * (k + 0.37) / 40;
    const Eigen::VectorXd before = lengths(t - h), after = lengths(t + h), at = lengths(t);
    const SpatialGaitState s = g.At(t);
    ASSERT_TRUE(InverseKinematics(robot, d, s.position, s.rotation));
    const Eigen::VectorXd speed = CableSpeeds(d, s.velocity, s.omega);
    const Eigen::VectorXd accel = CableAccelerations(d, s.velocity, s.omega, s.acceleration, s.alpha);
    const Eigen::VectorXd fd_speed = (after - before) / (2 * h), fd_accel = (after - 2 * at + before) / (h * h);
    EXPECT_LT((speed - fd_speed).cwiseAbs().maxCoeff(), 1e-7) << t;
    EXPECT_LT((accel - fd_accel).cwiseAbs().maxCoeff(), 1e-5) << t;
    largest = std::max(largest, accel.cwiseAbs().maxCoeff());
  }
  EXPECT_GT(largest, 0.1);  // m/s^2: the comparison is not of zeros
}

}  // namespace
}  // namespace rehabopt::cable_robot
