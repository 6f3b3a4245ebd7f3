// Spatial (6-DOF) cable robots: inverse kinematics at hand-computed poses, the structure
// matrix as each cable's force and moment, cable speeds against finite differences, the
// wrench-box test against GLPK's LP at the box's 64 corners, the workspace evaluator against
// an LP classification of the same samples and across thread counts, the study file.
#include <array>
#include <gtest/gtest.h>

#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

#include "engine/study.hpp"
#include "evaluators/monte_carlo.hpp"
#include "evaluators/registry.hpp"
#include "problems/cable_robot/spatial_cable_robot.hpp"
#include "problems/cable_robot/tension_lp.hpp"
#include "spatial_box.hpp"
#include "study_text.hpp"

namespace rehabopt::cable_robot {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

SpatialCableRobot Box() { return SpatialBox(); }

TEST(SpatialCableRobot, InverseKinematicsAtHandComputedPoses) {
  const SpatialCableRobot robot = Box();
  SpatialCableData d(robot);
  ASSERT_TRUE(InverseKinematics(robot, d, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity()));
  // Cable 1: (-0.6, -0.5, 0.8) - (-0.18, -0.12, 0.05) = (-0.42, -0.38, 0.75).
  EXPECT_NEAR(d.length[0], std::sqrt(0.42 * 0.42 + 0.38 * 0.38 + 0.75 * 0.75), 1e-15);
  // Yaw by 90 deg and a shift: attachment 1 goes to (0.12, -0.18, 0.05) + (0.1, 0, -0.2).
  ASSERT_TRUE(InverseKinematics(robot, d, {0.1, 0.0, -0.2}, RollPitchYaw(0, 0, 90 * kDeg)));
  const Eigen::Vector3d cable = Eigen::Vector3d(-0.6, -0.5, 0.8) - Eigen::Vector3d(0.22, -0.18, -0.15);
  EXPECT_NEAR(d.length[0], cable.norm(), 1e-14);
  EXPECT_LT((d.u.col(0) - cable.normalized()).norm(), 1e-14);
  // Each column is the cable's unit force and its moment about the platform's point.
  EXPECT_LT((d.structure.col(0).tail<3>() - Eigen::Vector3d(0.12, -0.18, 0.05).cross(cable.normalized())).norm(), 1e-14);
  // Roll by 90 deg turns y into z; pitch by 90 deg turns z into x; yaw is applied last.
  EXPECT_LT((RollPitchYaw(90 * kDeg, 0, 0) * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_LT((RollPitchYaw(0, 90 * kDeg, 0) * Eigen::Vector3d::UnitZ() - Eigen::Vector3d::UnitX()).norm(), 1e-15);
  EXPECT_LT((RollPitchYaw(90 * kDeg, 0, 90 * kDeg) * Eigen::Vector3d::UnitY() - Eigen::Vector3d::UnitZ()).norm(),
            1e-15);
}

// l'_i = -S^T [v; omega] against central differences of the lengths along
// p(h) = p + v h, R(h) = exp(omega h) R.
TEST(SpatialCableRobot, CableSpeedsMatchFiniteDifferences) {
  const SpatialCableRobot robot = Box();
  SpatialCableData d(robot), dp(robot), dm(robot);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d p(0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)), v(u(rng), u(rng), u(rng)), w(u(rng), u(rng), u(rng));
    const Eigen::Matrix3d r = RollPitchYaw(0.3 * u(rng), 0.3 * u(rng), 0.3 * u(rng));
    ASSERT_TRUE(InverseKinematics(robot, d, p, r));
    const double h = 1e-6;
    auto turned = [&](double t) { return Eigen::Matrix3d(Eigen::AngleAxisd(w.norm() * t, w.normalized()) * r); };
    ASSERT_TRUE(InverseKinematics(robot, dp, p + v * h, turned(h)));
    ASSERT_TRUE(InverseKinematics(robot, dm, p - v * h, turned(-h)));
    const Eigen::VectorXd fd = (dp.length - dm.length) / (2 * h);
    EXPECT_LT((CableSpeeds(d, v, w) - fd).cwiseAbs().maxCoeff(), 1e-8) << trial;
  }
}

// A random layout of m cables: anchors on the unit sphere, attachments 0.2 m out, each
// turned off the radial direction so that the cables apply moments both ways (most such
// layouts lack wrench closure at most poses).
SpatialCableRobot RandomLayout(std::mt19937& rng, int m) {
  std::uniform_real_distribution<double> u(-1, 1);
  Eigen::Matrix3Xd a(3, m), b(3, m);
  for (int i = 0; i < m; ++i) {
    a.col(i) << u(rng), u(rng), u(rng);
    b.col(i) << u(rng), u(rng), u(rng);
    a.col(i) = a.col(i).normalized();
    b.col(i) = 0.2 * (a.col(i) + 0.8 * b.col(i).normalized()).normalized();
  }
  return SpatialCableRobot::Make(a, b, 10, 500);
}

// The same with each cable's own limits, from [5, 30] to [250, 500] N.
SpatialCableRobot WithOwnLimits(const SpatialCableRobot& robot, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(0, 1);
  Eigen::VectorXd lower(robot.num_cables()), upper(robot.num_cables());
  for (int i = 0; i < robot.num_cables(); ++i) lower[i] = 5 + 25 * u(rng), upper[i] = 250 + 250 * u(rng);
  return SpatialCableRobot::Make(robot.anchors, robot.attachments, robot.t_min, robot.t_max,
                                 Suspension::kFullyConstrained, lower, upper);
}

// Hyperplane shifting in 6-D against the LP (GLPK) at each of the box's 64 corners, on the
// box robot and random 7-, 8-, 10- and 12-cable layouts (null spaces of 1, 2, 4 and 6
// dimensions; mostly without wrench closure; every third with each cable's own limits),
// 40 random poses each. Cases within 1e-6 t_max of the boundary are left out.
TEST(SpatialCableRobot, WrenchBoxFeasibilityAgreesWithTheLpAtEveryCorner) {
  std::mt19937 rng(17);
  std::uniform_real_distribution<double> u(-1, 1);
  int compared = 0, feasible = 0;
  for (int layout = 0; layout < 13; ++layout) {
    const int m = std::array{8, 7, 10, 12}[layout % 4];
    const SpatialCableRobot common = layout == 0 ? Box() : RandomLayout(rng, m);
    const SpatialCableRobot robot = layout % 3 == 2 ? WithOwnLimits(common, rng) : common;
    SpatialCableData d(robot);
    for (int trial = 0; trial < 40; ++trial) {
      ASSERT_TRUE(InverseKinematics(robot, d, {0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)},
                                    RollPitchYaw(0.2 * u(rng), 0.2 * u(rng), 0.2 * u(rng))));
      Wrench6 centre, half;
      for (int k = 0; k < 6; ++k) centre[k] = (k < 3 ? 10 : 0.5) * u(rng), half[k] = (k < 3 ? 5 : 0.25) * (1 + u(rng));
      double worst = INFINITY;
      for (int corner = 0; corner < 64; ++corner) {
        Wrench6 w = centre;
        for (int k = 0; k < 6; ++k) w[k] += (corner >> k & 1 ? 1 : -1) * half[k];
        const MarginLpResult lp = SolveMarginLp(d.structure, w, robot.t_lower, robot.t_upper);
        ASSERT_TRUE(lp.solved) << lp.message;
        worst = std::min(worst, lp.margin);
      }
      if (std::abs(worst) < 1e-6 * robot.t_max) continue;
      EXPECT_EQ(WrenchBoxFeasible(robot, d, centre, half), worst > 0) << layout << ", " << trial << ": " << worst;
      ++compared;
      feasible += worst > 0;
    }
  }
  EXPECT_GT(compared, 450);
  EXPECT_GT(feasible, 40);
  EXPECT_LT(feasible, compared - 40);
}

