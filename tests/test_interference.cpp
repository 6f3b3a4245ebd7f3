// Interference of planar cable robots (problems/cable_robot/interference.hpp) and the
// `cable_interference` evaluator: the planar segment distance against the spatial one, hand-built
// crossing, touching and through-the-platform cases worked on paper, layers, obstacles of
// each shape, bad models refused, and the evaluator's shares against the checker on the same
// poses, on 1 and 2 threads.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <map>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include "evaluators/analysis.hpp"
#include "evaluators/monte_carlo.hpp"
#include "evaluators/registry.hpp"
#include "problems/cable_robot/interference.hpp"
#include "problems/cable_robot/planar_cable_robot.hpp"
#include "problems/common/capsule.hpp"
#include "problems/registry.hpp"
#include "planar_parameters.hpp"

namespace rehabopt::cable_robot {
namespace {
using Eigen::Vector2d;
using Eigen::Vector3d;

// The paper's rectangle: anchors (+-1, +-1) m, attachments (+-0.1, +-0.25) m, cables 1-4
// rear left, rear right, front right, front left.
CableRobotModel Paper() { return CableRobotModel::Rectangle(1, 1, 0.1, 0.25, 10, 500); }

Interference At(const CableRobotModel& m, const InterferenceModel& im, const Vector3d& pose, double threshold = 0) {
  CableRobotData d(m);
  EXPECT_TRUE(InverseKinematics(m, d, pose));
  return InterferenceChecker(m, im).At(d, pose, threshold);
}

// The planar distance is the spatial one (tested against brute force in test_body_clearance)
// in the plane z = 0, bit for bit, on random, parallel and point-like segments; crossing
// segments are 0 apart.
TEST(Interference, PlanarSegmentDistanceIsTheSpatialOneInThePlane) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 200; ++trial) {
    const Vector2d p0(u(rng), u(rng)), q0(u(rng), u(rng));
    Vector2d p1(u(rng), u(rng)), q1(u(rng), u(rng));
    if (trial % 10 == 0) q1 = q0 + 0.7 * (p1 - p0);  // parallel
    if (trial % 10 == 1) p1 = p0;                     // a point
    EXPECT_EQ(PlanarSegmentDistance(p0, p1, q0, q1),
              SegmentDistance({p0.x(), p0.y(), 0}, {p1.x(), p1.y(), 0}, {q0.x(), q0.y(), 0}, {q1.x(), q1.y(), 0}))
        << trial;
  }
  EXPECT_NEAR(PlanarSegmentDistance({-1, 0}, {1, 0}, {0, -1}, {0, 1}), 0.0, 1e-15);
}

// At home the paper's cables fan out from the platform: the nearest pair are the two rear
// ones at their attachments, 0.2 m apart, less one diameter. Crossed (cables 1 and 2 to each
// other's anchors) they meet: minus one diameter. On two layers they pass.
TEST(Interference, CablesOfOneLayerCrossAndOfTwoPass) {
  const CableRobotModel paper = Paper();
  InterferenceModel im;
  im.cable_diameter = 0.004;
  const Interference home = At(paper, im, Vector3d::Zero());
  EXPECT_NEAR(home.clearance, 0.2 - 0.004, 1e-15);
  EXPECT_EQ(home.kind, Interference::kCables);
  EXPECT_EQ(home.first, 0);
  EXPECT_EQ(home.second, 1);
  EXPECT_FALSE(home.cables || home.cable_platform || home.obstacle);
  EXPECT_TRUE(At(paper, im, Vector3d::Zero(), 0.25).cables);  // a wider threshold

  Eigen::Matrix2Xd anchors = paper.anchors;
  anchors.col(0).swap(anchors.col(1));
  const CableRobotModel crossed = CableRobotModel::Make(anchors, paper.attachments, 10, 500);
  const Interference x = At(crossed, im, Vector3d::Zero());
  EXPECT_NEAR(x.clearance, -0.004, 1e-15);
  EXPECT_TRUE(x.cables);
  EXPECT_EQ(x.first, 0);
  EXPECT_EQ(x.second, 1);
  im.layers = {0, 1, 0, 0};
  const Interference layered = At(crossed, im, Vector3d::Zero());
  EXPECT_FALSE(layered.cables);
  EXPECT_GT(layered.clearance, 0.1);
}

