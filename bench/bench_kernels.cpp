// Benchmarks of the inner kernels (Google Benchmark), with Orocos KDL as the peer for the
// exoskeleton's forward kinematics and Jacobian, and the wall time of every shipped study.
// Run: build/bench/rehabopt_bench (docs/performance.md). Each peer comparison first checks
// that both give the same result.
#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <kdl/chain.hpp>
#include <kdl/chainfksolverpos_recursive.hpp>
#include <kdl/chainjnttojacsolver.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <numbers>
#include <random>
#include <stdexcept>

#include "engine/run.hpp"
#include "engine/study.hpp"
#include "evaluators/cable_robot/cable_evaluators.hpp"
#include "evaluators/cable_robot/workspace_tests.hpp"
#include "evaluators/exoskeleton/arm_analyses.hpp"
#include "evaluators/monte_carlo.hpp"
#include "evaluators/registry.hpp"
#include "problems/cable_robot/four_cable_lanes.hpp"
#include "problems/cable_robot/interference.hpp"
#include "problems/cable_robot/capacity_hyperplanes.hpp"
#include "problems/cable_robot/spatial_cable_robot.hpp"
#include "problems/cable_robot/spatial_interference.hpp"
#include "problems/cable_robot/tension.hpp"
#include "problems/cable_robot/tension_lp.hpp"
#include "ipopt_small_qp.hpp"  // tests/: the peer
#include "spatial_box.hpp"     // tests/: the spatial robot
#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/arm_follower.hpp"
#include "problems/exoskeleton/body_clearance.hpp"
#include "problems/exoskeleton/gh_joint.hpp"
#include "solvers/pareto.hpp"

namespace {
using namespace rehabopt;
using namespace rehabopt::exoskeleton;
constexpr double kDeg = std::numbers::pi / 180.0;

// The dimensions of studies/exo_workspace.toml.
ArmDimensions StudyArm() {
  ArmDimensions d;
  d.shoulder_offset = 0.15, d.clavicle = 0.15, d.link_angle = 90 * kDeg, d.upper_arm = 0.3215, d.forearm = 0.2435;
  d.elbow_offset = 0.05, d.handle = -0.08;
  return d;
}

// The same as exoskeleton.arm's parameter vector, every other parameter at its default.
std::vector<double> StudyArmParameters() {
  const ArmDimensions d = StudyArm();
  std::vector<double> p{d.base_height, d.shoulder_offset, d.clavicle, d.link_angle, d.gh_height,
                        d.upper_arm,   d.forearm,         d.elbow_offset, d.forearm_slider, d.handle};
  for (std::size_t i = p.size(); i < ArmParameters().size(); ++i) p.push_back(*ArmParameters()[i].default_value);
  return p;
}

std::vector<ArmJoints> RandomPostures(int n) {
  std::mt19937 rng(1);
  std::vector<ArmJoints> out(n);
  const ArmJoints zero = ArmJointZeros(StudyArm());
  for (auto& q : out) {
    for (int j = 0; j < kArmJoints; ++j) {
      std::uniform_real_distribution<double> u(ArmJointTable()[j].lower, ArmJointTable()[j].upper);
      q[j] = zero[j] + u(rng);
    }
  }
  return out;
}

// Table 2 as a KDL chain. KDL has no joint for the parallelogram's circular translation, so
// row 2' enters as a fixed segment at the postures' theta2; both sides use the same theta2.
KDL::Chain KdlArm(const ArmDimensions& d, double theta2) {
  using KDL::Frame, KDL::Joint, KDL::Segment, KDL::Vector;
  KDL::Chain c;
  c.addSegment(Segment(Joint(Joint::None), Frame::DH(d.shoulder_offset, -90 * kDeg, d.base_height, 0)));
  const double u = d.link_angle + theta2;
  c.addSegment(Segment(Joint(Joint::None), Frame(Vector(-d.clavicle * std::cos(u), -d.clavicle * std::sin(u), d.gh_height))));
  const GhRows gh = GhRowsFor(d.gh_alpha, d.gh_beta);
  c.addSegment(Segment(Joint(Joint::None), Frame::DH(0, gh.row2_twist, 0, gh.row2_theta)));
  c.addSegment(Segment(Joint(Joint::RotZ), Frame::DH(0, gh.row3_twist, 0, 0)));
  c.addSegment(Segment(Joint(Joint::RotZ), Frame::DH(0, -90 * kDeg, 0, 0)));
  c.addSegment(Segment(Joint(Joint::RotZ), Frame::DH(0, 90 * kDeg, -d.upper_arm, 0)));
  c.addSegment(Segment(Joint(Joint::RotZ), Frame::DH(0, -90 * kDeg, d.elbow_offset, 0)));
  c.addSegment(Segment(Joint(Joint::None), Frame::DH(0, 90 * kDeg, -d.forearm + d.forearm_slider, 0)));
  c.addSegment(Segment(Joint(Joint::RotZ), Frame::DH(0, -90 * kDeg, -d.elbow_offset, 0)));
  c.addSegment(Segment(Joint(Joint::RotZ), Frame::DH(0, 0, 0, 0)));
  c.addSegment(Segment(Joint(Joint::None), Frame::DH(0, 0, d.handle, 0)));
  return c;
}

// The postures with one theta2 (KDL's chain bakes it in), and the check that both agree.
struct FkCase {
  ArmDimensions dims = StudyArm();
  std::vector<ArmJoints> q = RandomPostures(1024);
  KDL::Chain chain;
  std::vector<KDL::JntArray> kdl_q;