// And single wrenches (boxes of no width) at 10,000 random poses of the box robot and of
// random 8-cable layouts: the hyperplanes' verdict against one LP each.
TEST(SpatialCableRobot, WrenchFeasibilityAgreesWithTheLpAtTenThousandPoses) {
  std::mt19937 rng(23);
  std::uniform_real_distribution<double> u(-1, 1);
  int compared = 0, feasible = 0;
  for (int layout = 0; layout < 10; ++layout) {
    const SpatialCableRobot robot = layout == 0 ? Box() : RandomLayout(rng, 8);
    SpatialCableData d(robot);
    for (int trial = 0; trial < 1000; ++trial) {
      ASSERT_TRUE(InverseKinematics(robot, d, {0.1 * u(rng), 0.1 * u(rng), 0.1 * u(rng)},
                                    RollPitchYaw(0.2 * u(rng), 0.2 * u(rng), 0.2 * u(rng))));
      Wrench6 w;
      for (int k = 0; k < 6; ++k) w[k] = (k < 3 ? 30 : 2) * u(rng) + (k == 2 ? 100 : 0);
      const MarginLpResult lp = SolveMarginLp(d.structure, w, robot.t_min, robot.t_max);
      ASSERT_TRUE(lp.solved) << lp.message;
      if (std::abs(lp.margin) < 1e-6 * robot.t_max) continue;
      EXPECT_EQ(WrenchBoxFeasible(robot, d, w, Wrench6::Zero()), lp.margin > 0) << layout << ", " << trial;
      ++compared;
      feasible += lp.margin > 0;
    }
  }
  EXPECT_GT(compared, 9900);
  EXPECT_GT(feasible, 300);  // both outcomes (most random layouts lack wrench closure)
  EXPECT_LT(feasible, compared - 1000);
}

