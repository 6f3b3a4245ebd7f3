// The planar cable robot against hand computations, finite differences of its own cable
// lengths, brute-force searches of the null space, and an independent LP.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <numbers>
#include <random>
#include <thread>
#include <vector>

#include "evaluators/boundary_contour.hpp"
#include "evaluators/cable_robot/workspace_tests.hpp"
#include "problems/cable_robot/four_cable_lanes.hpp"
#include "problems/cable_robot/paper_test_region.hpp"
#include "ipopt_small_qp.hpp"
#include "problems/cable_robot/capacity_hyperplanes.hpp"
#include "problems/cable_robot/planar_cable_robot.hpp"
#include "problems/cable_robot/gait.hpp"
#include "problems/cable_robot/tension.hpp"
#include "problems/cable_robot/tension_lp.hpp"
#include "problems/cable_robot/tension_qp.hpp"

namespace rehabopt::cable_robot {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

// The paper's robot (section 4.1) with b = 1000 mm (docs/cable-robot.md), in metres.
CableRobotModel Paper(double t_min = 10, double t_max = 500) {
  return CableRobotModel::Rectangle(1.0, 1.0, 0.1, 0.25, t_min, t_max);
}

Eigen::VectorXd Lengths(const CableRobotModel& m, const Eigen::Vector3d& pose) {
  CableRobotData d(m);
  EXPECT_TRUE(InverseKinematics(m, d, pose));
  return d.length;
}

TEST(CableRobot, InverseKinematicsAtHandComputedPoses) {
  const CableRobotModel m = Paper();
  CableRobotData d(m);
  ASSERT_TRUE(InverseKinematics(m, d, {0, 0, 0}));
  EXPECT_NEAR(d.length[0], std::sqrt(0.9 * 0.9 + 0.75 * 0.75), 1e-15);  // P1 (-0.1,-0.25) to A1 (-1,-1)
  EXPECT_NEAR(d.u(0, 0), -0.9 / d.length[0], 1e-15);
  // Platform at (0.1, 0) turned 90 deg: P1 = (0.1, 0) + (0.25, -0.1).
  ASSERT_TRUE(InverseKinematics(m, d, {0.1, 0, 90 * kDeg}));
  EXPECT_NEAR(d.p(0, 0), 0.35, 1e-15);
  EXPECT_NEAR(d.p(1, 0), -0.1, 1e-15);
  EXPECT_NEAR(d.length[0], std::hypot(1.35, 0.9), 1e-15);
  // Moment of cable 1 about P: r x u with r = (0.25, -0.1), u = (-1.35, -0.9) / l.
  EXPECT_NEAR(d.structure(2, 0), (0.25 * -0.9 - (-0.1) * -1.35) / d.length[0], 1e-15);
}

TEST(CableRobot, RatesMatchFiniteDifferencesAndTheStructureMatrix) {
  const CableRobotModel m = Paper();
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> u(-1, 1);
  CableRobotData d(m);
  for (int trial = 0; trial < 100; ++trial) {
    const Eigen::Vector3d pose(0.3 * u(rng), 0.3 * u(rng), 10 * kDeg * u(rng));
    const Eigen::Vector3d tw(u(rng), u(rng), 3 * u(rng)), acc(u(rng), u(rng), 5 * u(rng));
    ASSERT_TRUE(InverseKinematics(m, d, pose));
    Eigen::VectorXd v(4), a(4);
    CableRates(d, tw, acc, v, a);
    const double h = 1e-5;
    auto path = [&](double t) { return Eigen::Vector3d(pose + tw * t + 0.5 * acc * t * t); };
    const Eigen::VectorXd lp = Lengths(m, path(h)), l0 = Lengths(m, path(0)), lm = Lengths(m, path(-h));
    EXPECT_LT((v - (lp - lm) / (2 * h)).cwiseAbs().maxCoeff(), 1e-8) << trial;
    EXPECT_LT((a - (lp - 2 * l0 + lm) / (h * h)).cwiseAbs().maxCoeff(), 1e-4) << trial;
    // The velocity Jacobian is -S^T; the printed Eq. 8, J_i = [u_x u_y r x u], gives -l'.
    EXPECT_LT((v + d.structure.transpose() * tw).cwiseAbs().maxCoeff(), 1e-12);
  }
}

TEST(CableRobot, MinimumNormTensionsBalanceTheWrenchWithinTheLimits) {
  const CableRobotModel m = Paper();
  CableRobotData d(m);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  int feasible = 0;
  for (int trial = 0; trial < 200; ++trial) {
    ASSERT_TRUE(InverseKinematics(m, d, {0.2 * u(rng), 0.2 * u(rng), 5 * kDeg * u(rng)}));
    const Eigen::Vector3d w(800 * u(rng), 800 * u(rng), 80 * u(rng));
    const TensionResult r = DistributeTensions(m, d, w);
    EXPECT_EQ(TensionsFeasible(m, d, w), r.feasible()) << trial;
    // Brute force along the null space: the feasible tensions and their smallest norm.
    const Eigen::Vector4d n = NullVector(d.structure.leftCols<4>()).normalized();
    const Eigen::Vector4d t0 = d.structure.transpose() * (d.structure * d.structure.transpose()).inverse() * w;
    double best_norm = INFINITY, best_margin = -INFINITY;
    for (double lambda = -3000; lambda <= 3000; lambda += 0.05) {
      const Eigen::Vector4d t = t0 + lambda * n;
      const double margin = std::min((t.array() - m.t_min).minCoeff(), (m.t_max - t.array()).minCoeff());
      best_margin = std::max(best_margin, margin);
      if (margin >= 0) best_norm = std::min(best_norm, t.norm());
    }
    EXPECT_NEAR(r.margin, best_margin, 0.05) << trial;  // the scan's resolution
    if (r.feasible()) {
      ++feasible;
      EXPECT_LT((d.structure * r.tensions - w).cwiseAbs().maxCoeff(), 1e-9);
      EXPECT_GE(r.tensions.minCoeff(), m.t_min - 1e-9);
      EXPECT_LE(r.tensions.maxCoeff(), m.t_max + 1e-9);
      EXPECT_LE(r.tensions.norm(), best_norm + 1e-9);
    } else {
      EXPECT_EQ(best_norm, INFINITY) << trial;
    }
  }
  EXPECT_GT(feasible, 20);
  EXPECT_LT(feasible, 200);  // both outcomes exercised
}

// The paper's 4 cables (closed form) and 5- and 6-cable layouts (capacity hyperplanes)
// against Ipopt's LP, 200 poses each.
TEST(CableRobot, WrenchClosureAgreesWithAnIndependentLp) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<CableRobotModel> layouts{Paper()};
  for (int cables : {5, 6}) {
    Eigen::Matrix2Xd a(2, cables), p(2, cables);
    for (int i = 0; i < cables; ++i) {
      const double phi = 2 * std::numbers::pi * (i + 0.2 * u(rng)) / cables;
      const double psi = phi + 0.4 * u(rng);
      a.col(i) << std::cos(phi), std::sin(phi);
      p.col(i) << 0.2 * std::cos(psi), 0.2 * std::sin(psi);
    }
    layouts.push_back(CableRobotModel::Make(a, p, 10, 500));
  }
  for (const CableRobotModel& m : layouts) {
    CableRobotData d(m);
    const int n = m.num_cables();
    int closed = 0;
    for (int trial = 0; trial < 200; ++trial) {
      const double reach = n == 4 ? 0.9 : 0.5, turn = n == 4 ? 60 * kDeg : 25 * kDeg;
      if (!InverseKinematics(m, d, {reach * u(rng), reach * u(rng), turn * u(rng)})) continue;
      // LP: T >= 1 with S T = 0 exists iff a strictly positive null vector does.
      SmallQp lp;
      lp.h = Eigen::VectorXd::Zero(n);
      lp.c = Eigen::VectorXd::Ones(n);
      lp.C = d.structure;
      lp.cl = lp.cu = Eigen::VectorXd::Zero(3);
      lp.xl = Eigen::VectorXd::Ones(n);
      lp.xu = Eigen::VectorXd::Constant(n, 1e6);
      lp.x0 = Eigen::VectorXd::Constant(n, 2.0);
      const SmallQpResult r = SolveSmallQp(lp);
      const bool lp_closed = r.solved && (d.structure * r.x).norm() < 1e-7;
      EXPECT_EQ(WrenchClosure(m, d), lp_closed) << n << " cables, trial " << trial;
      closed += lp_closed;
    }
    EXPECT_GT(closed, 10) << n << " cables";
    EXPECT_LT(closed, 190) << n << " cables";
  }
}

