// Capsule distances (problems/common/capsule.hpp) against hand-worked cases and brute force,
// and the wearer's clearance model (problems/exoskeleton/body_clearance.hpp) against the
// chain's forward kinematics and cases a designer can see.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "problems/common/capsule.hpp"
#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/arm_follower.hpp"
#include "problems/exoskeleton/arm_targets.hpp"
#include "problems/exoskeleton/body_clearance.hpp"

namespace rehabopt {
namespace {
using Eigen::Vector3d;

TEST(Capsule, SegmentDistanceOfHandWorkedCases) {
  // Crossing: 0. Parallel, 0.3 apart and overlapping along their length: 0.3. Skew and square,
  // 0.5 apart at their middles: 0.5. Collinear with a gap of 1: 1. A point over a segment's end
  // region: the distance to the end. Two points.
  EXPECT_NEAR(SegmentDistance({-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}), 0.0, 1e-15);
  EXPECT_NEAR(SegmentDistance({0, 0, 0}, {2, 0, 0}, {1, 0.3, 0}, {3, 0.3, 0}), 0.3, 1e-15);
  EXPECT_NEAR(SegmentDistance({-1, 0, 0}, {1, 0, 0}, {0, -1, 0.5}, {0, 1, 0.5}), 0.5, 1e-15);
  EXPECT_NEAR(SegmentDistance({0, 0, 0}, {1, 0, 0}, {2, 0, 0}, {3, 0, 0}), 1.0, 1e-15);
  EXPECT_NEAR(SegmentDistance({0, 0, 0}, {1, 0, 0}, {1.3, 0.4, 0}, {1.3, 0.4, 0}), 0.5, 1e-15);
  EXPECT_NEAR(SegmentDistance({1, 2, 2}, {1, 2, 2}, {0, 0, 0}, {0, 0, 0}), 3.0, 1e-15);
  // Skew, the nearest points at both ends: (1, 0, 0) and (2, 1, 1) of the second.
  EXPECT_NEAR(SegmentDistance({0, 0, 0}, {1, 0, 0}, {2, 1, 1}, {2, 5, 1}), std::sqrt(3.0), 1e-15);
  // Two capsules of radii 0.1 and 0.2 whose axes are 0.5 apart: 0.2 of clearance.
  EXPECT_NEAR(Clearance({{-1, 0, 0}, {1, 0, 0}, 0.1}, {{0, -1, 0.5}, {0, 1, 0.5}, 0.2}), 0.2, 1e-15);
}

// Against the least distance over a 400 x 400 grid of both segments' points, refined: never
// below it by more than round-off, and above it by no more than the grid's step allows.
TEST(Capsule, SegmentDistanceAgreesWithBruteForce) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 300; ++trial) {
    const Vector3d p0(u(rng), u(rng), u(rng)), q0(u(rng), u(rng), u(rng));
    Vector3d p1(u(rng), u(rng), u(rng)), q1(u(rng), u(rng), u(rng));
    if (trial % 10 == 0) q1 = q0 + 0.7 * (p1 - p0);  // parallel
    if (trial % 10 == 1) p1 = p0;                     // a point
    const double d = SegmentDistance(p0, p1, q0, q1);
    double brute = INFINITY;
    constexpr int kSteps = 400;
    for (int i = 0; i <= kSteps; ++i) {
      for (int j = 0; j <= kSteps; ++j) {
        const Vector3d a = p0 + (p1 - p0) * (static_cast<double>(i) / kSteps);
        const Vector3d b = q0 + (q1 - q0) * (static_cast<double>(j) / kSteps);
        brute = std::min(brute, (a - b).norm());
      }
    }
    // Each point of the grid is within half a step (|segment| / 800) of any point of its segment.
    const double slack = ((p1 - p0).norm() + (q1 - q0).norm()) / (2.0 * kSteps);
    EXPECT_LE(d, brute + 1e-12) << trial;
    EXPECT_GE(d, brute - slack - 1e-12) << trial;
  }
}

}  // namespace
}  // namespace rehabopt

namespace rehabopt::exoskeleton {
namespace {
constexpr double kDeg = std::numbers::pi / 180;

ArmDimensions StudyArm() {  // exo_compat_paper.toml's dimensions
  ArmDimensions d;
  d.shoulder_offset = 0.15, d.clavicle = 0.15, d.link_angle = std::numbers::pi / 2, d.upper_arm = 0.3215;
  d.forearm = 0.2435, d.elbow_offset = 0.05, d.handle = -0.08;
  return d;
}

// The closed form the follower and the clearance share is HumerusAxes's product of rotations.
TEST(BodyClearance, TheHumerusAxesInClosedFormAreHumerusAxes) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int trial = 0; trial < 1000; ++trial) {
    const ArmPosture a{u(rng), u(rng), u(rng), u(rng)};
    Eigen::Vector3d up, elbow, up2, elbow2;
    HumerusAxes(a, up, elbow);
    HumerusUpAndElbow(a, up2, elbow2);
    EXPECT_LT((up - up2).norm(), 1e-15) << trial;
    EXPECT_LT((elbow - elbow2).norm(), 1e-15) << trial;
  }
}

