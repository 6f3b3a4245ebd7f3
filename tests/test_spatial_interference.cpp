// Interference of spatial cable robots (problems/cable_robot/spatial_interference.hpp) and
// the `spatial_interference` evaluator: the convex hull's faces, a cable through the
// harness worked on paper, the least clearance as the minimum over every pair and obstacle,
// the evaluator's shares on 1 and 2 threads and against spatial_workspace where nothing
// interferes, and bad settings refused by name.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "evaluators/analysis.hpp"
#include "evaluators/registry.hpp"
#include "problems/cable_robot/spatial_interference.hpp"
#include "problems/common/capsule.hpp"
#include "problems/registry.hpp"
#include "ipopt_small_qp.hpp"
#include "spatial_box.hpp"

namespace rehabopt::cable_robot {
namespace {
using Eigen::Vector3d;

// The faces of a cube's corners are its six sides, each with its inward normal; a
// tetrahedron has four; points in one plane span no body.
TEST(SpatialInterference, TheHullOfACubeHasSixFacesAndAFlatSetNone) {
  Eigen::Matrix3Xd cube(3, 8);
  for (int k = 0; k < 8; ++k) cube.col(k) << (k & 1 ? 0.1 : -0.1), (k & 2 ? 0.1 : -0.1), (k & 4 ? 0.1 : -0.1);
  const Eigen::Matrix4Xd faces = ConvexHullPlanes(cube);
  ASSERT_EQ(faces.cols(), 6);
  for (Eigen::Index f = 0; f < 6; ++f) {
    EXPECT_NEAR(faces.col(f).head<3>().cwiseAbs().sum(), 1.0, 1e-15);  // an axis
    EXPECT_NEAR(faces(3, f), -0.1, 1e-15);                               // n . x > -0.1 inside
  }
  Eigen::Matrix3Xd tetra(3, 4);
  tetra << 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1;
  EXPECT_EQ(ConvexHullPlanes(tetra).cols(), 4);
  Eigen::Matrix3Xd flat = cube.leftCols(4);  // the four corners of z = -0.1
  EXPECT_EQ(ConvexHullPlanes(flat).cols(), 0);
}

// The box robot (tests/spatial_box.hpp) at home: its nearest cables are the upper and the
// lower one of a corner, 0.1 m apart at the harness, less one diameter; none interferes.
// Cable 1 taken to a lower post across the frame, (0.6, 0.5, -0.5) m, enters the harness at
// its attachment (-0.18, -0.12, 0.05) on the top face and leaves through the bottom
// (z = -0.05) at t = 0.1 / 0.55 of its length sqrt(0.78^2 + 0.62^2 + 0.55^2).
TEST(SpatialInterference, TheBoxRobotAtHomeAndACableThroughItsHarness) {
  SpatialInterferenceModel model;
  const SpatialInterference home = SpatialInterferenceChecker(SpatialBox(), model).At(Vector3d::Zero(), Eigen::Matrix3d::Identity());
  EXPECT_NEAR(home.clearance, 0.1 - 0.004, 1e-15);
  EXPECT_FALSE(home.cables || home.cable_platform || home.obstacle);
  EXPECT_EQ(home.penetration, 0.0);

  const SpatialCableRobot box = SpatialBox();
  Eigen::Matrix3Xd anchors = box.anchors;
  anchors.col(0) << 0.6, 0.5, -0.5;
  const SpatialCableRobot through = SpatialCableRobot::Make(anchors, box.attachments, 10, 500);
  const SpatialInterference f = SpatialInterferenceChecker(through, model).At(Vector3d::Zero(), Eigen::Matrix3d::Identity());
  EXPECT_NEAR(f.penetration, 0.1 / 0.55 * std::sqrt(0.78 * 0.78 + 0.62 * 0.62 + 0.55 * 0.55), 1e-12);
  EXPECT_EQ(f.penetrating, 0);
  EXPECT_TRUE(f.cable_platform);
}

// The platform's body as drawn: the box harness's 12 edges (each along one axis, of its
// 360, 240 or 100 mm); a flat harness of seven points on a circle and one at its centre,
// the seven in turn (the centre is inside).
TEST(SpatialInterference, TheBodysEdgesAreTheHullsEdges) {
  const SpatialCableRobot box = SpatialBox();
  SpatialInterferenceModel model;
  const auto edges = SpatialInterferenceChecker(box, model).BodyEdges();
  ASSERT_EQ(edges.size(), 12u);
  int along[3] = {0, 0, 0};
  for (const auto& [i, j] : edges) {
    const Vector3d d = (box.attachments.col(i) - box.attachments.col(j)).cwiseAbs();
    int axes = 0;
    for (int k = 0; k < 3; ++k) axes += d[k] > 1e-12;
    ASSERT_EQ(axes, 1) << i << " " << j;
    for (int k = 0; k < 3; ++k) along[k] += d[k] > 1e-12;
    EXPECT_NEAR(d.maxCoeff(), d[0] > 1e-12 ? 0.36 : d[1] > 1e-12 ? 0.24 : 0.1, 1e-12);
  }
  EXPECT_EQ(along[0], 4);
  EXPECT_EQ(along[1], 4);
  EXPECT_EQ(along[2], 4);

  Eigen::Matrix3Xd flat(3, 8);
  for (int i = 0; i < 7; ++i) flat.col(i) << 0.2 * std::cos(2 * M_PI * i / 7), 0.2 * std::sin(2 * M_PI * i / 7), 0.0;
  flat.col(7).setZero();
  const SpatialCableRobot hung = SpatialCableRobot::Make(box.anchors, flat, 10, 500);
  const auto outline = SpatialInterferenceChecker(hung, model).BodyEdges();
  ASSERT_EQ(outline.size(), 7u);
  for (const auto& [i, j] : outline) {
    EXPECT_NE(i, 7);
    EXPECT_TRUE(j == (i + 1) % 7 || i == (j + 1) % 7) << i << " " << j;  // neighbours on the circle
  }
}

// The distance from a segment to a convex solid against brute force: a 200 x 300 x 100 mm
// box turned by a random rotation, random segments near it, each against the least
// point-to-box distance (clamping, in the box's own frame) over 2001 points along it; a
// segment through the box is at 0. A checker with the box as an obstacle (grown by 10 mm)
// measures a cable's clearance as that distance less the radius and half a diameter.
TEST(SpatialInterference, TheDistanceToAConvexSolidIsBruteForces) {
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1, 1);
  const Vector3d lo(0, 0, 0), hi(0.2, 0.3, 0.1);
  int compared = 0, touching = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Matrix3d turn = Eigen::Quaterniond(u(rng), u(rng), u(rng), u(rng)).normalized().toRotationMatrix();
    std::vector<Vector3d> corners;
    for (int k = 0; k < 8; ++k) corners.push_back(turn * Vector3d(k & 1 ? hi.x() : 0, k & 2 ? hi.y() : 0, k & 4 ? hi.z() : 0));
    const ConvexSolid box(corners);
    ASSERT_EQ(box.planes.cols(), 6);
    ASSERT_EQ(box.faces.size(), 6u);
    const Vector3d a = turn * Vector3d(0.1 + 0.3 * u(rng), 0.15 + 0.3 * u(rng), 0.05 + 0.3 * u(rng));
    const Vector3d b = turn * Vector3d(0.1 + 0.3 * u(rng), 0.15 + 0.3 * u(rng), 0.05 + 0.3 * u(rng));
    double brute = INFINITY;
    constexpr int kSteps = 2000;
    for (int k = 0; k <= kSteps; ++k) {
      const Vector3d x = turn.transpose() * (a + (b - a) * (double(k) / kSteps));  // in the box's frame
      brute = std::min(brute, (x - x.cwiseMax(lo).cwiseMin(hi)).norm());
    }
    const double got = box.DistanceTo(a, b);
    EXPECT_LE(got, brute + 1e-12) << trial;
    EXPECT_GE(got, brute - (b - a).norm() / kSteps) << trial;  // half a step either way at most
    ++compared;
    touching += brute == 0;
  }
  EXPECT_GT(touching, 20);           // segments through the box
  EXPECT_GT(compared - touching, 20);  // and beside it