TEST(CableRobot, MoreCablesThanDegreesOfFreedomUseTheQp) {
  // Five cables: the paper's four plus one from the middle of the far side.
  Eigen::Matrix2Xd a(2, 5), p(2, 5);
  a << -1, 1, 1, -1, 0, -1, -1, 1, 1, 1.2;
  p << -0.1, 0.1, 0.1, -0.1, 0, -0.25, -0.25, 0.25, 0.25, 0.25;
  const CableRobotModel m = CableRobotModel::Make(a, p, 10, 500);
  CableRobotData d(m);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 20; ++trial) {
    ASSERT_TRUE(InverseKinematics(m, d, {0.2 * u(rng), 0.2 * u(rng), 5 * kDeg * u(rng)}));
    const Eigen::Vector3d w(50 * u(rng), 50 * u(rng), 5 * u(rng));
    const TensionResult r = DistributeTensions(m, d, w);
    ASSERT_TRUE(r.feasible()) << r.message;
    EXPECT_LT((d.structure * r.tensions - w).cwiseAbs().maxCoeff(), 1e-9);
    EXPECT_GE(r.tensions.minCoeff(), m.t_min - 1e-9);
    EXPECT_LE(r.tensions.maxCoeff(), m.t_max + 1e-9);
    // No feasible combination of the 2-D null space has a smaller norm.
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(d.structure, Eigen::ComputeFullV);
    const Eigen::MatrixXd null = svd.matrixV().rightCols(2);
    for (int k = 0; k < 2000; ++k) {
      const Eigen::VectorXd t = r.tensions + null * Eigen::Vector2d(200 * u(rng), 200 * u(rng));
      if (t.minCoeff() >= m.t_min && t.maxCoeff() <= m.t_max) {
        EXPECT_GE(t.norm(), r.tensions.norm() - 1e-9);
      }
    }
    EXPECT_GT(r.margin, 0.0);
  }
  EXPECT_TRUE(WrenchClosure(m, d));
}

// Above four cables the margin comes from GLPK (its state per thread) and the tensions
// from the active-set QP (no state): many threads at once get what one thread gets, bit for bit.
TEST(CableRobot, MoreThanFourCablesAreThreadSafe) {
  Eigen::Matrix2Xd a(2, 5), p(2, 5);
  a << -1, 1, 1, -1, 0, -1, -1, 1, 1, 1.2;
  p << -0.1, 0.1, 0.1, -0.1, 0, -0.25, -0.25, 0.25, 0.25, 0.25;
  const CableRobotModel m = CableRobotModel::Make(a, p, 10, 500);
  constexpr int kPoses = 32;
  std::vector<Eigen::Vector3d> poses, wrenches;
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < kPoses; ++k) {
    poses.emplace_back(0.2 * u(rng), 0.2 * u(rng), 5 * kDeg * u(rng));
    wrenches.emplace_back(50 * u(rng), 50 * u(rng), 5 * u(rng));
  }
  auto solve = [&](int k) {
    CableRobotData d(m);
    EXPECT_TRUE(InverseKinematics(m, d, poses[k]));
    return DistributeTensions(m, d, wrenches[k]).tensions;
  };
  std::vector<Eigen::VectorXd> one_thread(kPoses), many(kPoses);
  for (int k = 0; k < kPoses; ++k) one_thread[k] = solve(k);
  std::vector<std::thread> threads;
  for (int t = 0; t < 8; ++t) {
    threads.emplace_back([&, t] {
      for (int k = t; k < kPoses; k += 8) many[k] = solve(k);
    });
  }
  for (auto& t : threads) t.join();
  for (int k = 0; k < kPoses; ++k) EXPECT_EQ(many[k], one_thread[k]) << "pose " << k;
}