// A cable from the attachment (0.1, -0.25) to the anchor (-1, 1) enters the platform
// [-0.1, 0.1] x [-0.25, 0.25] and leaves it through x = -0.1 at t = 0.2 / 1.1 of its length
// (1.1, 1.25): 0.3027... m inside. A fifth cable from the platform's centre leaves it after
// 0.25 m. The paper's corner cables leave their corners outwards, at home and turned.
TEST(Interference, ACableThroughThePlatformIsMeasuredByItsLengthInside) {
  const CableRobotModel paper = Paper();
  Eigen::Matrix2Xd anchors = paper.anchors;
  anchors.col(1) << -1, 1;
  anchors.col(3) << -1, 0.5;  // cable 4 leaves its corner (-0.1, 0.25) outwards
  const CableRobotModel through = CableRobotModel::Make(anchors, paper.attachments, 10, 500);
  InterferenceModel im;
  im.layers = {0, 1, 2, 3};  // cable 2 crosses cable 1: only the platform is asked about here
  const Interference i = At(through, im, Vector3d::Zero());
  const double inside = 0.2 / 1.1 * std::hypot(1.1, 1.25);
  EXPECT_TRUE(i.cable_platform);
  EXPECT_NEAR(i.penetration, inside, 1e-14);
  EXPECT_EQ(i.penetrating, 1);
  EXPECT_EQ(i.kind, Interference::kNone);  // no pair on one layer, no obstacle

  Eigen::Matrix2Xd a5(2, 5), p5(2, 5);
  a5 << paper.anchors, Eigen::Vector2d(0, -1);
  p5 << paper.attachments, Eigen::Vector2d(0, 0);
  const CableRobotModel centre = CableRobotModel::Make(a5, p5, 10, 500);
  im.layers = {0, 1, 2, 3, 4};
  const Interference c = At(centre, im, Vector3d::Zero());
  EXPECT_TRUE(c.cable_platform);
  EXPECT_NEAR(c.penetration, 0.25, 1e-15);
  EXPECT_EQ(c.penetrating, 4);
  // Moved to 1 mm inside the rear edge, the fifth cable runs 1 mm through it: the length
  // inside shrinks with the distance, to 0 on the edge.
  for (const double y : {-0.249, -0.25}) {
    p5.col(4) << 0, y;
    const Interference edge = At(CableRobotModel::Make(a5, p5, 10, 500), im, Vector3d::Zero());
    EXPECT_NEAR(edge.penetration, y + 0.25, 1e-15);
    EXPECT_EQ(edge.cable_platform, y > -0.25);
  }
  im.layers.clear();
  EXPECT_FALSE(At(paper, im, {0.02, -0.01, 0.3}).cable_platform);
}