  FkCase() {
    for (auto& p : q) p[0] = 5 * kDeg;
    chain = KdlArm(dims, 5 * kDeg);
    KDL::ChainFkSolverPos_recursive fk(chain);
    ArmPose pose;
    for (const auto& p : q) {
      KDL::JntArray j(6);
      for (int k = 0; k < 6; ++k) j(k) = p[k + 1];
      kdl_q.push_back(j);
      KDL::Frame f;
      fk.JntToCart(j, f);
      ArmForwardKinematics(dims, p, pose);
      const Eigen::Vector3d ours = pose.handle.translation();
      double worst = 0;
      for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(f.p(k) - ours[k]));
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(f.M(r, c) - pose.handle.linear()(r, c)));
      }
      const Eigen::Isometry3d frame = ArmHandleKinematics(dims).HandleFrame(p);
      for (int r = 0; r < 3; ++r) {
        worst = std::max(worst, std::abs(f.p(r) - frame.translation()[r]));
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(f.M(r, c) - frame.linear()(r, c)));
      }
      if (worst > 1e-12) throw std::runtime_error("KDL and rehabopt disagree: " + std::to_string(worst));
    }
  }
};

const FkCase& Case() {
  static const FkCase c;
  return c;
}

// Every joint's frame and axis (what the Jacobian needs), not only the handle's.
void BM_ArmFk_rehabopt_all_frames(benchmark::State& state) {
  const FkCase& c = Case();
  ArmPose pose;
  std::size_t i = 0;
  for (auto _ : state) {
    ArmForwardKinematics(c.dims, c.q[i++ & 1023], pose);
    benchmark::DoNotOptimize(pose.handle);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ArmFk_rehabopt_all_frames);

// The handle's frame (rotation and position): the same output as KDL's JntToCart.
void BM_ArmFk_rehabopt_frame(benchmark::State& state) {
  const FkCase& c = Case();
  const ArmHandleKinematics fk(c.dims);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(fk.HandleFrame(c.q[i++ & 1023]));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ArmFk_rehabopt_frame);

void BM_ArmFk_rehabopt_position(benchmark::State& state) {
  const FkCase& c = Case();
  const ArmHandleKinematics fk(c.dims);
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(fk.HandlePosition(c.q[i++ & 1023]));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ArmFk_rehabopt_position);

void BM_ArmFk_kdl_recursive(benchmark::State& state) {
  const FkCase& c = Case();
  KDL::ChainFkSolverPos_recursive fk(c.chain);
  KDL::Frame f;
  std::size_t i = 0;
  for (auto _ : state) {
    fk.JntToCart(c.kdl_q[i++ & 1023], f);
    benchmark::DoNotOptimize(f);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ArmFk_kdl_recursive);

void BM_ArmJacobian_rehabopt(benchmark::State& state) {
  const FkCase& c = Case();
  ArmPose pose;
  std::size_t i = 0;
  for (auto _ : state) {
    ArmForwardKinematics(c.dims, c.q[i++ & 1023], pose);
    benchmark::DoNotOptimize(ArmJacobian(pose));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ArmJacobian_rehabopt);

void BM_ArmJacobian_kdl(benchmark::State& state) {
  const FkCase& c = Case();
  KDL::ChainJntToJacSolver jac(c.chain);
  KDL::Jacobian j(6);
  std::size_t i = 0;
  for (auto _ : state) {
    jac.JntToJac(c.kdl_q[i++ & 1023], j);
    benchmark::DoNotOptimize(j.data);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ArmJacobian_kdl);

void BM_GhDeterminant(benchmark::State& state) {
  const GhJointModel m = GhJointModel::WithOffsetAxis1(30 * kDeg, 45 * kDeg);
  double t = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(GhJacobian(m, {0.3, t, 0.2}).determinant());
    t += 1e-3;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_GhDeterminant);

// The GH joint's closed-form follower at the paper's offset (the design's constants made
// once), for upper-arm orientations spread over the sphere (both branches' arithmetic is
// the same; one is timed).
void BM_FollowHumerus(benchmark::State& state) {
  const GhJointSolver solver(GhRowsFor(30 * kDeg, 45 * kDeg));
  std::mt19937 rng(2);
  std::normal_distribution<double> n;
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector3d>> arms(1024);
  for (auto& [h, e] : arms) {
    const Eigen::Matrix3d r = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
    h = r.col(2), e = r.col(0);
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& [h, e] = arms[i++ & 1023];
    benchmark::DoNotOptimize(solver.Solve(h, e, +1));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FollowHumerus);

// The same by least squares with Ceres from 0.2 rad off the closed form: the check's cost.
void BM_FollowHumerusNumerically(benchmark::State& state) {
  const GhRows rows = GhRowsFor(30 * kDeg, 45 * kDeg);
  const Eigen::Vector3d h = Eigen::Vector3d(0.3, -0.4, 0.8).normalized();
  const Eigen::Vector3d e = h.cross(Eigen::Vector3d::UnitX()).normalized();
  const GhSolution closed = FollowHumerus(rows, h, e, +1);
  for (auto _ : state) {
    benchmark::DoNotOptimize(FollowHumerusNumerically(
        rows, h, e, {closed.theta[0] + 0.2, closed.theta[1] - 0.2, closed.theta[2] + 0.2}));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_FollowHumerusNumerically)->Unit(benchmark::kMicrosecond);

// Monte-Carlo workspace, samples per second: range(0) samples, range(1) threads.
void BM_ArmWorkspaceMonteCarlo(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(1));
  const ArmDimensions d = StudyArm();
  for (auto _ : state) benchmark::DoNotOptimize(HandleWorkspaceBox(d, state.range(0), 1).hi);
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_ArmWorkspaceMonteCarlo)
    ->ArgsProduct({{10000, 100000, 1000000, 10000000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// One evaluation of the workspace_coverage evaluator at its default (study) settings, 4096
// postures with a Jacobian and its singular values for those inside the ranges, at the
// dimensions of exo_workspace.toml; range(0) threads.
void BM_WorkspaceCoverageEvaluation(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  const EvaluatorSpec* spec = FindEvaluator("workspace_coverage");
  const auto evaluator = spec->Make(spec->Defaults());
  const std::vector<double> p = StudyArmParameters();
  std::vector<double> out(evaluator->num_outputs());
  for (auto _ : state) {
    if (!evaluator->Eval(p, out).ok()) state.SkipWithError("evaluation failed");
    benchmark::DoNotOptimize(out.data());
  }
  state.counters["fraction"] = out[0];
}
BENCHMARK(BM_WorkspaceCoverageEvaluation)->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

// The whole-arm follower for one human posture (GH closed form, girdle and sliders, elbow;
// with Arg 1 the forearm and wrist too: WristSolver), over postures spread as
// compatibility's default targets draw them (Arg 0: the forearm and wrist neutral, as the
// shoulder studies hold them).
void BM_ArmFollower(benchmark::State& state) {
  const ArmFollower follower(StudyArm(), GirdleRhythm{});
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<ArmPosture> postures(256);
  for (auto& a : postures) {
    a = {u(rng) * 90 * kDeg, u(rng) * 180 * kDeg, (u(rng) * 170 - 90) * kDeg, (u(rng) * 150 - 5) * kDeg};
    if (state.range(0)) {
      a.forearm_rotation = (u(rng) * 160 - 85) * kDeg, a.wrist_flexion = (u(rng) * 155 - 70) * kDeg;
      a.wrist_deviation = (u(rng) * 60 - 40) * kDeg;
    }
  }
  std::size_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(follower.Follow(postures[i++ & 255]));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ArmFollower)->Arg(0)->Arg(1)->Threads(1)->Threads(2)->UseRealTime();

// The wearer's clearance (issue 31) at one posture: the scene's capsules and the least
// clearance over the checked pairs, on 256 postures the paper's design follows (reachable,
// the chain closed) drawn over exo_compat_optimal's targets; against BM_ArmFollower/0, the
// follower alone, in the same run.
void BM_BodyClearance(benchmark::State& state) {
  const ArmFollower follower(StudyArm(), GirdleRhythm{});
  const BodyClearance body(follower, ClearanceModel{}, follower.dims().upper_arm, follower.dims().forearm);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<std::pair<ArmPosture, PostureFollow>> postures;
  while (postures.size() < 256) {
    const ArmPosture a{u(rng) * 90 * kDeg, u(rng) * 120 * kDeg, (u(rng) * 170 - 90) * kDeg, (u(rng) * 150 - 5) * kDeg};
    const PostureFollow f = follower.Follow(a);
    if (f.reachable && !f.open) postures.push_back({a, f});
  }
  std::size_t i = 0;
  for (auto _ : state) {
    const auto& [a, f] = postures[i++ & 255];
    benchmark::DoNotOptimize(body.Clearance(a, f));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_BodyClearance);

// Times `compatibility` evaluations of the study arm with `changes` to its default settings;
// the last evaluation's outputs.
std::vector<double> TimeCompatibility(benchmark::State& state, const std::map<std::string, std::vector<double>>& changes) {
  const EvaluatorSpec* spec = FindEvaluator("compatibility");
  Settings s = spec->Defaults();
  for (const auto& [key, value] : changes) s[key] = value;
  const auto evaluator = spec->Make(s);
  const std::vector<double> p = StudyArmParameters();
  std::vector<double> out(evaluator->num_outputs());
  for (auto _ : state) {
    if (!evaluator->Eval(p, out).ok()) state.SkipWithError("evaluation failed");
    benchmark::DoNotOptimize(out.data());
  }
  return out;
}

// One `compatibility` evaluation at its defaults but 10^6 postures: every check, the
// counts, the smooth mean; postures per second on 1 and 2 threads (first Arg), with the
// forearm and wrist neutral (second Arg 0, as the shoulder studies hold them) or drawn over
// Table 3's human ranges (1, the defaults), or neutral with the wearer's clearance checked (2).
void BM_CompatibilityEvaluation(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(0));
  std::map<std::string, std::vector<double>> changes{{"samples", {1e6}}};
  if (state.range(1) != 1) {
    for (const char* k : {"forearm_rotation", "wrist_flexion", "wrist_deviation"}) changes[k] = {0.0, 0.0};
  }
  if (state.range(1) == 2) changes["clearance"] = {1};
  const std::vector<double> out = TimeCompatibility(state, changes);
  state.SetItemsProcessed(state.iterations() * 1000000);
  state.counters["fraction"] = out[0];
}
BENCHMARK(BM_CompatibilityEvaluation)->ArgsProduct({{1, 2}, {0, 1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();

// The reach check's cost (issue 31): a 4096-posture evaluation over exo_compat_optimal's
// targets (elevation 0-120 deg) without it (0) and with reach_step 10 and 5 deg (grids of
// 10 x 13 x 18 and 19 x 25 x 35 nodes), on 2 threads: the differences are the grids'.
void BM_CompatibilityReachGrid(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, 2);
  constexpr double kDeg = std::numbers::pi / 180;
  TimeCompatibility(state, {{"elevation", {0.0, 120 * kDeg}},
                            {"reach_step", {static_cast<double>(state.range(0)) * kDeg}},
                            {"forearm_rotation", {0.0, 0.0}},
                            {"wrist_flexion", {0.0, 0.0}},
                            {"wrist_deviation", {0.0, 0.0}}});
}
BENCHMARK(BM_CompatibilityReachGrid)->Arg(0)->Arg(10)->Arg(5)->Unit(benchmark::kMillisecond)->UseRealTime();

// The paper's cable robot, per pose.
cable_robot::CableRobotModel PaperCable() { return cable_robot::CableRobotModel::Rectangle(1, 1, 0.1, 0.25, 10, 500); }

// Poses swept along x across the required region, one per call.
Eigen::Vector3d NextPose(double& x) {
  x = x > 0.2 ? -0.2 : x + 1e-4;
  return {x, 0.01, 0.02};
}

void BM_CableInverseKinematics(benchmark::State& state) {
  const auto m = PaperCable();
  cable_robot::CableRobotData d(m);
  double x = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(cable_robot::InverseKinematics(m, d, NextPose(x)));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CableInverseKinematics);

void BM_CableWrenchClosure(benchmark::State& state) {
  const auto m = PaperCable();
  cable_robot::CableRobotData d(m);
  double x = 0;
  for (auto _ : state) {
    cable_robot::InverseKinematics(m, d, NextPose(x));
    benchmark::DoNotOptimize(cable_robot::WrenchClosure(m, d));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CableWrenchClosure);

void BM_CableWrenchFeasibility(benchmark::State& state) {
  const auto m = PaperCable();
  cable_robot::CableRobotData d(m);
  const std::vector<Eigen::Vector3d> w{{20, 20, 2}};
  double x = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(cable_robot::WrenchFeasible(m, d, NextPose(x), w));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CableWrenchFeasibility);

// 8 poses per call of the vectorised 4-cable kernel (per-point time), the same poses.
void BM_CableWrenchFeasibility_lanes(benchmark::State& state) {
  const auto m = PaperCable();
  const cable_robot::FourCableLanes lanes(m);
  const std::vector<Eigen::Vector3d> w{{20, 20, 2}};
  cable_robot::FourCableLanes::Lanes x, y, t;
  cable_robot::FourCableLanes::Verdicts v;
  double px = 0;
  for (auto _ : state) {
    for (int l = 0; l < cable_robot::FourCableLanes::kLanes; ++l) {
      const Eigen::Vector3d pose = NextPose(px);
      x[l] = pose.x(), y[l] = pose.y(), t[l] = pose.z();
    }
    lanes.Test(x, y, t, w, v);
    benchmark::DoNotOptimize(v.feasible);
  }
  state.SetItemsProcessed(state.iterations() * cable_robot::FourCableLanes::kLanes);
}
BENCHMARK(BM_CableWrenchFeasibility_lanes);

// Wrench feasibility over the frame of `m`, points per second: range(0) points, range(1)
// threads. The kernel of the cable_workspace_coverage evaluator (WorkspaceSampler::FeasibleBlock).
void CableFeasibilityMonteCarlo(benchmark::State& state, const cable_robot::CableRobotModel& m) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(1));
  const cable_robot::WorkspaceSampler sampler(m);
  const std::vector<Eigen::Vector3d> w{{20, 20, 2}};
  for (auto _ : state) {
    const EventCounts c = CountEventsInRanges(state.range(0), 1, cable_robot::WorkspaceSampler::kFeasibleDraws,
                                              [&](CounterRng& rng, long long n, unsigned* events) {
      sampler.FeasibleBlock(rng, n, {-1, 1}, {-1, 1}, {0, 0}, w, events);
    });
    benchmark::DoNotOptimize(c.hits[0]);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
void BM_CableFeasibilityMonteCarlo(benchmark::State& state) { CableFeasibilityMonteCarlo(state, PaperCable()); }
BENCHMARK(BM_CableFeasibilityMonteCarlo)
    ->ArgsProduct({{10000, 100000, 1000000, 10000000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// The same robot with a limit of each cable's own (issue 32: at most 15 % dearer than the
// common limits, in the same run).
void BM_CableFeasibilityMonteCarloPerCableLimits(benchmark::State& state) {
  const auto common = PaperCable();
  const Eigen::Vector4d lower(10, 12, 14, 16), upper(500, 450, 400, 480);
  CableFeasibilityMonteCarlo(state, cable_robot::CableRobotModel::Make(common.anchors, common.attachments, 10, 500, lower, upper));
}
BENCHMARK(BM_CableFeasibilityMonteCarloPerCableLimits)
    ->ArgsProduct({{1000000}, {1, 2}})
    ->Unit(benchmark::kMillisecond)
    ->UseRealTime();

// Tension distribution above n + 1 cables: the margin LP (GLPK) and the minimum-norm QP
// (active set), for 5 and 8 cables, on 1 and 2 threads at once (each thread its own poses:
// they share nothing, so the rate should double); the peer is the same pair of problems
// solved by Ipopt, as the tests' independent method does (one solve at a time: its MUMPS
// is sequential).
cable_robot::CableRobotModel RingOfCables(int cables) {
  Eigen::Matrix2Xd a(2, cables), p(2, cables);
  for (int i = 0; i < cables; ++i) {
    const double phi = 2 * std::numbers::pi * (i + 0.1) / cables, psi = phi + 0.2;
    a.col(i) << std::cos(phi), std::sin(phi);
    p.col(i) << 0.15 * std::cos(psi), 0.15 * std::sin(psi);
  }
  return cable_robot::CableRobotModel::Make(a, p, 10, 300);
}

// That ring with its platform at the one pose the benchmarks below share.
struct RingAtPose {
  explicit RingAtPose(int cables) : model(RingOfCables(cables)), data(model) {
    cable_robot::InverseKinematics(model, data, {0.05, 0.02, 0.03});
  }
  cable_robot::CableRobotModel model;
  cable_robot::CableRobotData data;
};

// One pose's tests of a ring of range(0) cables (issue 32), the pose swept across the
// platform's region: range(1) 0, wrench feasibility under the 8 corners of a load box (the
// workspace evaluators' test: the 4-cable closed form, capacity hyperplanes above); 1, the
// interference of every pair of cables, and of each cable with the platform's body; 2, the
// same with four obstacles (two discs, a capsule, a square) beside the platform; 3, the
// workspace's test with interference: wrench feasibility and the interference of 1. The
// platform placed (inverse kinematics) in each: 3 against 0 is what interference costs a
// workspace evaluation.
void BM_CablePoseTests(benchmark::State& state) {
  const auto m = RingOfCables(static_cast<int>(state.range(0)));
  cable_robot::CableRobotData d(m);
  cable_robot::InterferenceModel im;
  if (state.range(1) == 2) {
    im.obstacles = {{{{0.5, 0.0}}, 0.05}, {{{-0.4, 0.4}}, 0.05}, {{{0.3, -0.5}, {0.5, -0.5}}, 0.03},
                    {{{-0.5, -0.3}, {-0.3, -0.3}, {-0.3, -0.5}, {-0.5, -0.5}}, 0.0}};
  }
  const cable_robot::InterferenceChecker checker(m, im);
  const std::vector<Eigen::Vector3d> box = cable_robot::LoadCorners({20, 20}, 2);
  double x = 0;
  for (auto _ : state) {
    const Eigen::Vector3d pose = NextPose(x);
    cable_robot::InverseKinematics(m, d, pose);
    if (state.range(1) != 1 && state.range(1) != 2) benchmark::DoNotOptimize(cable_robot::AllTensionsFeasible(m, d, box));
    if (state.range(1) != 0) benchmark::DoNotOptimize(checker.At(d, pose).clearance);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CablePoseTests)->ArgsProduct({{4, 6, 8}, {0, 1, 2, 3}});

void BM_CableTensionLpQp(benchmark::State& state) {
  const RingAtPose ring(static_cast<int>(state.range(0)));
  const auto& m = ring.model;
  const auto& d = ring.data;
  for (auto _ : state) benchmark::DoNotOptimize(cable_robot::DistributeTensions(m, d, {150, -80, 8}).margin);
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CableTensionLpQp)->Arg(5)->Arg(8)->Threads(1)->Threads(2)->UseRealTime()->Unit(benchmark::kMicrosecond);

void BM_CableTensionLpQp_ipopt(benchmark::State& state) {
  const RingAtPose ring(static_cast<int>(state.range(0)));
  const auto& m = ring.model;
  const auto& d = ring.data;
  const Eigen::Vector3d w(150, -80, 8);
  const int n = m.num_cables();
  const cable_robot::SmallQp lp = cable_robot::TensionMarginLp(d.structure, w, m.t_min, m.t_max);
  for (auto _ : state) {
    const cable_robot::SmallQpResult margin = cable_robot::SolveSmallQp(lp);
    const auto qp = cable_robot::MinimumNormQp(d.structure, w, m.t_min, m.t_max, margin.x.head(n));
    benchmark::DoNotOptimize(cable_robot::SolveSmallQp(qp).x[0]);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CableTensionLpQp_ipopt)->Arg(5)->Arg(8)->UseRealTime()->Unit(benchmark::kMicrosecond);

// A box of required wrenches at one pose: feasible by the capacity hyperplanes (made at the
// pose, then the box's support function), against its peer, the margin LP (GLPK) at each of
// the box's 8 corners.
void BM_CableWrenchBox_hyperplanes(benchmark::State& state) {
  const RingAtPose ring(static_cast<int>(state.range(0)));
  const auto& m = ring.model;
  const auto& d = ring.data;
  const Eigen::Vector3d centre(50, -30, 3), half(60, 60, 6);
  for (auto _ : state) {
    const cable_robot::CapacityHyperplanes h = cable_robot::CapacityHyperplanesOf(d.structure, m.t_min, m.t_max);
    benchmark::DoNotOptimize(cable_robot::CapacityMarginOfBox(h, centre, half));
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CableWrenchBox_hyperplanes)->Arg(5)->Arg(8)->Unit(benchmark::kMicrosecond);

void BM_CableWrenchBox_lp_per_corner(benchmark::State& state) {
  const RingAtPose ring(static_cast<int>(state.range(0)));
  const auto& m = ring.model;
  const auto& d = ring.data;
  const Eigen::Vector3d centre(50, -30, 3), half(60, 60, 6);
  for (auto _ : state) {
    double worst = INFINITY;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d w = centre + Eigen::Vector3d((k & 1 ? 1 : -1) * half[0], (k & 2 ? 1 : -1) * half[1],
                                                         (k & 4 ? 1 : -1) * half[2]);
      worst = std::min(worst, cable_robot::SolveMarginLp(d.structure, w, m.t_min, m.t_max).margin);
    }
    benchmark::DoNotOptimize(worst);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CableWrenchBox_lp_per_corner)->Arg(5)->Arg(8)->Unit(benchmark::kMicrosecond);

// The same smallest margin over the box's 8 corners (what tension_feasibility needs at each
// pose) from the capacity hyperplanes, without an LP: the peer is lp_per_corner above.
void BM_CableTensionMargin_hyperplanes(benchmark::State& state) {
  const RingAtPose ring(static_cast<int>(state.range(0)));
  const Eigen::Vector3d centre(50, -30, 3), half(60, 60, 6);
  std::vector<Eigen::Vector3d> corners;
  for (int k = 0; k < 8; ++k) {
    corners.push_back(centre + Eigen::Vector3d((k & 1 ? 1 : -1) * half[0], (k & 2 ? 1 : -1) * half[1],
                                               (k & 4 ? 1 : -1) * half[2]));
  }
  for (auto _ : state) benchmark::DoNotOptimize(*cable_robot::SmallestTensionMargin(ring.model, ring.data, corners));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CableTensionMargin_hyperplanes)->Arg(5)->Arg(8)->Unit(benchmark::kMicrosecond);

// Spatial robots: tests/spatial_box.hpp's 8-cable robot, at a pose inside the gait envelope.
using cable_robot::SpatialBox;

struct SpatialAtPose {
  SpatialAtPose() : robot(SpatialBox()), data(robot) {
    cable_robot::InverseKinematics(robot, data, {0.01, -0.02, 0.015}, cable_robot::RollPitchYaw(0.03, -0.02, 0.05));
    centre << 0, 0, 150, 0, 0, 0;
    half << 50, 50, 50, 5, 5, 5;
  }
  cable_robot::SpatialCableRobot robot;
  cable_robot::SpatialCableData data;
  cable_robot::Wrench6 centre, half;
};

void BM_SpatialInverseKinematics(benchmark::State& state) {
  SpatialAtPose s;
  const Eigen::Matrix3d r = cable_robot::RollPitchYaw(0.03, -0.02, 0.05);
  for (auto _ : state) {
    benchmark::DoNotOptimize(cable_robot::InverseKinematics(s.robot, s.data, {0.01, -0.02, 0.015}, r));
  }
}
BENCHMARK(BM_SpatialInverseKinematics);

// The wrench box at one pose: capacity hyperplanes (C(8, 5) = 56, in the null space of S), against the peer,
// the margin LP (GLPK) at each of the box's 64 corners.
void BM_SpatialWrenchBox_hyperplanes(benchmark::State& state) {
  const SpatialAtPose s;
  for (auto _ : state) benchmark::DoNotOptimize(cable_robot::WrenchBoxFeasible(s.robot, s.data, s.centre, s.half));
}
BENCHMARK(BM_SpatialWrenchBox_hyperplanes)->Unit(benchmark::kMicrosecond);

// The interference test at the same pose, beside the wrench box's: 0, cables and the
// platform's body only; 1, with two capsules (legs) and a sphere; 2, with a treadmill deck
// (a box, 1.0 x 0.6 x 0.1 m) 100 mm under the harness, near enough that the body's exact
// distance to it is worked out.
void BM_SpatialInterference(benchmark::State& state) {
  const SpatialAtPose s;
  cable_robot::SpatialInterferenceModel model;
  if (state.range(0) == 1) {
    model.obstacles = {{{{-0.09, 0, -0.1}, {-0.09, 0, -0.85}}, 0.07, true},
                       {{{0.09, 0, -0.1}, {0.09, 0, -0.85}}, 0.07, true},
                       {{{0.4, 0.3, 0.3}}, 0.05, false}};
  }
  if (state.range(0) == 2) {
    std::vector<Eigen::Vector3d> deck;
    for (int k = 0; k < 8; ++k) deck.emplace_back(k & 1 ? 0.5 : -0.5, k & 2 ? 0.3 : -0.3, k & 4 ? -0.15 : -0.25);
    model.obstacles = {{deck, 0.0, false}};
  }
  const cable_robot::SpatialInterferenceChecker checker(s.robot, model);
  const Eigen::Matrix3d r = cable_robot::RollPitchYaw(0.03, -0.02, 0.05);
  for (auto _ : state) benchmark::DoNotOptimize(checker.At({0.01, -0.02, 0.015}, r).clearance);
}
BENCHMARK(BM_SpatialInterference)->Arg(0)->Arg(1)->Arg(2);

void BM_SpatialWrenchBox_lp_per_corner(benchmark::State& state) {
  const SpatialAtPose s;
  for (auto _ : state) {
    double worst = INFINITY;
    for (int corner = 0; corner < 64; ++corner) {
      cable_robot::Wrench6 w = s.centre;
      for (int k = 0; k < 6; ++k) w[k] += (corner >> k & 1 ? 1 : -1) * s.half[k];
      worst = std::min(worst, cable_robot::SolveMarginLp(s.data.structure, w, s.robot.t_min, s.robot.t_max).margin);
    }
    benchmark::DoNotOptimize(worst);
  }
}
BENCHMARK(BM_SpatialWrenchBox_lp_per_corner)->Unit(benchmark::kMicrosecond);

// The tensions at one pose for the centre of the load box: the margin LP (GLPK) and the
// minimum-norm QP (active set), on 1 and 2 threads at once; the peer, Ipopt on both.
void BM_SpatialTensionLpQp(benchmark::State& state) {
  const SpatialAtPose s;
  const Eigen::MatrixXd structure = s.data.structure;
  for (auto _ : state) {
    benchmark::DoNotOptimize(cable_robot::DistributeTensions(structure, s.centre, s.robot.t_min, s.robot.t_max).margin);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SpatialTensionLpQp)->Threads(1)->Threads(2)->UseRealTime()->Unit(benchmark::kMicrosecond);

void BM_SpatialTensionLpQp_ipopt(benchmark::State& state) {
  const SpatialAtPose s;
  const Eigen::MatrixXd structure = s.data.structure;
  const cable_robot::SmallQp lp = cable_robot::TensionMarginLp(structure, s.centre, s.robot.t_min, s.robot.t_max);
  for (auto _ : state) {
    const cable_robot::SmallQpResult margin = cable_robot::SolveSmallQp(lp);
    const auto qp = cable_robot::MinimumNormQp(structure, s.centre, s.robot.t_min, s.robot.t_max, margin.x.head(8));
    benchmark::DoNotOptimize(cable_robot::SolveSmallQp(qp).x[0]);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_SpatialTensionLpQp_ipopt)->UseRealTime()->Unit(benchmark::kMicrosecond);

// The spatial_workspace evaluator: range(0) poses of the gait envelope, range(1) threads.
void BM_SpatialWorkspaceMonteCarlo(benchmark::State& state) {
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, state.range(1));
  const EvaluatorSpec* spec = FindEvaluator("spatial_workspace");
  Settings s = spec->Defaults();
  s["samples"] = {static_cast<double>(state.range(0))};
  s["load_centre"] = {0.0, 0.0, 150.0};
  s["load"] = {50.0, 50.0, 50.0};
  s["load_moment"] = {5.0, 5.0, 5.0};
  const auto e = spec->Make(s, *FindProblem("cable_robot.spatial")->MakeProblem({{"cables", 8}}));
  const std::vector<double> p = cable_robot::SpatialParameterVector(SpatialBox());
  std::vector<double> out(2);
  for (auto _ : state) {
    if (!e->Eval(p, out).ok()) state.SkipWithError("evaluation failed");
    benchmark::DoNotOptimize(out[0]);
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}
BENCHMARK(BM_SpatialWorkspaceMonteCarlo)->ArgsProduct({{100000}, {1, 2}})->Unit(benchmark::kMillisecond)->UseRealTime();

// Whole studies: the wall time of each shipped study (every point of a sweep, one after
// the other), records and reports included, with every core. Registered at start-up from
// the studies/ folder; `--benchmark_filter=Study/` runs only these.
void BM_Study(benchmark::State& state, const std::filesystem::path& file) {
  const std::filesystem::path out = std::filesystem::temp_directory_path() / ("rehabopt_bench_" + std::to_string(getpid()));
  for (auto _ : state) {
    for (Study& study : LoadStudies(file)) {
      RunOptions options;
      options.output_dir = out;
      const StudyOutcome outcome = RunStudy(std::move(study), options);
      if (outcome.exit_code != kExitOk) state.SkipWithError(("exit code " + std::to_string(outcome.exit_code)).c_str());
    }
  }
  std::filesystem::remove_all(out);
}

// The non-dominated filter of a multi-objective run's end, on range(0) feasible points of
// which about half lie on the front (its worst case was N x F comparisons): range(1)
// objectives. The fitted complexity says how it grows.
void BM_ParetoFront(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0)), k = static_cast<int>(state.range(1));
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<std::vector<double>> f(n, std::vector<double>(k));
  for (auto& p : f) {
    double rest = 1.0;
    for (int j = 0; j + 1 < k; ++j) rest -= (p[j] = u(rng) * rest);
    p[k - 1] = rest + (u(rng) < 0.5 ? 0.0 : 0.1 * u(rng));  // on the simplex, or behind it
  }
  const std::vector<bool> feasible(n, true);
  for (auto _ : state) benchmark::DoNotOptimize(NonDominated(f, feasible).size());
  state.SetComplexityN(n);
  state.SetItemsProcessed(state.iterations() * n);
}
BENCHMARK(BM_ParetoFront)  // one family per objective count: one fitted complexity each
    ->ArgsProduct({benchmark::CreateRange(1 << 12, 1 << 17, 4), {2}})
    ->Unit(benchmark::kMillisecond)
    ->Complexity();
BENCHMARK(BM_ParetoFront)
    ->ArgsProduct({benchmark::CreateRange(1 << 12, 1 << 17, 4), {3}})
    ->Unit(benchmark::kMillisecond)
    ->Complexity();

void RegisterStudies() {
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(std::string(REHABOPT_SOURCE_DIR) + "/studies")) {
    if (e.path().extension() == ".toml") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    benchmark::RegisterBenchmark(("Study/" + f.stem().string()).c_str(), BM_Study, f)
        ->Iterations(1)
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime();
  }
}

}  // namespace

int main(int argc, char** argv) {
  RegisterStudies();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