// The capsules sit on the chain: the GH links' centre is the forward kinematics' GH centre
// (P1's travel added to row 1's d), the forearm runs along the chain's forearm, and the
// upper-arm and forearm links are l9 out along the chain's elbow axis, all to 1e-12.
TEST(BodyClearance, TheArmAndTheLinksLieOnTheChain) {
  const ArmDimensions d = StudyArm();
  const ArmFollower follower(d, GirdleRhythm{});
  const BodyClearance body(follower, ClearanceModel{}, d.upper_arm, d.forearm);
  const double r = ClearanceModel{}.gh_link_radius;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  int checked = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const ArmPosture a{u(rng) * 90 * kDeg, u(rng) * 150 * kDeg, (u(rng) * 150 - 80) * kDeg, u(rng) * 140 * kDeg};
    const PostureFollow f = follower.Follow(a);
    if (!f.reachable || f.open) continue;
    ++checked;
    ArmDimensions moved = d;
    moved.base_height += f.p1;
    ArmPose pose;
    ArmForwardKinematics(moved, f.q, pose);
    const BodyClearance::Scene s = body.Capsules(a, f);
    const Eigen::Vector3d up = (pose.gh_centre - pose.elbow).normalized();
    const Eigen::Vector3d forearm = (pose.wrist - pose.elbow).normalized(), elbow_axis = pose.axes[4];
    EXPECT_LT((s.links[BodyClearance::kGhLink23].back().b + r * up - pose.gh_centre).norm(), 1e-12) << trial;
    EXPECT_LT((s.links[BodyClearance::kGhLink12].front().a - pose.gh_centre - r * pose.axes[1]).norm() *
                  (s.links[BodyClearance::kGhLink12].front().a - pose.gh_centre + r * pose.axes[1]).norm(), 1e-12) << trial;
    const Capsule& arm = s.body[BodyClearance::kForearm];
    EXPECT_LT(((arm.b - arm.a) / d.forearm - forearm).norm(), 1e-12) << trial;
    const Capsule& link = s.links[BodyClearance::kForearmLink].front();
    EXPECT_LT((link.a - arm.a - d.elbow_offset * elbow_axis).norm(), 1e-12) << trial;
    EXPECT_LT((link.b - arm.b - d.elbow_offset * elbow_axis).norm(), 1e-12) << trial;
  }
  EXPECT_GT(checked, 200);
}

// The bounding-sphere culling changes nothing: the least clearance and each link's flag equal
// those of measuring every pair the model checks (its pair list written out again here),
// bit for bit, at two thresholds, over random postures of two designs.
TEST(BodyClearance, SkippingPairsChangesNothing) {
  using B = BodyClearance;
  std::vector<std::array<int, 3>> pairs;  // body part (or -1), link, other link (or -1)
  for (int l = 0; l < B::kLinks; ++l) {
    for (int b = 0; b < B::kBodyParts; ++b) {
      const bool arm = b == B::kUpperArm || b == B::kForearm;
      const bool rides = l == B::kUpperArmLink || l == B::kForearmLink;
      if ((arm && rides) || (l == B::kGhLink23 && b == B::kUpperArm)) continue;
      pairs.push_back({b, l, -1});
    }
  }
  for (const auto& [l1, l2] : {std::pair{B::kParallelogram, B::kGhLink23}, std::pair{B::kParallelogram, B::kUpperArmLink},
                               std::pair{B::kParallelogram, B::kForearmLink}, std::pair{B::kGhLink12, B::kUpperArmLink},
                               std::pair{B::kGhLink12, B::kForearmLink}, std::pair{B::kGhLink23, B::kForearmLink}}) {
    pairs.push_back({-1, l1, l2});
  }
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(0, 1);
  for (const double alpha : {30 * kDeg, 0.0}) {
    ArmDimensions d = StudyArm();
    d.gh_alpha = alpha;
    const ArmFollower follower(d, GirdleRhythm{});
    const BodyClearance body(follower, ClearanceModel{}, d.upper_arm, d.forearm);
    int touching = 0;
    for (int trial = 0; trial < 2000; ++trial) {
      const ArmPosture a{u(rng) * 90 * kDeg, u(rng) * 150 * kDeg, (u(rng) * 170 - 90) * kDeg, u(rng) * 140 * kDeg};
      const PostureFollow f = follower.Follow(a);
      if (!f.reachable || f.open) continue;
      const B::Scene scene = body.Capsules(a, f);
      for (const double threshold : {0.0, 0.03}) {
        double least = INFINITY;
        std::array<bool, B::kLinks> within{};
        for (const auto& [b, l, other] : pairs) {
          for (const Capsule& x : scene.links[l]) {
            if (b >= 0) {
              const double c = Clearance(x, scene.body[b]);
              least = std::min(least, c);
              within[l] = within[l] || c < threshold;
              continue;
            }
            for (const Capsule& y : scene.links[other]) {
              const double c = Clearance(x, y);
              least = std::min(least, c);
              if (c < threshold) within[l] = within[other] = true;
            }
          }
        }
        const B::Nearest n = body.Clearance(a, f, threshold);
        EXPECT_EQ(n.clearance, least) << trial;
        EXPECT_EQ(n.link_within, within) << trial;
        touching += least < 0;
      }
    }
    EXPECT_GT(touching, 50);  // both outcomes seen
  }
}