// Obstacles: a disc 0.015 / 1.1715 = 12.80 mm from cable 2's line (P (0.1, -0.25), A (1, -1)),
// of radius 10 mm, clears the 4 mm cable by 0.80 mm; a square that cable 3 crosses touches
// it; a disc inside the platform touches the platform (its radius deep); a capsule beside
// the platform clears it. The distance to a polygon is 0 for a segment inside it that
// crosses no edge.
TEST(Interference, ObstaclesOfEachShapeAreMeasured) {
  const CableRobotModel paper = Paper();
  InterferenceModel im;
  im.obstacles = {{{{0.5, -0.6}}, 0.01}};
  const double gap = 0.015 / std::hypot(0.9, 0.75) - 0.01 - 0.002;
  const Interference disc = At(paper, im, Vector3d::Zero());
  EXPECT_NEAR(disc.clearance, gap, 1e-15);
  EXPECT_EQ(disc.kind, Interference::kCableObstacle);
  EXPECT_EQ(disc.first, 1);
  EXPECT_EQ(disc.second, 0);
  EXPECT_FALSE(disc.obstacle);
  EXPECT_TRUE(At(paper, im, Vector3d::Zero(), 0.001).obstacle);

  // Cable 3 runs from (0.1, 0.25) to (1, 1), through this square.
  im.obstacles = {{{{0.3, 0.3}, {0.9, 0.3}, {0.9, 0.95}, {0.3, 0.95}}, 0.0}};
  EXPECT_TRUE(At(paper, im, Vector3d::Zero()).obstacle);
  const std::vector<Vector2d> square{{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  EXPECT_EQ(DistanceToObstacle({0.2, 0.2}, {0.8, 0.7}, square), 0.0);
  EXPECT_NEAR(DistanceToObstacle({1.5, 0}, {1.5, 1}, square), 0.5, 1e-15);
  EXPECT_NEAR(DistanceToObstacle({-1, 0.5}, {2, 0.5}, square), 0.0, 1e-15);
  im.obstacles = {{{{0.0, 0.0}}, 0.01}};
  const Interference inner = At(paper, im, Vector3d::Zero());
  EXPECT_TRUE(inner.obstacle);
  EXPECT_EQ(inner.kind, Interference::kPlatformObstacle);
  EXPECT_NEAR(inner.clearance, -0.01, 1e-15);
  // A capsule 50 mm beside the platform's right edge x = 0.1 at y in [-0.1, 0.1], radius 20 mm:
  // the platform clears it by 30 mm, and it is the nearest.
  im.obstacles = {{{{0.15, -0.1}, {0.15, 0.1}}, 0.02}};
  const Interference capsule = At(paper, im, Vector3d::Zero());
  EXPECT_NEAR(capsule.clearance, 0.03, 1e-15);
  EXPECT_EQ(capsule.kind, Interference::kPlatformObstacle);
}

TEST(Interference, BadModelsAreRefusedNamingWhatIsWrong) {
  auto refusal = [](const InterferenceModel& im) {
    try {
      im.Check(4);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  InterferenceModel im;
  im.cable_diameter = 0;
  EXPECT_NE(refusal(im).find("cable_diameter must be > 0"), std::string::npos);
  im.cable_diameter = 0.004, im.layers = {0, 1};
  EXPECT_NE(refusal(im).find("2 layers for 4 cables"), std::string::npos);
  im.layers.clear();
  im.obstacles = {{{{0, 0}}, 0.0}};
  EXPECT_NE(refusal(im).find("obstacle 1 is a disc of radius 0"), std::string::npos);
  im.obstacles = {{{{0, 0}, {1, 0}, {2, 0}}, 0.0}};
  EXPECT_NE(refusal(im).find("no area"), std::string::npos);
  im.obstacles = {{{{0, 0}, {2, 2}, {2, 0}, {0, 1}}, 0.0}};  // a bow tie (area -1)
  EXPECT_NE(refusal(im).find("not a simple polygon: its edges 1 and 3 meet"), std::string::npos);
  im.obstacles = {{{{0, 0}, {1, 1}, {1, 0}, {0, 1}}, 0.0}};  // a symmetric one, of no area: said as a bow tie
  EXPECT_NE(refusal(im).find("not a simple polygon: its edges 1 and 3 meet"), std::string::npos);
  im.obstacles = {{{{0, 0}, {1, 0}, {1, 0}, {0, 1}}, 0.0}};
  EXPECT_NE(refusal(im).find("repeats the vertex (1000, 0) mm"), std::string::npos);
  im.obstacles = {{{{0, NAN}}, 0.1}};
  EXPECT_NE(refusal(im).find("not finite"), std::string::npos);
  im.obstacles = {{{{0, 0}, {1, 0}, {0, 1}}, 0.0}};
  EXPECT_EQ(refusal(im), "accepted");
}

// A random 6-cable layout: the attachments on a circle of 0.15 m (each on the platform's
// outline), each anchor 1 to 1.5 m out in roughly its attachment's direction, turned up to
// 0.6 rad, enough that some cables cross; none when the layout is not a robot.
std::optional<CableRobotModel> RandomRing(std::mt19937& rng) {
  std::uniform_real_distribution<double> turn(-0.6, 0.6), reach(1.0, 1.5);
  Eigen::Matrix2Xd a(2, 6), p(2, 6);
  for (int i = 0; i < 6; ++i) {
    const double phi = 2 * 3.141592653589793 * i / 6, psi = phi + turn(rng), r = reach(rng);
    p.col(i) << 0.15 * std::cos(phi), 0.15 * std::sin(phi);
    a.col(i) << r * std::cos(psi), r * std::sin(psi);
  }
  try {
    return CableRobotModel::Make(a, p, 10, 500);
  } catch (const std::invalid_argument&) {
    return std::nullopt;
  }
}

// The least clearance between cables against brute force on random 6-cable layouts and
// poses: each pair's distance from 200 points along each cable, less one diameter. The
// attachments lie on a circle (each on the platform's outline) and each anchor in roughly
// its attachment's direction, turned enough that some cables cross.
TEST(Interference, TheLeastClearanceAgreesWithBruteForce) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> small(-0.05, 0.05);
  InterferenceModel im;
  int compared = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const std::optional<CableRobotModel> ring = RandomRing(rng);
    if (!ring) continue;
    const CableRobotModel& m = *ring;
    const Eigen::Matrix2Xd& a = m.anchors;
    const Vector3d pose(small(rng), small(rng), small(rng));
    CableRobotData d(m);
    if (!InverseKinematics(m, d, pose)) continue;
    im.layers.assign(6, 0);
    const Interference got = InterferenceChecker(m, im).At(d, pose);
    double brute = INFINITY;
    constexpr int kSteps = 200;
    for (int i = 0; i < 6; ++i) {
      for (int j = i + 1; j < 6; ++j) {
        for (int s = 0; s <= kSteps; ++s) {
          for (int t = 0; t <= kSteps; ++t) {
            const Vector2d x = d.p.col(i) + (a.col(i) - d.p.col(i)) * (double(s) / kSteps);
            const Vector2d y = d.p.col(j) + (a.col(j) - d.p.col(j)) * (double(t) / kSteps);
            brute = std::min(brute, (x - y).norm() - im.cable_diameter);
          }
        }
      }
    }
    ++compared;
    EXPECT_LE(got.clearance, brute + 1e-12) << trial;
    EXPECT_GE(got.clearance, brute - 3.0 / kSteps) << trial;  // half a step of two cables up to 3 m
  }
  EXPECT_GT(compared, 10);
}

// The checker skips the exact distance of pairs whose bounding boxes are too far apart to
// matter; against every pair measured, in the checker's order with its tie rule, it must give
// the same least clearance to the bit, the same pair and the same flags. Random 6-cable
// layouts with discs, capsules and squares among the cables, kept at least 0.12 m from the
// platform (obstacles from 0.4 m out, the platform within 0.23 m of the centre), so that the
// cables decide whenever the least clearance is below that.
TEST(Interference, SkippingFarPairsChangesNoBit) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> small(-0.05, 0.05), out(0.4, 1.1), angle(-3.14159, 3.14159), size(0.005, 0.05),
      unit(0, 1);
  int compared = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const std::optional<CableRobotModel> ring = RandomRing(rng);
    if (!ring) continue;
    const CableRobotModel& m = *ring;
    const Eigen::Matrix2Xd& a = m.anchors;
    InterferenceModel im;
    im.layers = {0, 0, 1, 0, 1, 1};
    for (int k = 0; k < 4; ++k) {
      const double r = out(rng), phi = angle(rng);
      const Vector2d c(r * std::cos(phi), r * std::sin(phi)), e(0.1 * unit(rng), 0.1 * unit(rng));
      if (k % 3 == 0) im.obstacles.push_back({{c}, size(rng)});
      if (k % 3 == 1) im.obstacles.push_back({{c, c + e}, size(rng)});
      if (k % 3 == 2) im.obstacles.push_back({{c, c + Vector2d(0.1, 0), c + Vector2d(0.1, 0.1), c + Vector2d(0, 0.1)}, 0.0});
    }
    const Vector3d pose(small(rng), small(rng), small(rng));
    CableRobotData d(m);
    if (!InverseKinematics(m, d, pose)) continue;
    for (const double threshold : {0.0, 0.03}) {
      Interference want;
      auto consider = [&](double clearance, Interference::Kind kind, int first, int second) {
        if (clearance < want.clearance) want.clearance = clearance, want.kind = kind, want.first = first, want.second = second;
        (kind == Interference::kCables ? want.cables : want.obstacle) |= clearance < threshold;
      };
      for (int i = 0; i < 6; ++i) {
        for (int j = i + 1; j < 6; ++j) {
          if (im.layers[i] != im.layers[j]) continue;
          consider(PlanarSegmentDistance(d.p.col(i), a.col(i), d.p.col(j), a.col(j)) - im.cable_diameter,
                   Interference::kCables, i, j);
        }
      }
      for (std::size_t k = 0; k < im.obstacles.size(); ++k) {
        for (int i = 0; i < 6; ++i) {
          consider(DistanceToObstacle(d.p.col(i), a.col(i), im.obstacles[k].points) - im.obstacles[k].radius -
                       0.5 * im.cable_diameter,
                   Interference::kCableObstacle, i, static_cast<int>(k));
        }
      }
      const Interference got = InterferenceChecker(m, im).At(d, pose, threshold);
      EXPECT_EQ(got.cables, want.cables) << trial;
      if (!(want.clearance < 0.12)) continue;
      ++compared;
      EXPECT_EQ(got.clearance, want.clearance) << trial;
      EXPECT_EQ(got.kind, want.kind) << trial;
      EXPECT_EQ(got.first, want.first) << trial;
      EXPECT_EQ(got.second, want.second) << trial;
      EXPECT_EQ(got.obstacle, want.obstacle) << trial;
    }
  }
  EXPECT_GT(compared, 200);
}