  const SpatialCableRobot robot = SpatialBox();
  const Vector3d mid = 0.5 * (robot.attachments.col(2) + robot.anchors.col(2));  // on cable 3 at home
  const Vector3d across = (robot.anchors.col(2) - robot.attachments.col(2)).cross(Vector3d::UnitZ()).normalized();
  SpatialInterferenceModel model;
  std::vector<Vector3d> deck;  // a 20 mm cube 30 mm beside the cable's middle
  for (int k = 0; k < 8; ++k) deck.push_back(mid + 0.03 * across + Vector3d(k & 1 ? 0.01 : -0.01, k & 2 ? 0.01 : -0.01, k & 4 ? 0.01 : -0.01));
  model.obstacles = {{deck, 0.01, true}};
  InterferingParts parts;
  const SpatialInterference f = SpatialInterferenceChecker(robot, model).At(Vector3d::Zero(), Eigen::Matrix3d::Identity(), 0, &parts);
  const double gap = ConvexSolid(deck).DistanceTo(robot.attachments.col(2), robot.anchors.col(2));
  EXPECT_GT(gap, 0.03 - 0.01 * std::sqrt(3.0));
  EXPECT_LT(gap, 0.03);
  EXPECT_NEAR(f.clearance, gap - 0.01 - 0.002, 1e-15);  // the nearest pair: the cables are 96 mm apart
  EXPECT_EQ(parts.cables[2], f.clearance < 0);
}