// The margin LP (GLPK) and the active-set QP against Ipopt, an independent interior-point
// method, on random poses and wrenches of 5-, 6- and 8-cable layouts.
TEST(CableRobot, TheTensionLpAndQpAgreeWithIpopt) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> u(-1, 1);
  int feasible = 0, infeasible = 0, at_limits = 0;
  for (int cables : {5, 6, 8}) {
    // Anchors on a 1 m circle, attachments on a 0.15 m one, each a little off its even angle.
    Eigen::Matrix2Xd a(2, cables), p(2, cables);
    for (int i = 0; i < cables; ++i) {
      const double phi = 2 * std::numbers::pi * (i + 0.2 * u(rng)) / cables;
      const double psi = phi + 0.3 * u(rng);
      a.col(i) << std::cos(phi), std::sin(phi);
      p.col(i) << 0.15 * std::cos(psi), 0.15 * std::sin(psi);
    }
    const CableRobotModel m = CableRobotModel::Make(a, p, 10, 300);
    CableRobotData d(m);
    for (int trial = 0; trial < 60; ++trial) {
      if (!InverseKinematics(m, d, {0.3 * u(rng), 0.3 * u(rng), 20 * kDeg * u(rng)})) continue;
      const Eigen::Vector3d w(400 * u(rng), 400 * u(rng), 40 * u(rng));
      const TensionResult r = DistributeTensions(m, d, w);
      if (r.status == TensionResult::Status::kSingular) continue;
      const int n = cables;
      const SmallQpResult ipopt_margin = SolveSmallQp(TensionMarginLp(d.structure, w, m.t_min, m.t_max));
      ASSERT_TRUE(ipopt_margin.solved) << ipopt_margin.message;
      EXPECT_NEAR(r.margin, ipopt_margin.x[n], 1e-6 * m.t_max) << cables << " cables, trial " << trial;
      // The same margin from the capacity hyperplanes, without an LP.
      const std::optional<double> hyperplanes = SmallestTensionMargin(m, d, {w});
      ASSERT_TRUE(hyperplanes);
      EXPECT_NEAR(*hyperplanes, ipopt_margin.x[n], 1e-6 * m.t_max) << cables << " cables, trial " << trial;
      if (!r.feasible()) {
        ++infeasible;
        continue;
      }
      ++feasible;
      EXPECT_LT((d.structure * r.tensions - w).cwiseAbs().maxCoeff(), 1e-9);
      EXPECT_GE(r.tensions.minCoeff(), m.t_min);
      EXPECT_LE(r.tensions.maxCoeff(), m.t_max);
      const SmallQpResult ipopt_t =
          SolveSmallQp(MinimumNormQp(d.structure, w, m.t_min, m.t_max, ipopt_margin.x.head(n)));
      ASSERT_TRUE(ipopt_t.solved) << ipopt_t.message;
      EXPECT_LT((r.tensions - ipopt_t.x).cwiseAbs().maxCoeff(), 1e-6 * m.t_max) << cables << " cables, trial " << trial;
      EXPECT_LE(r.tensions.norm(), ipopt_t.x.norm() + 1e-9 * m.t_max);
      at_limits += (r.tensions.array() <= m.t_min).any() || (r.tensions.array() >= m.t_max).any();
    }
  }
  // Every case met: feasible with some cables at a limit (the active set at work), and infeasible.
  EXPECT_GT(feasible, 30);
  EXPECT_GT(infeasible, 10);
  EXPECT_GT(at_limits, 10);
}

// The active-set QP on its own: the unconstrained minimum-norm tensions pinv(S) w leave the
// limits, so the optimum has cables at t_min; it is the KKT point (checked by its
// multipliers) and no feasible point of the null space has a smaller norm.
TEST(CableRobot, TheActiveSetQpEndsAtTheKktPoint) {
  Eigen::MatrixXd s(3, 6);
  s << 1, 0, -1, 0.5, -0.5, 0.2, 0, 1, 0, -1, 0.7, -0.6, 0.1, -0.1, 0.2, 0.05, -0.15, 0.1;
  const Eigen::VectorXd w = Eigen::Vector3d(100, -50, 5);
  const Eigen::VectorXd pinv = s.transpose() * (s * s.transpose()).ldlt().solve(w);
  ASSERT_LT(pinv.minCoeff(), 10.0);  // the limits matter
  // A feasible start: the minimum-norm tensions from a large uniform pretension.
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(s, Eigen::ComputeFullV);
  const Eigen::MatrixXd null = svd.matrixV().rightCols(3);
  Eigen::VectorXd start = pinv + null * (null.transpose() * Eigen::VectorXd::Constant(6, 200.0));
  ASSERT_GE(start.minCoeff(), 10.0);
  ASSERT_LE(start.maxCoeff(), 500.0);
  const MinimumNormResult r = MinimumNormTensions(s, w, 10, 500, start);
  ASSERT_TRUE(r.solved) << r.message;
  EXPECT_LT((s * r.tensions - w).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_GE(r.tensions.minCoeff(), 10.0);
  EXPECT_NEAR(r.tensions.minCoeff(), 10.0, 1e-9);  // some cable at its limit
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int k = 0; k < 20000; ++k) {
    const Eigen::VectorXd t = r.tensions + null * Eigen::Vector3d(50 * u(rng), 50 * u(rng), 50 * u(rng));
    if (t.minCoeff() >= 10 && t.maxCoeff() <= 500) {
      EXPECT_GE(t.norm(), r.tensions.norm() - 1e-9);
    }
  }
}