Settings Defaults() { return FindEvaluator("cable_interference")->Defaults(); }

std::vector<double> Eval(const Settings& s, const ProblemSpec& problem, const std::vector<double>& p) {
  const auto e = FindEvaluator("cable_interference")->Make(s, problem);
  std::vector<double> out(e->outputs().size());
  const EvalStatus status = e->Eval(p, out);
  EXPECT_TRUE(status.ok()) << status.message;
  return out;
}

std::size_t Output(const std::string& name) {
  const auto e = FindEvaluator("cable_interference")->Make(Defaults());
  for (std::size_t i = 0; i < e->outputs().size(); ++i) {
    if (e->outputs()[i].name == name) return i;
  }
  throw std::invalid_argument(name);
}

// The evaluator over the paper's rectangle: a region of one pose gives shares of 0 or 1 and
// that pose's clearance; a disc obstacle that cable 2 passes in part of a region is counted
// against the checker on the same poses (drawn as cable_workspace_coverage draws them: its
// fraction is free_and_feasible where nothing interferes); 1 and 2 threads agree.
TEST(CableInterference, TheSharesAreThoseOfTheCheckerOnTheSamePoses) {
  const auto problem = SmallestProblem("cable_robot.planar_rectangle");
  const std::vector<double> p{1, 1, 0.1, 0.25, 10, 500};
  Settings s = Defaults();
  s["region_x"] = {0, 0}, s["region_y"] = {0, 0}, s["region_theta"] = {0, 0};
  const std::vector<double> home = Eval(s, *problem, p);
  EXPECT_EQ(home[Output("interfering")], 0.0);
  EXPECT_NEAR(home[Output("min_clearance")], 0.2 - 0.004, 1e-15);
  EXPECT_NEAR(home[Output("smooth")], 1 / (1 + std::exp(-(0.2 - 0.004) / 0.005)), 1e-15);

  s["region_x"] = {-0.1, 0.1}, s["region_y"] = {-0.1, 0.1}, s["region_theta"] = {-0.2, 0.2};
  s["samples"] = {3000};
  const std::vector<double> clear = Eval(s, *problem, p);
  EXPECT_EQ(clear[Output("interfering")], 0.0);
  Settings coverage = FindEvaluator("cable_workspace_coverage")->Defaults();
  for (const char* k : {"region_x", "region_y", "region_theta", "samples", "seed", "load", "load_moment"}) coverage[k] = s[k];
  const auto c = FindEvaluator("cable_workspace_coverage")->Make(coverage, *problem);
  std::vector<double> fraction(c->outputs().size());
  ASSERT_TRUE(c->Eval(p, fraction).ok());
  EXPECT_EQ(clear[Output("free_and_feasible")], fraction[0]);
  EXPECT_GT(fraction[0], 0.2);

  // A disc at (0.5, -0.6) of radius 20 mm: cable 2 passes it at some poses, not at others.
  s["obstacles_file"] = {1, 0.5, -0.6, 0.02};
  const std::vector<double> one = [&] {
    tbb::global_control t(tbb::global_control::max_allowed_parallelism, 1);
    return Eval(s, *problem, p);
  }();
  const std::vector<double> two = [&] {
    tbb::global_control t(tbb::global_control::max_allowed_parallelism, 2);
    return Eval(s, *problem, p);
  }();
  EXPECT_EQ(one, two);
  EXPECT_GT(one[Output("obstacle")], 0.05);
  EXPECT_LT(one[Output("obstacle")], 0.95);
  EXPECT_EQ(one[Output("interfering")], one[Output("obstacle")]);
  EXPECT_LT(one[Output("min_clearance")], 0.0);
  EXPECT_NEAR(one[Output("standard_error")], std::sqrt(one[0] * (1 - one[0]) / 3000), 1e-15);
  EXPECT_LT(one[Output("free_and_feasible")], fraction[0]);
  // The recount: the checker on the poses the evaluator draws, drawn here with the engine's
  // stream (CounterRng at sample 0: every pose takes x, y, theta in turn).
  const CableRobotModel m = Paper();
  InterferenceModel im;
  im.obstacles = {{{{0.5, -0.6}}, 0.02}};
  const InterferenceChecker checker(m, im);
  CableRobotData d(m);
  CounterRng rng = StreamAt(1, 0, 3);
  int touching = 0;
  for (int i = 0; i < 3000; ++i) {
    if (i % kMonteCarloChunk == 0) rng = StreamAt(1, i, 3);
    const double x = rng.Uniform(-0.1, 0.1), y = rng.Uniform(-0.1, 0.1), t = rng.Uniform(-0.2, 0.2);
    ASSERT_TRUE(PlacePlatform(m, d, {x, y, t}));
    touching += checker.At(d, {x, y, t}).obstacle;
  }
  EXPECT_EQ(one[Output("obstacle")], touching / 3000.0);
}