// RollPitchYaw (FastSinCos) is the product of Eigen's rotations about z, y and x.
TEST(SpatialCableRobot, RollPitchYawIsTheProductOfTheThreeRotations) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-4, 4);
  for (int trial = 0; trial < 1000; ++trial) {
    const double roll = u(rng), pitch = u(rng), yaw = u(rng);
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                               Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
                                  .toRotationMatrix();
    EXPECT_LT((RollPitchYaw(roll, pitch, yaw) - r).cwiseAbs().maxCoeff(), 4e-15) << trial;  // a few ulps
  }
}

// The lanes kernel gives the one-pose functions' verdicts, bit for bit, on 7-, 8-, 10- and
// 12-cable layouts at random poses (inside and outside the workspace, and a cable of zero
// length), for full and partial batches.
TEST(SpatialCableRobot, LanesGiveTheOnePoseVerdicts) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> u(-1, 1);
  int feasible = 0, infeasible = 0;
  for (int layout = 0; layout < 8; ++layout) {
    const int m = std::array{8, 7, 10, 12}[layout % 4];
    const SpatialCableRobot robot = layout == 0 ? Box() : RandomLayout(rng, m);
    Wrench6 centre, half;
    centre << 0, 0, 100, 0, 0, 0;
    half << 20, 20, 20, 2, 2, 2;
    const SpatialLanes lanes(robot, centre, half);
    SpatialCableData d(robot);
    for (int batch = 0; batch < 60; ++batch) {
      SpatialLanes::Poses pose;
      for (int l = 0; l < SpatialLanes::kLanes; ++l) {
        for (int k = 0; k < 6; ++k) pose[k][l] = (k < 3 ? 0.15 : 0.3) * u(rng);
      }
      if (batch == 0) {  // the platform's attachment 1 on anchor 1: a cable of zero length
        for (int k = 0; k < 3; ++k) pose[k][0] = robot.anchors(k, 0) - robot.attachments(k, 0), pose[3 + k][0] = 0;
      }
      const int count = batch % 5 == 4 ? 3 : SpatialLanes::kLanes;
      std::array<bool, SpatialLanes::kLanes> verdict;
      lanes.Test(pose, count, verdict);
      for (int l = 0; l < count; ++l) {
        const bool placed = InverseKinematics(robot, d, {pose[0][l], pose[1][l], pose[2][l]},
                                              RollPitchYaw(pose[3][l], pose[4][l], pose[5][l]));
        if (batch == 0 && l == 0) {
          EXPECT_FALSE(placed);
        }
        const bool one = placed && WrenchBoxFeasible(robot, d, centre, half);
        EXPECT_EQ(verdict[l], one) << layout << ", " << batch << ", " << l;
        (one ? feasible : infeasible) += 1;
      }
    }
  }
  EXPECT_GT(feasible, 200);
  EXPECT_GT(infeasible, 200);
}