// DistributeTensions at the current pose against Ipopt's margin LP and minimum-norm QP, for
// `first` and 39 random wrenches.
void ExpectIpoptsTensions(const CableRobotModel& m, const CableRobotData& d, const Eigen::Vector3d& first) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1, 1);
  int solved = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const Eigen::Vector3d w = trial == 0 ? first : Eigen::Vector3d(30 * u(rng), 30 * u(rng), 3 * u(rng));
    const TensionResult r = DistributeTensions(m, d, w);
    ASSERT_TRUE(r.feasible()) << trial << ": " << r.message;
    const SmallQpResult ipopt_margin = SolveSmallQp(TensionMarginLp(d.structure, w, m.t_min, m.t_max));
    const SmallQpResult ipopt_t = SolveSmallQp(MinimumNormQp(d.structure, w, m.t_min, m.t_max, ipopt_margin.x.head(5)));
    ASSERT_TRUE(ipopt_t.solved) << ipopt_t.message;
    EXPECT_LT((r.tensions - ipopt_t.x).cwiseAbs().maxCoeff(), 1e-6 * m.t_max) << trial;
    EXPECT_LT((d.structure * r.tensions - w).cwiseAbs().maxCoeff(), 1e-9);
    ++solved;
  }
  EXPECT_EQ(solved, 40);
}

// Symmetric layouts with dependent columns at the home pose: cables 1 and 2 pulling along
// one line in opposite directions (a design cable_planar_5.toml's COBYLA run met), or
// together along cable 5. The QP must not take a cable that its step does not move into
// the working set, which would leave free cables of rank 2. Against Ipopt, for wrenches
// around the gait's (zero at t = 0 and 1 s).
TEST(CableRobot, TheActiveSetQpHandlesDependentColumns) {
  for (const double rear_y : {-0.25, -0.4}) {
    Eigen::Matrix2Xd a(2, 5), p(2, 5);
    a << -0.55, 0.55, 0.4, -0.4, 0.0, rear_y, rear_y, 0.55, 0.55, -0.4;
    p << -0.1, 0.1, 0.1, -0.1, 0.0, -0.25, -0.25, 0.25, 0.25, -0.25;
    const CableRobotModel m = CableRobotModel::Make(a, p, 10, 500);
    CableRobotData d(m);
    ASSERT_TRUE(InverseKinematics(m, d, Eigen::Vector3d::Zero()));
    Eigen::Matrix3d dependent;
    dependent << d.structure.col(0), d.structure.col(1), d.structure.col(4);
    ASSERT_LT(std::abs(dependent.determinant()), 1e-15);
    ExpectIpoptsTensions(m, d, Eigen::Vector3d::Zero());
    for (const double t : {0.0, 1.0}) {  // the gait's poses and wrenches there: zero to round-off
      const GaitState g = PaperGait(t);
      ASSERT_TRUE(InverseKinematics(m, d, g.pose));
      ExpectIpoptsTensions(m, d, 1.5 * Eigen::Vector3d(15 * g.acceleration.x(), 15 * g.acceleration.y(),
                                                       0.5 * g.acceleration.z()));
    }
  }
}

// Hyperplane shifting against the margin LP (GLPK), the independent method: a box of
// wrenches is feasible iff the LP finds a non-negative margin at each of its 8 corners.
// 10,000 random poses and boxes over 5-, 6- and 8-cable layouts; cases within 1e-6 t_max
// of the boundary (where the two tolerances may differ) are not counted.
TEST(CableRobot, CapacityHyperplanesAgreeWithTheLpOnWrenchBoxes) {
  std::mt19937 rng(31);
  std::uniform_real_distribution<double> u(-1, 1);
  int compared = 0, feasible = 0;
  for (int cables : {5, 6, 8}) {
    Eigen::Matrix2Xd a(2, cables), p(2, cables);
    for (int i = 0; i < cables; ++i) {
      const double phi = 2 * std::numbers::pi * (i + 0.2 * u(rng)) / cables;
      a.col(i) << std::cos(phi), std::sin(phi);
      p.col(i) << 0.15 * std::cos(phi + 0.3 * u(rng)), 0.15 * std::sin(phi + 0.3 * u(rng));
    }
    const CableRobotModel m = CableRobotModel::Make(a, p, 10, 300);
    CableRobotData d(m);
    for (int trial = 0; trial < 3334; ++trial) {
      if (!InverseKinematics(m, d, {0.4 * u(rng), 0.4 * u(rng), 30 * kDeg * u(rng)})) continue;
      const Eigen::Vector3d centre(150 * u(rng), 150 * u(rng), 15 * u(rng));
      const Eigen::Vector3d half(60 * std::abs(u(rng)), 60 * std::abs(u(rng)), 6 * std::abs(u(rng)));
      double lp = INFINITY;  // the worst corner's margin
      for (double sx : {-1.0, 1.0}) {
        for (double sy : {-1.0, 1.0}) {
          for (double sm : {-1.0, 1.0}) {
            const Eigen::Vector3d w = centre + Eigen::Vector3d(sx * half[0], sy * half[1], sm * half[2]);
            const MarginLpResult r = SolveMarginLp(d.structure, w, m.t_min, m.t_max);
            ASSERT_TRUE(r.solved) << r.message;
            lp = std::min(lp, r.margin);
          }
        }
      }
      if (std::abs(lp) < 1e-6 * m.t_max) continue;
      const CapacityHyperplanes h = CapacityHyperplanesOf(d.structure, m.t_min, m.t_max);
      EXPECT_EQ(CapacityMarginOfBox(h, centre, half) >= 0, lp >= 0) << cables << " cables, trial " << trial;
      // The box's support function and its corners one by one say the same.
      double corners = INFINITY;
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d w = centre + Eigen::Vector3d((k & 1 ? 1 : -1) * half[0], (k & 2 ? 1 : -1) * half[1],
                                                           (k & 4 ? 1 : -1) * half[2]);
        corners = std::min(corners, CapacityMargin(h, w));
      }
      EXPECT_NEAR(CapacityMarginOfBox(h, centre, half), corners, 1e-9 * m.t_max);
      ++compared;
      feasible += lp >= 0;
    }
  }
  RecordProperty("compared", compared);
  RecordProperty("feasible", feasible);
  EXPECT_GT(compared, 9000);
  EXPECT_GT(feasible, 1000);
  EXPECT_GT(compared - feasible, 1000);
}