// Bad settings are refused by name: layers that are not whole or not one per cable, an
// obstacle whose rows are apart or whose radius changes, a bow-tie polygon.
TEST(CableInterference, BadSettingsAreRefusedNamingTheSetting) {
  const auto problem = SmallestProblem("cable_robot.planar_rectangle");
  auto refused = [&](const std::string& key, const std::vector<double>& value) {
    Settings s = Defaults();
    s[key] = value;
    try {
      FindEvaluator("cable_interference")->Make(s, *problem);
    } catch (const SettingError& e) {
      return e.setting() + ": " + e.what();
    }
    return std::string("accepted");
  };
  EXPECT_NE(refused("cable_layers", {0.5}).find("cable_layers: cable_layers must be whole"), std::string::npos);
  EXPECT_NE(refused("cable_layers", {0, 1}).find("cable_layers: cable_layers gives 2 layers for 4 cables"), std::string::npos);
  EXPECT_NE(refused("obstacles_file", {1, 0, 0, 0.1, 2, 1, 1, 0.1, 1, 2, 2, 0.1}).find("must be consecutive (row 3)"),
            std::string::npos);
  EXPECT_NE(refused("obstacles_file", {1, 0, 0, 0.1, 1, 1, 1, 0.2}).find("the same radius (row 2)"), std::string::npos);
  EXPECT_NE(refused("obstacles_file", {1, 0, 0, 0, 1, 2, 2, 0, 1, 2, 0, 0, 1, 0, 1, 0}).find("obstacles_file: obstacle 1 is not a simple"),
            std::string::npos);
  EXPECT_EQ(refused("obstacles_file", {1, 0, 0, 0, 1, 1, 0, 0, 1, 0, 1, 0}), "accepted");
}

}  // namespace
}  // namespace rehabopt::cable_robot