// The spatial layout analysis: the frame's 12 edges, the 8 cables, the harness's 12 edges and
// a sphere on cable 3's line, cable 3 and the sphere flagged; poses of unequal counts and
// more than 16 refused.
TEST(SpatialInterference, TheLayoutDrawsTheRobotAndFlagsWhatTouches) {
  const SpatialCableRobot box = SpatialBox();
  const Vector3d mid = 0.5 * (box.attachments.col(2) + box.anchors.col(2));  // cable 3 at home
  const AnalysisSpec* spec = FindAnalysis("cable_robot.spatial_layout");
  Settings s = spec->Defaults();
  s["obstacles_file"] = {1, mid.x(), mid.y(), mid.z(), 0.01, 0};
  const auto problem = FindProblem("cable_robot.spatial")->MakeProblem({{"cables", 8}});
  const AnalysisOutput out = spec->Make(s, *problem)->Run(SpatialParameterVector(box));
  ASSERT_EQ(out.tables.size(), 1u);
  const AnalysisTable& t = out.tables[0];
  EXPECT_EQ(t.columns.size(), 11u);
  int count[5] = {0, 0, 0, 0, 0}, flagged_cables = 0;
  for (const auto& r : t.rows) {
    ++count[static_cast<int>(r[1])];
    if (r[1] == 2 && r[10] == 1) {
      ++flagged_cables;
      EXPECT_EQ(r[2], 3);
      EXPECT_NEAR(r[6], 600, 1e-9);  // its anchor, (600, 500, 800) mm
      EXPECT_NEAR(r[8], 800, 1e-9);
    }
    if (r[1] == 4) {
      EXPECT_EQ(r[10], 1);
    }
    if (r[1] == 1) {  // a frame edge runs along one axis
      EXPECT_EQ((r[3] != r[6]) + (r[4] != r[7]) + (r[5] != r[8]), 1);
    }
  }
  EXPECT_EQ(count[1], 12);
  EXPECT_EQ(count[2], 8);
  EXPECT_EQ(count[3], 12);
  EXPECT_EQ(count[4], 1);
  EXPECT_EQ(flagged_cables, 1);
  auto refusal = [&](const Settings& bad) {
    try {
      spec->Make(bad, *problem);
    } catch (const SettingError& e) {
      return e.setting();
    }
    return std::string("accepted");
  };
  Settings unequal = spec->Defaults();
  unequal["pose_z"] = {0.0, 0.01};
  EXPECT_EQ(refusal(unequal), "pose_z");
  Settings many = spec->Defaults();
  for (const char* k : {"pose_x", "pose_y", "pose_z", "pose_roll", "pose_pitch", "pose_yaw"}) many[k].assign(17, 0.0);
  EXPECT_EQ(refusal(many), "pose_x");
}

// The distance from the convex hull of `vertices` (columns) to an obstacle's core segment,
// as a QP solved by Ipopt (the independent method): min |r|^2 over r = V lambda - (a + t (b - a)),
// lambda >= 0 summing to 1, t in [0, 1].
double BodyDistance(const Eigen::Matrix3Xd& vertices, const SpatialObstacle& o) {
  const Eigen::Index m = vertices.cols(), n = 3 + m + 1;
  const Vector3d a = o.points.front(), d = o.points.back() - a;
  SmallQp qp;
  qp.h = Eigen::VectorXd::Zero(n);
  qp.h.head<3>().setConstant(2);
  qp.c = Eigen::VectorXd::Zero(n);
  qp.C = Eigen::MatrixXd::Zero(4, n);
  qp.C.block(0, 0, 3, 3).setIdentity();
  qp.C.block(0, 3, 3, m) = -vertices;
  qp.C.block(0, 3 + m, 3, 1) = d;
  qp.C.block(3, 3, 1, m).setOnes();
  qp.cl = qp.cu = Eigen::Vector4d(-a.x(), -a.y(), -a.z(), 1);
  qp.xl = Eigen::VectorXd::Zero(n), qp.xu = Eigen::VectorXd::Ones(n);
  qp.xl.head<3>().setConstant(-1e3), qp.xu.head<3>().setConstant(1e3);
  qp.x0 = Eigen::VectorXd::Constant(n, 1.0 / static_cast<double>(m));
  const SmallQpResult r = SolveSmallQp(qp);
  EXPECT_TRUE(r.solved) << r.message;
  return r.x.head<3>().norm();
}