// The same test on random 6 x 8 structure matrices (a spatial robot's size): the
// hyperplanes' normals come from 5 columns at a time (LU kernels, not cross products).
TEST(CableRobot, CapacityHyperplanesAgreeWithTheLpInSixDimensions) {
  std::mt19937 rng(37);
  std::uniform_real_distribution<double> u(-1, 1);
  int compared = 0, feasible = 0;
  for (int trial = 0; trial < 2000; ++trial) {
    Eigen::MatrixXd s(6, 8);
    for (Eigen::Index k = 0; k < s.size(); ++k) s.data()[k] = u(rng);
    // The wrench of tensions drawn a little beyond the limits: about as often in as out.
    Eigen::VectorXd t(8);
    for (int k = 0; k < 8; ++k) t[k] = 155 + 230 * u(rng);
    const Eigen::VectorXd w = s * t;
    const MarginLpResult lp = SolveMarginLp(s, w, 10, 300);
    ASSERT_TRUE(lp.solved) << lp.message;
    if (std::abs(lp.margin) < 1e-6 * 300) continue;
    EXPECT_EQ(CapacityMargin(CapacityHyperplanesOf(s, 10, 300), w) >= 0, lp.margin >= 0) << trial;
    ++compared;
    feasible += lp.margin >= 0;
  }
  RecordProperty("compared", compared);
  RecordProperty("feasible", feasible);
  EXPECT_GT(compared, 1900);
  EXPECT_GT(feasible, 200);
  EXPECT_GT(compared - feasible, 200);
}

// For four cables the hyperplanes and the closed form along the null space (two methods
// that share nothing) give the same verdict at random poses and wrenches.
TEST(CableRobot, CapacityHyperplanesOfFourCablesMatchTheClosedForm) {
  const CableRobotModel m = Paper();
  CableRobotData d(m);
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> u(-1, 1);
  int feasible = 0;
  for (int trial = 0; trial < 5000; ++trial) {
    if (!InverseKinematics(m, d, {0.9 * u(rng), 0.9 * u(rng), 40 * kDeg * u(rng)})) continue;
    const Eigen::Vector3d w(300 * u(rng), 300 * u(rng), 30 * u(rng));
    const auto [lo, hi] = FeasibleTensionRange(m);
    const double margin = CapacityMargin(CapacityHyperplanesOf(d.structure, lo, hi), w);
    if (std::abs(margin) < 1e-9 * m.t_max) continue;
    EXPECT_EQ(margin >= 0, TensionsFeasible(m, d, w)) << trial;
    feasible += margin >= 0;
  }
  EXPECT_GT(feasible, 200);
}