// The analyses' interference: the workspace analysis's interference-free samples are those
// of an independent check (two cables of one layer cross by the orientation test, a cable
// runs through the platform by points along it inside the attachments' box), and the layout
// flags what crosses.
namespace rehabopt::cable_robot {
namespace {
using Eigen::Vector2d;


// The paper's rectangle with cables 1 and 2 to each other's anchors (they cross near home).
CableRobotModel Crossed() {
  const CableRobotModel paper = Paper();
  Eigen::Matrix2Xd anchors = paper.anchors;
  anchors.col(0).swap(anchors.col(1));
  return CableRobotModel::Make(anchors, paper.attachments, 10, 500);
}

AnalysisOutput RunAnalysis(const std::string& kind, const std::vector<double>& p, const Settings& overrides) {
  const auto problem = FindProblem("cable_robot.planar")->MakeProblem({{"cables", 4}});
  Settings s = FindAnalysis(kind)->Defaults();
  for (const auto& [k, v] : overrides) s[k] = v;
  return FindAnalysis(kind)->Make(s, *problem)->Run(p);
}

// Segments a-b and c-d cross (each one's ends strictly on either side of the other's line).
bool Cross(const Vector2d& a, const Vector2d& b, const Vector2d& c, const Vector2d& d) {
  auto side = [](const Vector2d& p, const Vector2d& q, const Vector2d& r) {
    const double z = (q - p).x() * (r - p).y() - (q - p).y() * (r - p).x();
    return (z > 0) - (z < 0);
  };
  return side(a, b, c) * side(a, b, d) < 0 && side(c, d, a) * side(c, d, b) < 0;
}

// Free by the independent check at (x, y, theta): inside the frame, no two cables crossing,
// none with one of 1000 points along it inside the platform's box (|u| < 0.1, |v| < 0.25 m).
bool IndependentlyFree(const CableRobotModel& m, double x, double y, double theta) {
  CableRobotData d(m);
  if (!PlacePlatform(m, d, {x, y, theta})) return false;
  for (int i = 0; i < 4; ++i) {
    for (int j = i + 1; j < 4; ++j) {
      if (Cross(d.p.col(i), m.anchors.col(i), d.p.col(j), m.anchors.col(j))) return false;
    }
    for (int k = 1; k < 1000; ++k) {
      const Vector2d q = d.p.col(i) + (m.anchors.col(i) - d.p.col(i)) * (k / 1000.0) - Vector2d(x, y);
      const double u = std::cos(theta) * q.x() + std::sin(theta) * q.y(), v = -std::sin(theta) * q.x() + std::cos(theta) * q.y();
      if (std::abs(u) < 0.1 - 1e-9 && std::abs(v) < 0.25 - 1e-9) return false;
    }
  }
  return true;
}

// Every sample of the slice and the turned total workspace: `free` as the independent check
// says (a thin cable, 0.1 mm: the two differ only within 0.1 mm of touching, which no sample
// of these comes near), `free_feasible` both; the areas count them. Without paper_outputs
// the general layout reports no paper's test; with it, it does.
TEST(InterferenceAnalyses, TheWorkspacesFreeOfInterferenceAreThoseOfAnIndependentCheck) {
  const CableRobotModel m = Crossed();
  const std::vector<double> p = rehabopt_test::GeneralParameters(m);
  const Settings s{{"samples", {3000}}, {"slices", {0.0}}, {"region_theta", {-0.1, 0.1}}, {"theta_steps", {3}},
                   {"cable_diameter", {1e-4}}};
  const AnalysisOutput out = RunAnalysis("cable_robot.workspace", p, s);
  const std::map<std::string, double> v(out.values.begin(), out.values.end());
  const double box = 4.0;  // the frame's 2 m x 2 m
  int tables = 0;
  for (const AnalysisTable& t : out.tables) {
    const std::vector<double> thetas = t.name == "slice_0deg" ? std::vector<double>{0.0}
                                       : t.name == "total_m5p72958_5p72958deg" ? std::vector<double>{-0.1, 0.0, 0.1}
                                                                               : std::vector<double>{};
    if (thetas.empty()) continue;
    ++tables;
    ASSERT_EQ(t.columns, (std::vector<std::string>{"x_mm", "y_mm", "closure", "feasible", "free", "free_feasible"}));
    int free = 0, free_feasible = 0, blocked = 0;
    for (const auto& r : t.rows) {
      bool expected = true;
      for (const double theta : thetas) expected = expected && IndependentlyFree(m, r[0] * 1e-3, r[1] * 1e-3, theta);
      EXPECT_EQ(r[4] == 1, expected) << t.name << " at (" << r[0] << ", " << r[1] << ") mm";
      EXPECT_EQ(r[5], r[3] * r[4]);
      free += r[4] == 1, free_feasible += r[5] == 1, blocked += r[3] == 1 && r[4] == 0;
    }
    EXPECT_GT(blocked, 100) << "closed and feasible, but crossed: " << t.name;
    EXPECT_DOUBLE_EQ(v.at(t.name + "_free_area_m2"), box * free / 3000);
    EXPECT_DOUBLE_EQ(v.at(t.name + "_free_feasible_area_m2"), box * free_feasible / 3000);
  }
  EXPECT_EQ(tables, 2);
  for (const auto& [k, value] : v) EXPECT_EQ(k.find("paper"), std::string::npos) << k;
  Settings with_paper = s;
  with_paper["paper_outputs"] = {1};
  const AnalysisOutput paper = RunAnalysis("cable_robot.workspace", p, with_paper);
  const std::map<std::string, double> vp(paper.values.begin(), paper.values.end());
  EXPECT_TRUE(vp.count("slice_0deg_paper_area_m2") && vp.count("slice_0deg_disagreement_area_m2"));
  EXPECT_EQ(vp.at("slice_0deg_free_area_m2"), v.at("slice_0deg_free_area_m2"));
}

// The layout at home: cables 1 and 2 cross (0 apart: clearance minus one diameter) and are
// flagged, 3 and 4 not; the platform's edges are its attachments' box, turned with the pose.
// Poses of unequal counts, or more than 16, are refused by name.
TEST(InterferenceAnalyses, TheLayoutDrawsThePoseAndFlagsWhatCrosses) {
  const std::vector<double> p = rehabopt_test::GeneralParameters(Crossed());
  const AnalysisOutput out =
      RunAnalysis("cable_robot.layout", p, {{"pose_x", {0.0, 0.0}}, {"pose_y", {0.0, 0.0}}, {"pose_theta", {0.0, M_PI / 2}}});
  const std::map<std::string, double> v(out.values.begin(), out.values.end());
  EXPECT_EQ(v.at("pose_1_interfering_cables"), 2);
  EXPECT_NEAR(v.at("pose_1_min_clearance_mm"), -4.0, 1e-9);
  EXPECT_EQ(v.at("pose_1_max_penetration_mm"), 0.0);
  ASSERT_EQ(out.tables.size(), 1u);
  const AnalysisTable& t = out.tables[0];
  int cables = 0, platform = 0;
  for (const auto& r : t.rows) {
    if (r[0] == 1 && r[1] == 2) {
      ++cables;
      EXPECT_EQ(r[8], r[2] <= 2 ? 1 : 0) << "cable " << r[2];
      EXPECT_EQ(r[7], 2.0);  // half the 4 mm diameter
    }
    if (r[1] == 3) {
      ++platform;
      // Every corner of the body at (+-100, +-250) mm, or turned a quarter: (-+250, +-100).
      const double a = std::abs(r[3]), b = std::abs(r[4]);
      if (r[0] == 1) {
        EXPECT_TRUE(std::abs(a - 100) < 1e-9 && std::abs(b - 250) < 1e-9) << a << " " << b;
      } else if (r[0] == 2) {
        EXPECT_TRUE(std::abs(a - 250) < 1e-9 && std::abs(b - 100) < 1e-9) << a << " " << b;
      }
    }
  }
  EXPECT_EQ(cables, 4);
  EXPECT_EQ(platform, 8);
  auto refused = [&](const Settings& s) {
    try {
      RunAnalysis("cable_robot.layout", p, s);
    } catch (const SettingError& e) {
      return e.setting() + ": " + e.what();
    }
    return std::string("accepted");
  };
  EXPECT_NE(refused({{"pose_x", {0.0, 0.1}}}).find("pose_y: pose_x, pose_y and pose_theta give one value per pose"),
            std::string::npos);
  const std::vector<double> many(17, 0.0);
  EXPECT_EQ(refused({{"pose_x", many}, {"pose_y", many}, {"pose_theta", many}}), "pose_x: at most 16 poses");
}

}  // namespace
}  // namespace rehabopt::cable_robot