// On random layouts and poses, with a sphere and a capsule: the least clearance is the least
// of every pair's (their segments' distance less one diameter), every cable's against each
// obstacle (less its radius and half a diameter) and the platform body's (the attachments'
// hull, by Ipopt: BodyDistance), put together here from the robot and the pose; `threshold`
// flags each kind.
TEST(SpatialInterference, TheLeastClearanceIsThatOfEveryPairAndObstacle) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  SpatialInterferenceModel model;
  // About as far from cables 1 and 6 as the nearest two cables are from each other.
  // And a rail under the harness, nearer its body than its bounding sphere's 0.22 m.
  model.obstacles = {{{Vector3d(-0.29, -0.42, 0.425)}, 0.05},
                     {{Vector3d(0.484, -0.206, -0.5), Vector3d(0.484, -0.206, -0.15)}, 0.03},
                     {{Vector3d(-0.3, 0, -0.19), Vector3d(0.3, 0, -0.19)}, 0.03}};
  int cable_pairs_nearest = 0, obstacles_nearest = 0, body_nearest = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const SpatialCableRobot box = SpatialBox();
    Eigen::Matrix3Xd a = box.anchors, b = box.attachments;
    for (int i = 0; i < 8; ++i) a.col(i) += 0.15 * Vector3d(u(rng), u(rng), u(rng)), b.col(i) += 0.03 * Vector3d(u(rng), u(rng), u(rng));
    const SpatialCableRobot robot = SpatialCableRobot::Make(a, b, 10, 500);
    const Vector3d position = 0.05 * Vector3d(u(rng), u(rng), u(rng));
    const Eigen::Matrix3d rotation = RollPitchYaw(0.2 * u(rng), 0.2 * u(rng), 0.2 * u(rng));
    const SpatialInterference f = SpatialInterferenceChecker(robot, model).At(position, rotation, 0.02);
    const Eigen::Matrix3Xd p = (rotation * b).colwise() + position;
    double cables = INFINITY, obstacles = INFINITY;
    for (int i = 0; i < 8; ++i) {
      for (int j = i + 1; j < 8; ++j) cables = std::min(cables, SegmentDistance(p.col(i), a.col(i), p.col(j), a.col(j)) - 0.004);
      for (const SpatialObstacle& o : model.obstacles) {
        obstacles = std::min(obstacles, SegmentDistance(p.col(i), a.col(i), o.points.front(), o.points.back()) - o.radius - 0.002);
      }
    }
    double body = INFINITY;
    for (const SpatialObstacle& o : model.obstacles) body = std::min(body, BodyDistance(p, o) - o.radius);
    body_nearest += body < std::min(cables, obstacles);
    obstacles = std::min(obstacles, body);
    EXPECT_NEAR(f.clearance, std::min(cables, obstacles), 1e-7) << trial;  // Ipopt's tolerance
    // A sphere round the harness itself, for the cables only: it changes nothing here.
    SpatialInterferenceModel worn = model;
    worn.obstacles.push_back({{position}, 0.01, true});
    EXPECT_EQ(SpatialInterferenceChecker(robot, worn).At(position, rotation, 0.02).clearance, f.clearance) << trial;
    EXPECT_EQ(f.cables, cables < 0.02) << trial;
    EXPECT_EQ(f.obstacle, obstacles < 0.02) << trial;
    cable_pairs_nearest += cables < obstacles, obstacles_nearest += obstacles <= cables;
  }
  EXPECT_GT(cable_pairs_nearest, 10);  // both kinds are exercised
  EXPECT_GT(obstacles_nearest, 10);
  EXPECT_GT(body_nearest, 10) << "the platform's body is the nearest to an obstacle";
}

std::vector<double> Eval(const std::string& evaluator, const Settings& s) {
  const auto problem = FindProblem("cable_robot.spatial")->MakeProblem({{"cables", 8}});
  const auto e = FindEvaluator(evaluator)->Make(s, *problem);
  std::vector<double> out(e->outputs().size());
  const EvalStatus status = e->Eval(SpatialParameterVector(SpatialBox()), out);
  EXPECT_TRUE(status.ok()) << status.message;
  return out;
}