TEST(CableRobot, BadLayoutsAreRejectedWithTheReason) {
  Eigen::Matrix2Xd a(2, 4);
  a << -1, 1, 1, -1, -1, -1, 1, 1;
  const Eigen::Matrix2Xd p = 0.1 * a;
  auto expect = [&](const Eigen::Matrix2Xd& anchors, const Eigen::Matrix2Xd& att, double lo, double hi, const std::string& text) {
    try {
      CableRobotModel::Make(anchors, att, lo, hi);
      ADD_FAILURE() << "accepted: " << text;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  Eigen::Matrix2Xd coincident = a;
  coincident.col(1) = coincident.col(0);
  expect(coincident, p, 0, 1, "anchors 1 and 2 coincide");
  Eigen::Matrix2Xd collinear(2, 4);
  collinear << 0, 1, 2, 3, 0, 1, 2, 3;
  expect(collinear, p, 0, 1, "collinear");
  expect(a, p, 5, 1, "0 <= t_min <= t_max");
  expect(a.leftCols(2), p.leftCols(2), 0, 1, "at least 3 cables");
  expect(a, p.leftCols(3), 0, 1, "one attachment point per cable");
  expect(a, p, std::nan(""), 1, "t_min");
  expect(a, Eigen::Matrix2Xd::Constant(2, 4, 0.05), 0, 1, "the attachments coincide");
  // A pose with an attachment outside the frame, and a cable of zero length.
  const CableRobotModel m = Paper();
  CableRobotData d(m);
  ASSERT_TRUE(InverseKinematics(m, d, {0.95, 0, 0}));
  EXPECT_FALSE(InsideFrame(m, d));
  ASSERT_TRUE(InverseKinematics(m, d, {0, 0, 0}));
  EXPECT_TRUE(InsideFrame(m, d));
  EXPECT_FALSE(InverseKinematics(m, d, {-0.9, -0.75, 0}));  // P1 on A1
}

TEST(CableRobot, PaperTestIsTheSignOfEachCablesMoment) {
  const CableRobotModel m = Paper();
  CableRobotData d(m);
  ASSERT_TRUE(InverseKinematics(m, d, {0, 0, 0}));
  EXPECT_TRUE(PaperControllable(m, d));
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Vector3d pose(0.9 * u(rng), 0.9 * u(rng), 30 * kDeg * u(rng));
    ASSERT_TRUE(InverseKinematics(m, d, pose));
    // Section 2.2 literally: P on the same side of line P_i A_i as at the home pose.
    CableRobotData home(m);
    ASSERT_TRUE(InverseKinematics(m, home, Eigen::Vector3d::Zero()));
    bool same = true;
    for (int i = 0; i < 4; ++i) {
      auto side = [](const CableRobotData& s, const Eigen::Vector2d& centre, int k) {
        const Eigen::Vector2d to_a = s.cable.col(k), to_p = centre - s.p.col(k);
        return to_a.x() * to_p.y() - to_a.y() * to_p.x();
      };
      same = same && (side(d, pose.head<2>(), i) > 0) == (side(home, Eigen::Vector2d::Zero(), i) > 0);
    }
    EXPECT_EQ(PaperControllable(m, d), same) << trial;
  }
}

// The exact region of the paper's test (a convex polygon) holds exactly the poses that the
// one-pose functions accept at every orientation, on the paper's rectangle and on a 5-cable
// layout, for one orientation and for a range: 20,000 random poses each, those within 1e-9 m
// of an edge left out.
TEST(CableRobot, PaperTestRegionIsExactlyWhereThePoseTestsPass) {
  Eigen::Matrix2Xd anchors(2, 5), attachments(2, 5);
  anchors << 1.0, 0.3, -0.9, -1.1, 0.2, 0.1, 1.0, 0.8, -0.7, -1.2;
  attachments << 0.15, 0.0, -0.12, -0.1, 0.1, 0.0, 0.2, 0.05, -0.15, -0.12;
  const CableRobotModel layouts[] = {Paper(), CableRobotModel::Make(anchors, attachments, 10, 500)};
  const std::vector<std::vector<double>> orientations{
      {0.0}, {5 * kDeg}, {15 * kDeg}, {-5 * kDeg, -4 * kDeg, -3 * kDeg, -2 * kDeg, -1 * kDeg, 0.0, kDeg, 2 * kDeg, 3 * kDeg, 4 * kDeg, 5 * kDeg}};
  std::mt19937 rng(11);
  for (const CableRobotModel& m : layouts) {
    CableRobotData d(m);
    const Eigen::Vector2d lo = m.hull.rowwise().minCoeff(), hi = m.hull.rowwise().maxCoeff();
    std::uniform_real_distribution<double> ux(lo.x(), hi.x()), uy(lo.y(), hi.y());
    for (const auto& thetas : orientations) {
      const ConvexPolygon region = PaperTestRegion(m, thetas);
      ASSERT_GE(region.vertices.size(), 3u);
      EXPECT_GT(region.Area(), 0.0);
      int inside = 0, checked = 0;
      for (int trial = 0; trial < 20000; ++trial) {
        const Eigen::Vector2d p(ux(rng), uy(rng));
        double nearest = INFINITY;  // signed distance to the nearest edge, > 0 inside
        for (std::size_t k = 0; k < region.vertices.size(); ++k) {
          const Eigen::Vector2d a = region.vertices[k], e = region.vertices[(k + 1) % region.vertices.size()] - a;
          nearest = std::min(nearest, (e.x() * (p.y() - a.y()) - e.y() * (p.x() - a.x())) / e.norm());
        }
        if (std::abs(nearest) < 1e-9) continue;
        bool accepted = true;
        for (const double t : thetas) accepted = accepted && PlacePlatform(m, d, {p.x(), p.y(), t}) && PaperControllable(m, d);
        ASSERT_EQ(nearest > 0, accepted) << p.transpose() << " at distance " << nearest;
        inside += accepted, ++checked;
      }
      EXPECT_GT(inside, 100);  // the region is not a sliver of the box
      EXPECT_GT(checked, 19990);
    }
  }
}

// The contour of a region's test: on an annulus (a hole, so two boundaries, and saddle
// cells on its rim) every segment end lies on one of the two circles to within the
// bisection's resolution, and the total length is the two circumferences to within the
// chords' shortfall (< 0.1 % for cells of 1/40 of the box).
TEST(BoundaryContour, AnAnnulusHasBothCirclesAsItsBoundary) {
  const double inner = 0.35, outer = 0.8;
  const auto ring = [&](const Eigen::Vector2d& p) { return p.norm() >= inner && p.norm() <= outer; };
  const std::vector<Segment> segments = rehabopt::BoundaryContour({-1, -1}, {1, 1}, 81, ring, 16);
  double length = 0;
  for (const Segment& s : segments) {
    for (const Eigen::Vector2d& p : {s.a, s.b}) {
      const double r = p.norm();
      EXPECT_LT(std::min(std::abs(r - inner), std::abs(r - outer)), 2.0 / 80 / (1 << 15)) << p.transpose();
    }
    length += (s.b - s.a).norm();
  }
  const double circumferences = 2 * std::numbers::pi * (inner + outer);
  EXPECT_LT(length, circumferences);
  EXPECT_GT(length, 0.999 * circumferences);
  // A region cut by the box ends at the box: a half-plane gives one straight line across.
  const std::vector<Segment> half = rehabopt::BoundaryContour({-1, -1}, {1, 1}, 11, [](const Eigen::Vector2d& p) {
    return p.x() < 0.3;
  });
  double across = 0;
  for (const Segment& s : half) {
    EXPECT_NEAR(s.a.x(), 0.3, 1e-3);
    EXPECT_NEAR(s.b.x(), 0.3, 1e-3);
    across += (s.b - s.a).norm();
  }
  EXPECT_NEAR(across, 2.0, 1e-9);
}

// The 8-points-at-once kernel gives the one-pose functions' verdicts exactly, on the paper's
// rectangle and on irregular layouts (one with a triangular frame: an anchor inside the
// other three), at poses inside and outside the frame, with 1 to 4 wrenches.
TEST(CableLanes, SameVerdictsAsOnePoseAtATime) {
  Eigen::Matrix2Xd tri_a(2, 4), tri_p(2, 4), odd_a(2, 4), odd_p(2, 4);
  tri_a << -1, 1, 0, 0.1, -0.8, -0.8, 1, -0.2;  // the fourth anchor lies inside the triangle
  tri_p << -0.1, 0.1, 0.05, -0.05, -0.1, -0.1, 0.15, 0.12;
  odd_a << -1.2, 0.9, 1.1, -0.7, -0.9, -1.1, 0.8, 1.0;
  odd_p << -0.12, 0.1, 0.09, -0.1, -0.2, -0.25, 0.2, 0.25;
  // The last with each cable's own limits.
  const CableRobotModel models[] = {CableRobotModel::Rectangle(1, 1, 0.1, 0.25, 10, 500),
                                    CableRobotModel::Make(tri_a, tri_p, 5, 300), CableRobotModel::Make(odd_a, odd_p, 10, 500),
                                    CableRobotModel::Make(odd_a, odd_p, 10, 500, Eigen::Vector4d(10, 40, 5, 20),
                                                          Eigen::Vector4d(500, 250, 400, 300))};
  ASSERT_EQ(models[1].hull_lines.cols(), 3);
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1.25, 1.25), angle(-0.6, 0.6), load(-60, 60);
  constexpr int kLanes = FourCableLanes::kLanes;
  for (const CableRobotModel& m : models) {
    const FourCableLanes lanes(m);
    CableRobotData d(m);
    std::array<long long, 4> seen{};  // how often each verdict held where placed
    long long placed_count = 0;
    for (int group = 0; group < 3000; ++group) {
      std::vector<Eigen::Vector3d> wrenches(1 + group % 4);
      for (auto& w : wrenches) w = {load(rng), load(rng), 0.1 * load(rng)};
      FourCableLanes::Lanes x, y, t;
      for (int l = 0; l < kLanes; ++l) x[l] = u(rng), y[l] = u(rng), t[l] = angle(rng);
      FourCableLanes::Verdicts v;
      lanes.Test(x, y, t, wrenches, v);
      for (int l = 0; l < kLanes; ++l) {
        const bool placed = PlacePlatform(m, d, {x[l], y[l], t[l]});
        ASSERT_EQ(v.placed[l] != 0, placed) << x[l] << ", " << y[l] << ", " << t[l];
        if (!placed) continue;
        ++placed_count;
        bool feasible = true;
        for (const auto& w : wrenches) feasible = feasible && TensionsFeasible(m, d, w);
        ASSERT_EQ(v.paper[l] != 0, PaperControllable(m, d)) << x[l] << ", " << y[l] << ", " << t[l];
        ASSERT_EQ(v.closure[l] != 0, WrenchClosure(m, d)) << x[l] << ", " << y[l] << ", " << t[l];
        ASSERT_EQ(v.feasible[l] != 0, feasible) << x[l] << ", " << y[l] << ", " << t[l];
        seen[0] += v.paper[l], seen[1] += v.closure[l], seen[2] += v.feasible[l], seen[3] += v.paper[l] != v.closure[l];
      }
    }
    // Not a vacuous comparison: every verdict both held and failed somewhere.
    EXPECT_GT(placed_count, 1000);
    for (int k = 0; k < 3; ++k) {
      EXPECT_GT(seen[k], 0) << k;
      EXPECT_LT(seen[k], placed_count) << k;
    }
  }
  Eigen::Matrix2Xd five(2, 5);
  five << -1, 1, 1, -1, 0, -1, -1, 1, 1, 1.2;
  EXPECT_THROW(FourCableLanes(CableRobotModel::Make(five, 0.1 * five, 10, 500)), std::invalid_argument);
}