// Worked by hand for exo_compat_paper's arm (H = 321.5 / 0.186 = 1728.5 mm): with the arm
// hanging, GH link 2-3 ends on the humerus 150 mm below the GH centre, whose line is
// upper_arm_radius (50 mm) from the torso's side: 50 - 15 (the link) = 35 mm. With the arm
// turned in 90 deg and the elbow at 90 deg, the forearm crosses the belly 321.5 mm below the GH
// centre (within the torso's 110..388 mm), and its link, 50 mm in front, passes 50 mm from
// the lateral half's axis: 50 - 110 - 15 = -75 mm.
TEST(BodyClearance, HandWorkedPostures) {
  const ArmDimensions d = StudyArm();
  const ArmFollower follower(d, GirdleRhythm{});
  const BodyClearance body(follower, ClearanceModel{}, d.upper_arm, d.forearm);
  const ArmPosture hanging{};
  const BodyClearance::Nearest home = body.Clearance(hanging, follower.Follow(hanging));
  EXPECT_NEAR(home.clearance, 0.035, 1e-12);
  EXPECT_EQ(home.link, BodyClearance::kGhLink23);
  EXPECT_EQ(home.body, BodyClearance::kTorsoLateral);
  const ArmPosture across{0, 0, 90 * kDeg, 90 * kDeg};
  const PostureFollow f = follower.Follow(across);
  ASSERT_TRUE(f.reachable && !f.open);
  const BodyClearance::Nearest n = body.Clearance(across, f);
  EXPECT_NEAR(n.clearance, -0.075, 1e-12);
  EXPECT_EQ(n.link, BodyClearance::kForearmLink);
  EXPECT_EQ(n.body, BodyClearance::kTorsoLateral);
}

// A person's body is sized from their upper arm: the torso runs from hip to shoulder height,
// 0.288 H, less its caps; a radius larger than its segment allows is refused by name.
TEST(BodyClearance, TheBodyIsSizedFromThePersonAndImpossibleRadiiAreRefused) {
  const ArmDimensions d = StudyArm();
  const ArmFollower follower(d, GirdleRhythm{});
  for (const double upper_arm : {0.28, 0.3215, 0.36}) {
    const BodyClearance body(follower, ClearanceModel{}, upper_arm, d.forearm);
    const BodyClearance::Scene scene = body.Capsules({}, follower.Follow({}));
    const Capsule& torso = scene.body[BodyClearance::kTorsoLateral];
    EXPECT_NEAR((torso.b - torso.a).norm() + 2 * torso.radius, 0.288 * upper_arm / 0.186, 1e-12);
  }
  auto refused = [&](ClearanceModel m, const char* name) {
    try {
      BodyClearance(follower, m, d.upper_arm, d.forearm);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what()).find(name) == 0;
    }
    return false;
  };
  ClearanceModel m;
  m.torso_radius = 0.18;  // the torso's half-width is 0.1295 H - 50 mm = 174 mm
  EXPECT_TRUE(refused(m, "torso_radius"));
  m = {}, m.head_radius = 0.12;  // half the head's 0.130 H = 112 mm
  EXPECT_TRUE(refused(m, "head_radius"));
  m = {}, m.forearm_radius = 0.13;
  EXPECT_TRUE(refused(m, "forearm_radius"));
}

}  // namespace
}  // namespace rehabopt::exoskeleton