// The box robot over the default pose box: nothing interferes, and the share both free and
// feasible is spatial_workspace's fraction (the same poses). A sphere of 40 mm at 0.3 m along
// cable 1 (upper rear left): touched at some poses, not at others; the shares are the same
// on 1 and 2 threads.
TEST(SpatialInterferenceEvaluator, TheSharesOnOneAndTwoThreadsAndAgainstTheWorkspace) {
  Settings s = FindEvaluator("spatial_interference")->Defaults();
  s["samples"] = {2000};
  const std::vector<double> clear = Eval("spatial_interference", s);
  EXPECT_EQ(clear[0], 0.0);
  EXPECT_NEAR(clear[5], 0.1 - 0.004, 0.03);  // the pair of a corner, the harness turned a little
  Settings w = FindEvaluator("spatial_workspace")->Defaults();
  w["samples"] = {2000};
  const std::vector<double> fraction = Eval("spatial_workspace", w);
  EXPECT_EQ(clear[8], fraction[0]);
  EXPECT_GT(fraction[0], 0.5);

  const SpatialCableRobot box = SpatialBox();
  const Vector3d along = box.attachments.col(0) + 0.3 * (box.anchors.col(0) - box.attachments.col(0)).normalized();
  const Vector3d beside = along + Vector3d(0.0, 0.0, 0.041);  // 41 mm above the cable at home
  s["obstacles_file"] = {1, beside.x(), beside.y(), beside.z(), 0.04, 0};
  const std::vector<double> one = [&] {
    tbb::global_control t(tbb::global_control::max_allowed_parallelism, 1);
    return Eval("spatial_interference", s);
  }();
  const std::vector<double> two = [&] {
    tbb::global_control t(tbb::global_control::max_allowed_parallelism, 2);
    return Eval("spatial_interference", s);
  }();
  EXPECT_EQ(one, two);
  EXPECT_GT(one[4], 0.05);  // obstacle
  EXPECT_LT(one[4], 0.95);
  EXPECT_EQ(one[0], one[4]);
  EXPECT_LT(one[5], 0.0);
  EXPECT_LT(one[8], fraction[0]);
}

TEST(SpatialInterferenceEvaluator, BadSettingsAreRefusedNamingTheSetting) {
  const auto problem = FindProblem("cable_robot.spatial")->MakeProblem({{"cables", 8}});
  auto refused = [&](const std::vector<double>& rows) {
    Settings s = FindEvaluator("spatial_interference")->Defaults();
    s["obstacles_file"] = rows;
    try {
      FindEvaluator("spatial_interference")->Make(s, *problem);
    } catch (const SettingError& e) {
      return e.setting() + ": " + e.what();
    }
    return std::string("accepted");
  };
  EXPECT_EQ(refused({1, 0, 0, 0, 0.1, 0, 1, 1, 0, 0, 0.1, 0, 1, 0, 1, 0, 0.1, 0}),
            "obstacles_file: obstacle 1 has 3 points: one (a sphere), two (a capsule) or four and more (a convex solid)");
  EXPECT_EQ(refused({1, 0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 0, 1, 1, 1, 0, 0, 0}),
            "obstacles_file: obstacle 1's points lie in one plane: a solid has volume");
  EXPECT_EQ(refused({1, 0, 0, 0, 0, 0, 1, 1, 0, 0, 0, 0, 1, 0, 1, 0, 0, 0, 1, 0, 0, 1, 0, 0}), "accepted");
  EXPECT_EQ(refused({1, 0, 0, 0, 0.0, 0}), "obstacles_file: obstacle 1: radius must be > 0, got 0.000000 mm");
  EXPECT_EQ(refused({1, 0, 0, 0, 0.1, 0, 2, 0, 0, 0, 0.1, 0, 1, 1, 1, 1, 0.1, 0}),
            "obstacles_file: obstacle 1: its rows must be consecutive (row 3)");
  EXPECT_EQ(refused({1, 0, 0, 0, 0.1, 0, 1, 0, 0, 1, 0.1, 1}),
            "obstacles_file: obstacle 1: every row of an obstacle gives the same radius and cables_only (row 2)");
  EXPECT_EQ(refused({1, 0, 0, 0, 0.1, 1}), "accepted");
}

}  // namespace
}  // namespace rehabopt::cable_robot