// The workspace sampler's blocks (8 points per kernel call, the tail of a block included)
// give ClassifyPoint's and WrenchFeasible's events for the same random draws.
TEST(CableLanes, SamplerBlocksMatchClassifyPoint) {
  const CableRobotModel m = CableRobotModel::Rectangle(1, 1, 0.1, 0.25, 10, 500);
  const WorkspaceSampler sampler(m);
  const std::vector<double> thetas = Linspace(-5 * std::numbers::pi / 180, 5 * std::numbers::pi / 180, 5);
  const std::vector<Eigen::Vector3d> wrenches{{20, 20, 2}, {-20, 20, -2}};
  const Eigen::Vector2d lo(-1, -1), hi(1, 1);
  constexpr long long n = 1003;
  std::vector<unsigned> events(n), feasible(n);
  std::vector<std::array<double, 2>> xy(n);
  CounterRng rng(9, 0), again(9, 0), rng2(9, 1), again2(9, 1);
  sampler.ClassifyBlock(rng, n, lo, hi, thetas, wrenches, events.data(), xy.data());
  sampler.FeasibleBlock(rng2, n, {-1, 1}, {-1, 1}, {-0.1, 0.1}, wrenches, feasible.data());
  CableRobotData d(m);
  std::array<int, 4> bits{};
  for (long long i = 0; i < n; ++i) {
    const double x = again.Uniform(lo.x(), hi.x()), y = again.Uniform(lo.y(), hi.y());
    ASSERT_EQ(xy[i][0], x);
    ASSERT_EQ(xy[i][1], y);
    ASSERT_EQ(events[i], ClassifyPoint(m, d, x, y, thetas, wrenches)) << i;
    const double fx = again2.Uniform(-1, 1), fy = again2.Uniform(-1, 1), ft = again2.Uniform(-0.1, 0.1);
    ASSERT_EQ(feasible[i], WrenchFeasible(m, d, {fx, fy, ft}, wrenches) ? 1u : 0u) << i;
    for (int b = 0; b < 4; ++b) bits[b] += (events[i] >> b) & 1u;
  }
  for (int b = 0; b < 4; ++b) EXPECT_GT(bits[b], 0) << b;  // every event occurs
}

