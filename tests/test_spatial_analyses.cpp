// The spatial robot's gait, tension distribution and analyses: the gait against Eq. 12 and
// finite differences, the tensions against Ipopt, the analyses' tables against their own
// definitions and an independent feasibility test on the same samples.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

#include "evaluators/analysis.hpp"
#include "evaluators/monte_carlo.hpp"
#include "evaluators/registry.hpp"
#include "ipopt_small_qp.hpp"
#include "problems/cable_robot/capacity_hyperplanes.hpp"
#include "problems/cable_robot/gait.hpp"
#include "problems/cable_robot/spatial_cable_robot.hpp"
#include "problems/cable_robot/spatial_gait.hpp"
#include "problems/cable_robot/spatial_interference.hpp"
#include "problems/cable_robot/tension_distribution.hpp"
#include "spatial_box.hpp"

namespace rehabopt::cable_robot {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

SpatialGait PaperScaleGait() { return {{0.025, 0.025, 0.025}, {5 * kDeg, 5 * kDeg, 5 * kDeg}, 2.0}; }

// In x, y and yaw the gait is Eq. 12 itself; velocities and accelerations, linear and
// angular, are the central differences of the positions and rotations (to 1e-6 relative).
TEST(SpatialGait, ExtendsEquation12AndItsRatesAreTheDerivatives) {
  const SpatialGait gait = PaperScaleGait();
  const double h = 1e-5;
  for (double t = 0; t < 2.0; t += 0.0731) {
    const SpatialGaitState g = gait.At(t), plus = gait.At(t + h), minus = gait.At(t - h);
    const GaitState planar = PaperGait(t);
    EXPECT_NEAR(g.position.x(), planar.pose.x(), 1e-15);
    EXPECT_NEAR(g.position.y(), planar.pose.y(), 1e-15);
    EXPECT_NEAR(g.angles[2], planar.pose.z(), 1e-15);
    EXPECT_LT((g.velocity - (plus.position - minus.position) / (2 * h)).norm(), 1e-7);
    EXPECT_LT((g.acceleration - (plus.velocity - minus.velocity) / (2 * h)).norm(), 1e-6);
    // omega from the relative rotation over 2h, alpha from omega's differences.
    const Eigen::AngleAxisd turn(plus.rotation * minus.rotation.transpose());
    EXPECT_LT((g.omega - turn.axis() * turn.angle() / (2 * h)).norm(), 1e-7) << t;
    EXPECT_LT((g.alpha - (plus.omega - minus.omega) / (2 * h)).norm(), 1e-5) << t;
  }
}

// The minimum-norm tensions of the 8-cable robot along the gait and for random wrenches
// around the body-weight support, against Ipopt's margin LP and QP: the same tensions (to
// 1e-6 t_max), balancing the wrench (to 1e-9 N) within the limits.
TEST(SpatialTensions, MinimumNormTensionsAreIpoptsAndBalanceTheWrench) {
  const SpatialCableRobot robot = SpatialBox();
  SpatialCableData d(robot);
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(-1, 1);
  int at_limit = 0, infeasible = 0, compared = 0;
  for (int trial = 0; trial < 120; ++trial) {
    const SpatialGaitState g = PaperScaleGait().At(trial / 60.0);
    ASSERT_TRUE(InverseKinematics(robot, d, g.position, g.rotation));
    Wrench6 w;
    for (int k = 0; k < 6; ++k) w[k] = (k < 3 ? 150 : 15) * u(rng) + (k == 2 ? 150 : 0);
    const Eigen::MatrixXd s = d.structure;
    const TensionResult r = DistributeTensions(s, w, robot.t_min, robot.t_max);
    const SmallQpResult margin = SolveSmallQp(TensionMarginLp(s, w, robot.t_min, robot.t_max));
    ASSERT_TRUE(margin.solved) << margin.message;
    EXPECT_NEAR(r.margin, margin.x[8], 1e-6 * robot.t_max) << trial;
    if (!r.feasible()) {
      EXPECT_LT(margin.x[8], 0) << trial;
      ++infeasible;
      continue;
    }
    const SmallQpResult qp = SolveSmallQp(MinimumNormQp(s, w, robot.t_min, robot.t_max, margin.x.head(8)));
    ASSERT_TRUE(qp.solved) << qp.message;
    EXPECT_LT((r.tensions - qp.x).cwiseAbs().maxCoeff(), 1e-6 * robot.t_max) << trial;
    EXPECT_LT((s * r.tensions - w).cwiseAbs().maxCoeff(), 1e-9) << trial;
    EXPECT_GE(r.tensions.minCoeff(), robot.t_min - 1e-9);
    EXPECT_LE(r.tensions.maxCoeff(), robot.t_max + 1e-9);
    at_limit += r.tensions.minCoeff() < robot.t_min + 1e-9;
    ++compared;
  }
  EXPECT_GT(compared, 60);
  EXPECT_GT(at_limit, 10);  // the active set at work
  EXPECT_GT(infeasible, 5);
}

std::unique_ptr<Analysis> Make(const char* kind, const Settings& changes) {
  const AnalysisSpec* spec = FindAnalysis(kind);
  Settings s = spec->Defaults();
  for (const auto& [k, v] : changes) s[k] = v;
  return spec->Make(s, *FindProblem("cable_robot.spatial")->MakeProblem({{"cables", 8}}));
}

double Value(const AnalysisOutput& out, const std::string& name) {
  for (const auto& [n, v] : out.values) {
    if (n == name) return v;
  }
  ADD_FAILURE() << "no value " << name;
  return NAN;
}

// The gait analysis's table: speeds are the central differences of its lengths, the peak is
// the table's largest speed, and the tensions balance the platform's weight and inertia.
TEST(SpatialGaitAnalysis, SpeedsAreTheLengthsDerivativesAndTensionsCarryTheWeight) {
  const SpatialCableRobot robot = SpatialBox();
  const AnalysisOutput out = Make("cable_robot.spatial_gait", {{"samples", {2000}}})->Run(SpatialParameterVector(robot));
  ASSERT_EQ(out.tables.size(), 2u);
  const AnalysisTable& c = out.tables[1];
  ASSERT_EQ(c.columns[1], "l1_mm");
  ASSERT_EQ(c.columns[9], "v1_mm_s");
  ASSERT_EQ(c.rows.size(), 2001u);
  const double dt = 2.0 / 2000;
  double peak = 0;
  for (std::size_t k = 1; k + 1 < c.rows.size(); ++k) {
    for (int i = 0; i < 8; ++i) {
      EXPECT_NEAR(c.rows[k][9 + i], (c.rows[k + 1][1 + i] - c.rows[k - 1][1 + i]) / (2 * dt), 0.05) << k;
    }
  }
  for (const auto& row : c.rows) {
    for (int i = 0; i < 8; ++i) peak = std::max(peak, std::abs(row[9 + i]));
  }
  EXPECT_DOUBLE_EQ(Value(out, "peak_speed_mm_s"), peak);
  EXPECT_EQ(Value(out, "infeasible_steps"), 0);
  // The tabulated tensions apply the weight (15 kg, 9.81 m/s^2 down), the inertial force and
  // the moment I alpha + omega x I omega.
  SpatialCableData d(robot);
  for (std::size_t k = 0; k < c.rows.size(); k += 250) {
    const SpatialGaitState g = PaperScaleGait().At(c.rows[k][0]);
    ASSERT_TRUE(InverseKinematics(robot, d, g.position, g.rotation));
    Eigen::VectorXd t(8);
    for (int i = 0; i < 8; ++i) t[i] = c.rows[k][17 + i];
    const Wrench6 w = d.structure * t;
    EXPECT_NEAR(w[2], 15 * (9.81 + g.acceleration.z()), 1e-6) << k;
    EXPECT_NEAR(w[0], 15 * g.acceleration.x(), 1e-6) << k;
    EXPECT_NEAR(w[1], 15 * g.acceleration.y(), 1e-6) << k;
    const Eigen::Matrix3d inertia = g.rotation * Eigen::Vector3d(0.2, 0.2, 0.5).asDiagonal() * g.rotation.transpose();
    EXPECT_LT((w.tail<3>() - inertia * g.alpha - g.omega.cross(inertia * g.omega)).norm(), 1e-6) << k;
  }
}

// Whether the box robot balances the study's wrench box, (0, 0, 150) N +- (50, 50, 50) N
// and +-(5, 5, 5) N m, at a pose: the general capacity hyperplanes, independently of the
// analysis's lanes.
struct BoxFeasible {
  explicit BoxFeasible(const SpatialCableRobot& r) : robot(r), d(r) {
    centre << 0, 0, 150, 0, 0, 0;
    half << 50, 50, 50, 5, 5, 5;
  }
  bool operator()(const Eigen::Vector3d& x, const Eigen::Matrix3d& r) const {
    if (!InverseKinematics(robot, d, x, r)) return false;
    const double tol = 1e-12 * (1 + robot.t_max);
    return CapacityMarginOfBox(CapacityHyperplanesOf(d.structure, robot.t_min - tol, robot.t_max + tol), centre,
                               half) >= 0;
  }
  const SpatialCableRobot& robot;
  mutable SpatialCableData d;
  Wrench6 centre, half;
};

const AnalysisTable& TableOf(const AnalysisOutput& out, const std::string& name) {
  for (const AnalysisTable& t : out.tables) {
    if (t.name == name) return t;
  }
  throw std::invalid_argument("no table " + name);
}

// The workspace analysis: the same positions (its stream: 3 draws per sample, StreamAt)
// classified by the general capacity hyperplanes (capacity_hyperplanes.hpp) at the constant
// orientation and at each of the grid's 8 orientations give the same volumes; the tables
// list exactly the positions inside; 1 and 2 threads agree.
TEST(SpatialWorkspaceAnalysis, VolumesAreTheGeneralTestsOnTheSameSamples) {
  const SpatialCableRobot robot = SpatialBox();
  // The box robot holds the load box at no position through +-5 deg (its total-orientation
  // workspace under the study's loads is empty): +-2 deg here.
  const double a = 2 * kDeg;
  const Settings changes{{"samples", {3000}},          {"orientation", {0.0, 3 * kDeg, 0.0}},
                         {"region_roll", {-a, a}},      {"region_pitch", {-a, a}},
                         {"region_yaw", {-a, a}},       {"orientation_steps", {2}},
                         {"load_centre", {0.0, 0.0, 150.0}},
                         {"load", {50.0, 50.0, 50.0}}, {"load_moment", {5.0, 5.0, 5.0}}};
  const auto analysis = Make("cable_robot.spatial_workspace", changes);
  AnalysisOutput out, again;
  {
    const tbb::global_control c1(tbb::global_control::max_allowed_parallelism, 1);
    out = analysis->Run(SpatialParameterVector(robot));
  }
  {
    const tbb::global_control c2(tbb::global_control::max_allowed_parallelism, 2);
    again = analysis->Run(SpatialParameterVector(robot));
  }
  EXPECT_EQ(out.values, again.values);
  ASSERT_EQ(out.tables.size(), 4u);  // each orientation's feasible, and feasible and free, workspace
  EXPECT_EQ(out.tables[0].rows, again.tables[0].rows);
  const AnalysisTable& constant_table = TableOf(out, "constant_orientation");
  const Eigen::Vector3d lo = robot.anchors.rowwise().minCoeff(), hi = robot.anchors.rowwise().maxCoeff();
  const double box = (hi - lo).prod();
  std::vector<Eigen::Matrix3d> grid;
  for (double roll : {-a, a}) {
    for (double pitch : {-a, a}) {
      for (double yaw : {-a, a}) grid.push_back(RollPitchYaw(roll, pitch, yaw));
    }
  }
  const BoxFeasible feasible(robot);
  long long constant = 0, total = 0;
  std::size_t row = 0;
  for (long long i = 0; i < 3000; ++i) {
    CounterRng rng = StreamAt(1, i, 3);
    Eigen::Vector3d x;
    for (int k = 0; k < 3; ++k) x[k] = rng.Uniform(lo[k], hi[k]);
    if (feasible(x, RollPitchYaw(0, 3 * kDeg, 0))) {
      ++constant;
      ASSERT_LT(row, constant_table.rows.size());
      EXPECT_NEAR(constant_table.rows[row][0], 1000 * x.x(), 1e-9);
      EXPECT_NEAR(constant_table.rows[row][2], 1000 * x.z(), 1e-9);
      ++row;
    }
    bool every = true;
    for (const Eigen::Matrix3d& r : grid) every = every && feasible(x, r);
    total += every;
  }
  EXPECT_EQ(row, constant_table.rows.size());
  EXPECT_EQ(static_cast<long long>(TableOf(out, "total_orientation").rows.size()), total);
  EXPECT_DOUBLE_EQ(Value(out, "constant_orientation_volume_m3"), box * constant / 3000.0);
  EXPECT_DOUBLE_EQ(Value(out, "total_orientation_volume_m3"), box * total / 3000.0);
  const double f = total / 3000.0;
  EXPECT_DOUBLE_EQ(Value(out, "total_orientation_volume_se_m3"), box * std::sqrt(f * (1 - f) / 3000));
  EXPECT_GT(total, 20);
  EXPECT_GT(constant, total);  // one orientation holds more than all eight
}

// The workspaces free of interference: a post (a capsule of 30 mm from (300, 0, -700) to
// (300, 0, 900) mm) through the box robot's frame, 10 mm of clearance asked. On the analysis's
// samples, the free share is the checker's (spatial_interference.hpp, tested against brute
// force) at the constant orientation and at all 8 of the grid's, and the free and feasible
// tables hold exactly the positions that are both.
TEST(SpatialWorkspaceAnalysis, TheWorkspacesFreeOfInterferenceAreTheCheckersOnTheSameSamples) {
  const SpatialCableRobot robot = SpatialBox();
  const double a = 2 * kDeg;
  const Settings changes{{"samples", {2000}},       {"region_roll", {-a, a}},
                         {"region_pitch", {-a, a}}, {"region_yaw", {-a, a}},
                         {"orientation_steps", {2}}, {"load_centre", {0.0, 0.0, 150.0}},
                         {"load", {50.0, 50.0, 50.0}}, {"load_moment", {5.0, 5.0, 5.0}},
                         {"min_clearance", {0.01}},
                         {"obstacles_file", {1, 0.3, 0.0, -0.7, 0.03, 0, 1, 0.3, 0.0, 0.9, 0.03, 0}}};
  const AnalysisOutput out = Make("cable_robot.spatial_workspace", changes)->Run(SpatialParameterVector(robot));
  SpatialInterferenceModel model;
  model.obstacles = {{{Eigen::Vector3d(0.3, 0, -0.7), Eigen::Vector3d(0.3, 0, 0.9)}, 0.03, false}};
  const SpatialInterferenceChecker checker(robot, model);
  auto free = [&](const Eigen::Vector3d& x, const Eigen::Matrix3d& r) {
    const SpatialInterference f = checker.At(x, r, 0.01);
    return !(f.cables || f.cable_platform || f.obstacle);
  };
  std::vector<Eigen::Matrix3d> grid;
  for (double roll : {-a, a}) {
    for (double pitch : {-a, a}) {
      for (double yaw : {-a, a}) grid.push_back(RollPitchYaw(roll, pitch, yaw));
    }
  }
  const BoxFeasible feasible(robot);
  const Eigen::Vector3d lo = robot.anchors.rowwise().minCoeff(), hi = robot.anchors.rowwise().maxCoeff();
  const double box = (hi - lo).prod();
  long long counts[4] = {0, 0, 0, 0};  // constant free, constant both, total free, total both
  std::vector<Eigen::Vector3d> both[2];
  for (long long i = 0; i < 2000; ++i) {
    CounterRng rng = StreamAt(1, i, 3);
    Eigen::Vector3d x;
    for (int k = 0; k < 3; ++k) x[k] = rng.Uniform(lo[k], hi[k]);
    const Eigen::Matrix3d level = Eigen::Matrix3d::Identity();
    const bool free0 = free(x, level), feasible0 = feasible(x, level);
    bool every_free = true, every_feasible = true;
    for (const Eigen::Matrix3d& r : grid) every_free = every_free && free(x, r), every_feasible = every_feasible && feasible(x, r);
    counts[0] += free0, counts[1] += free0 && feasible0, counts[2] += every_free, counts[3] += every_free && every_feasible;
    if (free0 && feasible0) both[0].push_back(x);
    if (every_free && every_feasible) both[1].push_back(x);
  }
  EXPECT_DOUBLE_EQ(Value(out, "constant_orientation_free_volume_m3"), box * counts[0] / 2000.0);
  EXPECT_DOUBLE_EQ(Value(out, "constant_orientation_free_feasible_volume_m3"), box * counts[1] / 2000.0);
  EXPECT_DOUBLE_EQ(Value(out, "total_orientation_free_volume_m3"), box * counts[2] / 2000.0);
  EXPECT_DOUBLE_EQ(Value(out, "total_orientation_free_feasible_volume_m3"), box * counts[3] / 2000.0);
  const char* tables[2] = {"constant_orientation_free_feasible", "total_orientation_free_feasible"};
  for (int w = 0; w < 2; ++w) {
    const AnalysisTable& t = TableOf(out, tables[w]);
    ASSERT_EQ(t.rows.size(), both[w].size()) << tables[w];
    for (std::size_t k = 0; k < t.rows.size(); ++k) EXPECT_NEAR(t.rows[k][1], 1000 * both[w][k].y(), 1e-9);
  }
  // The post takes part of the frame, not all of it; the tilted platform meets it sooner.
  EXPECT_GT(counts[0], 200);
  EXPECT_LT(counts[0], 1900);
  EXPECT_LE(counts[2], counts[0]);
  EXPECT_GT(counts[3], 0);
}

// A suspended robot's anchors in one plane have no extent across it to sample by default:
// an error that says which region to set; with the region set, it runs.
TEST(SpatialWorkspaceAnalysis, AFlatFrameNeedsItsRegion) {
  Eigen::Matrix3Xd a(3, 6), b(3, 6);
  for (int i = 0; i < 6; ++i) {
    const double phi = 2 * std::numbers::pi * i / 6, psi = phi + (i % 2 ? 40 : -40) * kDeg;
    a.col(i) << 0.8 * std::cos(phi), 0.8 * std::sin(phi), 1.2;
    b.col(i) << 0.2 * std::cos(psi), 0.2 * std::sin(psi), 0.0;
  }
  const SpatialCableRobot robot = SpatialCableRobot::Make(a, b, 5, 500, Suspension::kSuspended);
  const AnalysisSpec* spec = FindAnalysis("cable_robot.spatial_workspace");
  const auto problem = FindProblem("cable_robot.spatial_suspended")->MakeProblem({{"cables", 6}});
  Settings s = spec->Defaults();
  s["samples"] = {2000};
  s["orientation_steps"] = {1};
  s["load_centre"] = {0.0, 0.0, 294.0};
  try {
    spec->Make(s, *problem)->Run(SpatialParameterVector(robot));
    FAIL() << "ran";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no extent along z"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("sample_z_mm"), std::string::npos) << e.what();
  }
  s["sample_z"] = {-0.6, 1.0};
  const AnalysisOutput out = spec->Make(s, *problem)->Run(SpatialParameterVector(robot));
  // x: the hexagon's 1.6 m, y: 1.6 m sin 60 deg, z: the region's 1.6 m.
  EXPECT_DOUBLE_EQ(Value(out, "sampled_box_volume_m3"), 1.6 * 1.6 * 1.6 * std::sqrt(3) / 2);
  EXPECT_GT(Value(out, "constant_orientation_volume_m3"), 0);
}

TEST(SpatialWorkspaceAnalysis, TooManyPoseChecksAreRefused) {
  try {
    Make("cable_robot.spatial_workspace", {{"samples", {200000}}, {"orientation_steps", {21}}});
    FAIL() << "accepted";
  } catch (const SettingError& e) {
    EXPECT_EQ(e.setting(), "samples");
    EXPECT_NE(std::string(e.what()).find("10^8 pose checks"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rehabopt::cable_robot