TEST(SpatialCableRobot, BadLayoutsAreRejectedWithTheReason) {
  const SpatialCableRobot box = Box();
  auto why = [](const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b) -> std::string {
    try {
      SpatialCableRobot::Make(a, b, 10, 500);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(why(box.anchors.leftCols(6), box.attachments.leftCols(6)).find("at least 7 cables"), std::string::npos);
  Eigen::Matrix3Xd flat = box.anchors;
  flat.row(2).setZero();
  flat.rightCols(4).row(0) *= 0.5;  // the lower posts moved in: 8 distinct anchors, all at z = 0
  EXPECT_NE(why(flat, box.attachments).find("one plane"), std::string::npos);
  Eigen::Matrix3Xd same = box.anchors;
  same.col(3) = same.col(0);
  EXPECT_NE(why(same, box.attachments).find("anchors 1 and 4 coincide"), std::string::npos);
  // Attachments on one line (here the z axis): the platform turns freely about it.
  Eigen::Matrix3Xd line = Eigen::Matrix3Xd::Zero(3, 8);
  line.row(2) = box.attachments.row(2);
  EXPECT_NE(why(box.anchors, line).find("lie on one line"), std::string::npos);
}

std::vector<double> Parameters(const SpatialCableRobot& robot) { return SpatialParameterVector(robot); }

// A suspended robot: 6 cables from a hexagon of ceiling anchors 1 m above the platform's
// home to a hexagon of attachments turned by 40 deg (a RoboCrane-like layout), or 8 from an
// octagon; its load box's centre carries a 30 kg platform.
SpatialCableRobot Suspended(int m) {
  Eigen::Matrix3Xd a(3, m), b(3, m);
  for (int i = 0; i < m; ++i) {
    const double phi = 2 * std::numbers::pi * i / m, psi = phi + (i % 2 ? 40 : -40) * kDeg;
    a.col(i) << 0.8 * std::cos(phi), 0.8 * std::sin(phi), 1.0;
    b.col(i) << 0.2 * std::cos(psi), 0.2 * std::sin(psi), 0.0;
  }
  return SpatialCableRobot::Make(a, b, 5, 500, Suspension::kSuspended);
}

// The evaluator's fraction against the same samples classified by the LP at the 64 corners
// (the sampler's draws re-made here: 6 per sample, x y z roll pitch yaw, from StreamAt), and
// the same counts on 1 and 2 threads; for the box robot under a 150 N support and for the
// suspended 6- and 8-cable robots under their weight.
void ExpectTheLpsFraction(const SpatialCableRobot& robot, const char* kind, const Wrench6& centre, const Wrench6& half) {
  const EvaluatorSpec* spec = FindEvaluator("spatial_workspace");
  Settings s = spec->Defaults();
  s["samples"] = {300};
  s["load_centre"] = {centre[0], centre[1], centre[2]};
  s["load_centre_moment"] = {centre[3], centre[4], centre[5]};
  s["load"] = {half[0], half[1], half[2]};
  s["load_moment"] = {half[3], half[4], half[5]};
  s["region_x"] = s["region_y"] = s["region_z"] = {-0.1, 0.1};
  const auto problem = FindProblem(kind)->MakeProblem({{"cables", robot.num_cables()}});
  std::vector<double> one(2), two(2);
  {
    Settings more = s;
    more["samples"] = {20000};  // many chunks, for the threads to share
    const auto many = spec->Make(more, *problem);
    const tbb::global_control c1(tbb::global_control::max_allowed_parallelism, 1);
    ASSERT_TRUE(many->Eval(Parameters(robot), one).ok());
    const tbb::global_control c2(tbb::global_control::max_allowed_parallelism, 2);
    ASSERT_TRUE(many->Eval(Parameters(robot), two).ok());
    EXPECT_EQ(one, two);
  }
  ASSERT_TRUE(spec->Make(s, *problem)->Eval(Parameters(robot), one).ok());
  SpatialCableData d(robot);
  int hits = 0;
  for (long long i = 0; i < 300; ++i) {
    CounterRng rng = StreamAt(1, i, 6);
    const double x = rng.Uniform(-0.1, 0.1), y = rng.Uniform(-0.1, 0.1), z = rng.Uniform(-0.1, 0.1);
    const double roll = rng.Uniform(-5 * kDeg, 5 * kDeg), pitch = rng.Uniform(-5 * kDeg, 5 * kDeg),
                 yaw = rng.Uniform(-5 * kDeg, 5 * kDeg);
    ASSERT_TRUE(InverseKinematics(robot, d, {x, y, z}, RollPitchYaw(roll, pitch, yaw)));
    double worst = INFINITY;
    for (int corner = 0; corner < 64; ++corner) {
      Wrench6 w = centre;
      for (int k = 0; k < 6; ++k) w[k] += (corner >> k & 1 ? 1 : -1) * half[k];
      worst = std::min(worst, SolveMarginLp(d.structure, w, robot.t_min, robot.t_max).margin);
    }
    hits += worst >= 0;
  }
  EXPECT_DOUBLE_EQ(one[0], hits / 300.0) << kind;
  EXPECT_GT(hits, 30) << kind << ", " << robot.num_cables() << " cables";
  EXPECT_LT(hits, 270) << kind << ", " << robot.num_cables() << " cables";  // both outcomes: the region is larger than the workspace
}

TEST(SpatialCableRobot, WorkspaceFractionIsTheLpsOnTheSameSamples) {
  Wrench6 centre, half;
  centre << 0, 0, 150, 0, 0, 0;
  half << 50, 50, 50, 5, 5, 5;
  ExpectTheLpsFraction(Box(), "cable_robot.spatial", centre, half);
  centre << 0, 0, 30 * 9.81, 0, 0, 0;
  half << 20, 20, 20, 2, 2, 2;
  ExpectTheLpsFraction(Suspended(6), "cable_robot.spatial_suspended", centre, half);
  half << 30, 30, 30, 3, 3, 3;  // 8 cables hold more
  ExpectTheLpsFraction(Suspended(8), "cable_robot.spatial_suspended", centre, half);
}

// What a suspended robot may be that a fully constrained one may not: 6 cables, anchors in
// one plane; and what it may not be either.
TEST(SpatialCableRobot, SuspendedRobotsTakeSixCablesAndCeilingAnchors) {
  const SpatialCableRobot six = Suspended(6);
  auto why = [](const Eigen::Matrix3Xd& a, const Eigen::Matrix3Xd& b, Suspension s) -> std::string {
    try {
      SpatialCableRobot::Make(a, b, 5, 500, s);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(why(six.anchors, six.attachments, Suspension::kSuspended), "");
  EXPECT_NE(why(six.anchors, six.attachments, Suspension::kFullyConstrained).find("cable_robot.spatial_suspended"),
            std::string::npos);
  const SpatialCableRobot eight = Suspended(8);
  EXPECT_NE(why(eight.anchors, eight.attachments, Suspension::kFullyConstrained).find("one plane"), std::string::npos);
  EXPECT_NE(why(six.anchors.leftCols(5), six.attachments.leftCols(5), Suspension::kSuspended).find("6 to 12 cables"),
            std::string::npos);
  // With 6 cables the tensions are unique: feasible iff S^-1 w is within the limits.
  SpatialCableData d(six);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1, 1);
  int feasible = 0;
  for (int trial = 0; trial < 200; ++trial) {
    ASSERT_TRUE(InverseKinematics(six, d, {0.2 * u(rng), 0.2 * u(rng), 0.2 * u(rng)},
                                  RollPitchYaw(0.2 * u(rng), 0.2 * u(rng), 0.2 * u(rng))));
    Wrench6 w;
    w << 20 * u(rng), 20 * u(rng), 300 + 50 * u(rng), 2 * u(rng), 2 * u(rng), 2 * u(rng);
    const Eigen::Matrix<double, 6, 6> s = d.structure;
    const Eigen::Matrix<double, 6, 1> t = s.partialPivLu().solve(w);
    const double margin = std::min(t.minCoeff() - six.t_min, six.t_max - t.maxCoeff());
    if (std::abs(margin) < 1e-6) continue;
    EXPECT_EQ(WrenchBoxFeasible(six, d, w, Wrench6::Zero()), margin > 0) << trial;
    feasible += margin > 0;
  }
  EXPECT_GT(feasible, 20);
  EXPECT_LT(feasible, 180);
}

TEST(SpatialCableRobot, AStudyStatesTheCableCountAndEveryCoordinate) {
  std::string text = "[study]\nname = \"s\"\n\n[problem]\nkind = \"cable_robot.spatial\"\ncables = 8\nt_min_N = 10.0\n"
                     "t_max_N = 500.0\n";
  const SpatialCableRobot robot = Box();
  const char* axes[] = {"x", "y", "z"};
  for (int i = 0; i < 8; ++i) {
    for (int k = 0; k < 3; ++k) {
      if (i == 0 && k == 2) continue;  // anchor_1_z: the design variable
      text += "anchor_" + std::to_string(i + 1) + "_" + axes[k] + "_mm = " + std::to_string(1000 * robot.anchors(k, i)) + "\n";
    }
    for (int k = 0; k < 3; ++k) {
      text += "attachment_" + std::to_string(i + 1) + "_" + axes[k] + "_mm = " +
              std::to_string(1000 * robot.attachments(k, i)) + "\n";
    }
  }
  text += "\n[[design]]\nname = \"anchor_1_z_mm\"\nlower = 500.0\nupper = 1500.0\n\n[objective]\nevaluator = "
          "\"spatial_frame\"\noutput = \"volume_m3\"\nsense = \"minimize\"\n\n[solver]\nbackend = \"nlopt:LN_COBYLA\"\n";
  const Study s = ParseStudy(text, "s.toml");
  EXPECT_EQ(s.problem->parameters.size(), 66u);  // 8 x 6 coordinates, 2 common limits, 8 x 2 per-cable ones (defaults)
  std::vector<double> p;
  ASSERT_EQ(ParametersAt(s, std::vector<double>{0.8}, p), "");
  const std::vector<double> expected = Parameters(robot);
  ASSERT_EQ(p.size(), expected.size());
  for (std::size_t i = 0; i < p.size(); ++i) EXPECT_NEAR(p[i], expected[i], 1e-12) << i;
  study_text::ExpectError(study_text::Replace(text, "cables = 8", "cables = 6"), "6", {"cables", "[7, 12]", "got 6"});
}

}  // namespace
}  // namespace rehabopt::cable_robot