// The samplers' chunks (512 samples, each starting its block's stream at its first sample)
// give the events of drawing each block from its start, one sample after the other.
TEST(CableLanes, ChunkedSamplingEqualsBlockBySampleOrder) {
  const CableRobotModel m = CableRobotModel::Rectangle(1, 1, 0.1, 0.25, 10, 500);
  const WorkspaceSampler sampler(m);
  const std::vector<double> thetas{-0.05, 0.0, 0.05};
  const std::vector<Eigen::Vector3d> wrenches{{20, 20, 2}};
  const Eigen::Vector2d lo(-1, -1), hi(1, 1);
  constexpr long long n = 10000;
  std::vector<unsigned> classified(n), feasible(n), reference(n), reference_feasible(n);
  ForEachRange(n, 4, WorkspaceSampler::kClassifyDraws, [&](long long first, long long last, CounterRng& rng) {
    sampler.ClassifyBlock(rng, last - first, lo, hi, thetas, wrenches, classified.data() + first);
  });
  ForEachRange(n, 4, WorkspaceSampler::kFeasibleDraws, [&](long long first, long long last, CounterRng& rng) {
    sampler.FeasibleBlock(rng, last - first, {-1, 1}, {-1, 1}, {-0.1, 0.1}, wrenches, feasible.data() + first);
  });
  for (long long b = 0; b * kMonteCarloBlock < n; ++b) {
    const long long first = b * kMonteCarloBlock, count = std::min(kMonteCarloBlock, n - first);
    CounterRng r1(4, static_cast<std::uint64_t>(b)), r2(4, static_cast<std::uint64_t>(b));
    sampler.ClassifyBlock(r1, count, lo, hi, thetas, wrenches, reference.data() + first);
    sampler.FeasibleBlock(r2, count, {-1, 1}, {-1, 1}, {-0.1, 0.1}, wrenches, reference_feasible.data() + first);
  }
  EXPECT_EQ(classified, reference);
  EXPECT_EQ(feasible, reference_feasible);
}

// The declared parameters [a, b, e, f, t_min, t_max] are the rectangle's, in that order.
TEST(CableRobot, EachParameterSetsTheDimensionOfItsName) {
  const PlanarLayout rectangle = PlanarLayout::Rectangle();
  std::vector<std::string> names;
  for (const auto& s : rectangle.Parameters()) names.push_back(s.name);
  EXPECT_EQ(names, (std::vector<std::string>{"a", "b", "e", "f", "t_min", "t_max"}));
  const CableRobotModel m = rectangle.RobotFrom(std::vector<double>{1.1, 0.9, 0.2, 0.3, 5.0, 400.0});
  EXPECT_EQ(m.anchors(0, 2), 1.1);
  EXPECT_EQ(m.anchors(1, 2), 0.9);
  EXPECT_EQ(m.attachments(0, 2), 0.2);
  EXPECT_EQ(m.attachments(1, 2), 0.3);
  EXPECT_EQ(m.t_min, 5.0);
  EXPECT_EQ(m.t_max, 400.0);
  EXPECT_THROW(rectangle.RobotFrom(std::vector<double>{1.0, 1.0}), std::invalid_argument);
}

// Any layout: cable i's anchor and attachment coordinates, then the common tension limits,
// then each cable's; the rectangle written coordinate by coordinate is the same robot as
// the rectangle.
TEST(CableRobot, GeneralLayoutParametersAreEachCablesCoordinates) {
  const PlanarLayout three = PlanarLayout::General(3);
  std::vector<std::string> names;
  for (const auto& s : three.Parameters()) names.push_back(s.name);
  EXPECT_EQ(names, (std::vector<std::string>{"anchor_1_x", "anchor_1_y", "attachment_1_x", "attachment_1_y",
                                             "anchor_2_x", "anchor_2_y", "attachment_2_x", "attachment_2_y",
                                             "anchor_3_x", "anchor_3_y", "attachment_3_x", "attachment_3_y", "t_min",
                                             "t_max", "t_min_1", "t_max_1", "t_min_2", "t_max_2", "t_min_3",
                                             "t_max_3"}));
  // A study may leave each cable's limits out: they take the common ones.
  EXPECT_EQ(three.Parameters()[14].default_from, "t_min");
  EXPECT_EQ(three.Parameters()[15].default_from, "t_max");
  const CableRobotModel rect = PlanarLayout::Rectangle().RobotFrom(std::vector<double>{1.1, 0.9, 0.2, 0.3, 5.0, 400.0});
  std::vector<double> p;
  for (int i = 0; i < 4; ++i) {
    p.insert(p.end(), {rect.anchors(0, i), rect.anchors(1, i), rect.attachments(0, i), rect.attachments(1, i)});
  }
  p.insert(p.end(), {5.0, 400.0});
  for (int i = 0; i < 4; ++i) p.insert(p.end(), {5.0, 400.0});
  const CableRobotModel general = PlanarLayout::General(4).RobotFrom(p);
  EXPECT_EQ(general.anchors, rect.anchors);
  EXPECT_EQ(general.attachments, rect.attachments);
  EXPECT_EQ(general.hull, rect.hull);
  EXPECT_EQ(general.home_side, rect.home_side);
  EXPECT_EQ(general.t_max, 400.0);
  EXPECT_EQ(general.t_upper, rect.t_upper);
  EXPECT_THROW(PlanarLayout::General(4).RobotFrom(std::vector<double>(18, 0.0)), std::invalid_argument);
  EXPECT_THROW(PlanarLayout::General(2), std::invalid_argument);
  EXPECT_THROW(PlanarLayout::General(PlanarLayout::kMaxCables + 1), std::invalid_argument);
  p[4] = p[0], p[5] = p[1];  // anchor 2 on anchor 1
  EXPECT_THROW(PlanarLayout::General(4).RobotFrom(p), std::invalid_argument);
  // A point platform (e = f = 0): no moment at any pose.
  try {
    PlanarLayout::Rectangle().RobotFrom(std::vector<double>{1.0, 1.0, 0.0, 0.0, 10.0, 500.0});
    ADD_FAILURE() << "a point platform was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("the attachments coincide"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace rehabopt::cable_robot
