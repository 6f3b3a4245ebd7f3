// The GH joint's closed-form follower (problems/exoskeleton/arm_follower.hpp) against the
// chain's forward kinematics and an independent least-squares solve (Ceres).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/arm_follower.hpp"
#include "problems/exoskeleton/shoulder_chain.hpp"

namespace rehabopt::exoskeleton {
namespace {
constexpr double kDeg = std::numbers::pi / 180;

// A random upper-arm orientation in frame 1: the humerus axis and an elbow axis orthogonal to it.
// (A unit quaternion of four normal draws is uniform over the rotations.)
void RandomArm(std::mt19937& rng, Eigen::Vector3d& humerus, Eigen::Vector3d& elbow) {
  std::normal_distribution<double> n;
  const Eigen::Matrix3d r = Eigen::Quaterniond(n(rng), n(rng), n(rng), n(rng)).normalized().toRotationMatrix();
  humerus = r.col(2);
  elbow = r.col(0);
}

// Both branches put the chain's humerus and elbow axes where asked, to 1e-12 in the follower's
// own frames and to 1e-12 in the whole chain's forward kinematics (base frame); the branch
// is the sign of the GH determinant, and the two branches share the humerus but not axis 2.
TEST(ArmFollower, ClosedFormReproducesTheChainForRandomOffsets) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  ArmDimensions d;
  d.upper_arm = 0.3, d.clavicle = 0.15, d.shoulder_offset = 0.1;
  const Eigen::Matrix3d base_from_1 = Eigen::AngleAxisd(-std::numbers::pi / 2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  int solved = 0, out_of_reach = 0;
  for (int trial = 0; trial < 400; ++trial) {
    d.gh_alpha = 2 * u(rng), d.gh_beta = u(rng);
    const GhRows rows = GhRowsFor(d.gh_alpha, d.gh_beta);
    Eigen::Vector3d h, e;
    RandomArm(rng, h, e);
    const GhSolution plus = FollowHumerus(rows, h, e, +1), minus = FollowHumerus(rows, h, e, -1);
    const GhFrames any = GhFramesAt(rows, {0, 0, 0});
    const double margin = std::sin(rows.row3_twist) - std::abs(any.axis1.dot(h));
    EXPECT_NEAR(plus.reach_margin, margin, 1e-15);
    if (margin < 0) {
      EXPECT_FALSE(plus.ok);
      EXPECT_FALSE(minus.ok);
      ++out_of_reach;
      continue;
    }
    ASSERT_TRUE(plus.ok && minus.ok) << trial;
    ++solved;
    for (const GhSolution* s : {&plus, &minus}) {
      const GhFrames f = GhFramesAt(rows, s->theta);
      EXPECT_LT((f.humerus - h).norm(), 1e-12) << trial;
      EXPECT_LT((f.elbow_axis - e).norm(), 1e-12) << trial;
      EXPECT_NEAR(s->determinant, f.axis1.dot(f.axis2.cross(f.humerus)), 1e-12);
      ArmJoints q{0.1, s->theta[0], s->theta[1], s->theta[2], 0.3, 0.2, -0.1};
      ArmPose pose;
      ArmForwardKinematics(d, q, pose);
      EXPECT_LT((pose.axes[3] - base_from_1 * h).norm(), 1e-12) << trial;
      EXPECT_LT((pose.axes[4] - base_from_1 * e).norm(), 1e-12) << trial;
      EXPECT_LT((pose.elbow - pose.gh_centre + d.upper_arm * base_from_1 * h).norm(), 1e-12) << trial;
    }
    EXPECT_GE(plus.determinant, 0.0);
    EXPECT_LE(minus.determinant, 0.0);
    EXPECT_NEAR(plus.determinant, -minus.determinant, 1e-12);
  }
  // Axis 1 sweeps a double cone the humerus cannot enter: both outcomes occur.
  EXPECT_GT(solved, 300);
  EXPECT_GT(out_of_reach, 5);
}

// The least-squares solve on the chain's frames, from 0.2 rad off the closed form on each
// joint, lands on it (same branch) to 1e-9.
TEST(ArmFollower, ClosedFormAgreesWithCeres) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  int compared = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const GhRows rows = GhRowsFor(2 * u(rng), u(rng));
    Eigen::Vector3d h, e;
    RandomArm(rng, h, e);
    const GhSolution closed = FollowHumerus(rows, h, e, trial % 2 ? 1 : -1);
    if (!closed.ok || closed.reach_margin < 0.05) continue;  // away from the singularity
    const std::array<double, 3> start{closed.theta[0] + 0.2, closed.theta[1] - 0.2, closed.theta[2] + 0.2};
    const GhSolution numeric = FollowHumerusNumerically(rows, h, e, start);
    ASSERT_TRUE(numeric.ok) << trial;
    for (int k = 0; k < 3; ++k) {
      EXPECT_NEAR(std::remainder(numeric.theta[k] - closed.theta[k], 2 * std::numbers::pi), 0.0, 1e-9) << trial;
    }
    ++compared;
  }
  EXPECT_GT(compared, 40);
}

}  // namespace
}  // namespace rehabopt::exoskeleton

namespace rehabopt::exoskeleton {
namespace {

ArmDimensions StudyArm() {
  ArmDimensions d;
  d.shoulder_offset = 0.15, d.clavicle = 0.15, d.link_angle = std::numbers::pi / 2, d.upper_arm = 0.3215;
  d.forearm = 0.2435, d.elbow_offset = 0.05, d.handle = -0.08;
  return d;
}

Eigen::Vector3d BaseFromFrame0(const Eigen::Vector3d& v) { return {v.y(), v.z(), v.x()}; }  // (lateral, anterior, up)

// The follower's configuration put into the whole chain's forward kinematics (P1's travel
// added to row 1's d) gives the human's upper-arm cuff frame: the humerus axis and the elbow
// axis of the ISB posture, and a GH centre that moved as the human's did less d2 along the
// humerus (the cuff slider P2), to 1e-12; at random offsets and physiological postures. With
// the wrist and the handle joint (hand_connection = "handle"; random handle axes, the forearm
// and wrist over Table 3's human ranges) the chain's hand frame (frame 11 turned by the
// handle joint) turns from its zero as the human hand does -- the humerus, the elbow's
// flexion about its lateral axis, then HandRotation -- to 1e-12, on the wrist's assembly
// branch.
TEST(ArmFollower, PostureFollowedPutsTheCuffOnTheHumans) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> u(0, 1);
  const GirdleRhythm rhythm;
  int checked = 0;
  for (int trial = 0; trial < 300; ++trial) {
    ArmDimensions d = StudyArm();
    d.gh_alpha = (u(rng) - 0.5) * 3, d.gh_beta = (u(rng) - 0.5) * 3;
    d.handle_axis_azimuth = (u(rng) - 0.5) * 2, d.handle_axis_elevation = (u(rng) - 0.5) * 2;
    const ArmFollower follower(d, rhythm);
    ArmPosture a;
    a.plane_of_elevation = (u(rng) - 0.2) * 2, a.elevation = u(rng) * 1.4;
    a.axial_rotation = (u(rng) - 0.5) * 2.5, a.elbow_flexion = u(rng) * 2.4;
    a.forearm_rotation = (u(rng) * 160 - 85) * kDeg, a.wrist_flexion = (u(rng) * 155 - 70) * kDeg;
    a.wrist_deviation = (u(rng) * 60 - 40) * kDeg;
    const PostureFollow f = follower.Follow(a);
    if (!f.reachable || f.open || !f.wrist_reachable) continue;
    ++checked;
    const Eigen::Matrix3d h = (Eigen::AngleAxisd(a.plane_of_elevation, Eigen::Vector3d::UnitY()) *
                               Eigen::AngleAxisd(-a.elevation, Eigen::Vector3d::UnitX()) *
                               Eigen::AngleAxisd(a.axial_rotation - a.plane_of_elevation, Eigen::Vector3d::UnitY()))
                                  .toRotationMatrix();
    ArmDimensions moved = d;
    moved.base_height += f.p1;
    ArmPose pose, rest;
    ArmForwardKinematics(moved, f.q, pose);
    ArmForwardKinematics(d, ArmJointZeros(d), rest);
    EXPECT_LT((pose.axes[3] - h.col(1)).norm(), 1e-12) << trial;
    EXPECT_LT((pose.axes[4] - h.col(2)).norm(), 1e-12) << trial;
    const ShoulderChain chain{d.clavicle, d.link_angle, 0.0, rhythm};
    const Eigen::Vector3d human_moved = BaseFromFrame0(HumanGhCentre(chain, a.elevation) - HumanGhCentre(chain, 0.0));
    EXPECT_LT((pose.gh_centre - rest.gh_centre - (human_moved - f.p2 * h.col(1))).norm(), 1e-12) << trial;
    // The GH centre stays at its height; the elbow flexion turns the forearm about the humerus's z.
    EXPECT_NEAR(pose.gh_centre.y(), rest.gh_centre.y(), 1e-12);
    const Eigen::Vector3d forearm = (pose.wrist - pose.elbow).normalized();
    const Eigen::Vector3d human_forearm =
        h * Eigen::AngleAxisd(a.elbow_flexion, Eigen::Vector3d::UnitZ()).toRotationMatrix() * -Eigen::Vector3d::UnitY();
    EXPECT_LT((forearm - human_forearm).norm(), 1e-12) << trial;
    const Eigen::Matrix3d human_hand =
        h * Eigen::AngleAxisd(a.elbow_flexion, Eigen::Vector3d::UnitZ()).toRotationMatrix() * HandRotation(a);
    EXPECT_LT((HandFrame(d, f.q, f.handle) * HandFrame(d, ArmJointZeros(d), 0.0).transpose() - human_hand).norm(), 1e-12)
        << trial;
    EXPECT_GT(f.wrist_determinant * follower.Follow(ArmPosture{}).wrist_determinant, 0) << trial;
  }
  EXPECT_GT(checked, 150);
}

// At rest the follower returns the zero posture with the sliders at rest. The paper's design
// is singular with the arm extended 40.9 deg in the sagittal plane (D-H theta4 = -180 deg,
// which alone swings the arm in that plane): there the follower's distance to the singular
// cone and its determinant vanish; elsewhere in the plane the cone is no farther than along it.
TEST(ArmFollower, RestIsTheZeroPostureAndTheExtensionSingularityIsWhereTheAnalysisSaysIt) {
  const ArmDimensions d = StudyArm();
  const ArmFollower follower(d, GirdleRhythm{});
  const PostureFollow rest = follower.Follow({});
  ASSERT_TRUE(rest.reachable && !rest.open);
  const ArmJoints zero = ArmJointZeros(d);
  for (int j = 0; j < kArmJoints; ++j) EXPECT_NEAR(std::remainder(rest.q[j] - zero[j], 2 * std::numbers::pi), 0, 1e-12) << j;
  EXPECT_NEAR(rest.p1, 0, 1e-15);
  EXPECT_NEAR(rest.p2, 0, 1e-15);
  const double singular = -std::numbers::pi - zero[2];  // D-H theta4 = -180 deg, anatomical
  EXPECT_NEAR(-singular * 180 / std::numbers::pi, 40.89, 0.005);
  for (double e : {30.0, 38.0, -singular * 180 / std::numbers::pi, 44.0}) {
    ArmPosture a;
    a.plane_of_elevation = -std::numbers::pi / 2, a.elevation = e * std::numbers::pi / 180;  // extension
    const PostureFollow f = follower.Follow(a);
    ASSERT_TRUE(f.reachable) << e;
    EXPECT_LE(f.singularity_distance, std::abs(-singular - a.elevation) + 1e-12) << e;
    if (std::abs(-singular - a.elevation) < 1e-12) {
      EXPECT_LT(f.singularity_distance, 1e-7);
      EXPECT_LT(std::abs(f.gh_determinant), 1e-7);
    } else {
      EXPECT_GT(f.singularity_distance, 0.001) << e;
    }
    EXPECT_NEAR(std::abs(f.gh_determinant),
                std::abs(std::sin(GhRowsFor(d.gh_alpha, d.gh_beta).row3_twist) * std::sin(f.q[2])), 1e-12);
  }
}

}  // namespace
}  // namespace rehabopt::exoskeleton

namespace rehabopt::exoskeleton {
namespace {
// Without a clavicle link the human GH centre does not move, so nothing is left for the
// sliders and the parallelogram: the chain closes at every posture off the horizontal arm.
// A person's own clavicle scales the GH centre's motion from the common rest position: P2,
// which takes up its rise, scales with it exactly; at rest both sliders stay at rest.
TEST(ArmFollower, APersonsClavicleScalesTheGirdleMotion) {
  const ArmDimensions d = StudyArm();
  const GirdleRhythm rhythm;
  const ArmFollower own(d, rhythm), twice(d, rhythm, 2 * d.clavicle), same(d, rhythm, d.clavicle);
  for (const double elevation : {45 * kDeg, 55 * kDeg, 65 * kDeg}) {
    const ArmPosture a{45 * kDeg, elevation, 0.0, 0.0};
    const PostureFollow f = own.Follow(a), g = twice.Follow(a);
    ASSERT_FALSE(f.open || g.open) << elevation;
    EXPECT_NEAR(g.p2, 2 * f.p2, 1e-12) << elevation;
    EXPECT_GT(std::abs(f.p2), 1e-3) << elevation;
    EXPECT_EQ(same.Follow(a).p1, f.p1);
  }
  const PostureFollow rest = twice.Follow({0, 0, 0, 0});
  EXPECT_NEAR(rest.p1, 0.0, 1e-15);
  EXPECT_NEAR(rest.p2, 0.0, 1e-15);
}

TEST(ArmFollower, WithoutAClavicleTheGirdleChainClosesWithTheSlidersAtRest) {
  ArmDimensions d;
  d.upper_arm = 0.3;
  const ArmFollower follower(d, GirdleRhythm{});
  for (double elevation : {0.0, 0.5, 1.2, 2.0, 3.0}) {
    const PostureFollow f = follower.Follow({0.7, elevation, 0.2, 0.4});
    EXPECT_EQ(f.open, nullptr) << elevation;
    EXPECT_EQ(f.p1, 0.0);
    EXPECT_EQ(f.p2, 0.0);
    EXPECT_EQ(f.anatomical[0], 0.0);
  }
}
// The singular set's nearest approach to a range of directions, exact, against a scan of
// the range every 0.5 deg (each direction's own distance, from the follower): the scan is
// never nearer, and at most a grid cell's diagonal farther; the direction given is as far
// from the set as said (on it, where the set crosses the range). The paper's design keeps
// 7.2 deg from the 0-120 deg set; exo_compat_optimal's unconstrained multi-start best, at
// the offset (0, 20.2) deg, has it on the range: with alpha = 0 the set is the two
// directions +-axis 1, one at 90 + 20.2 deg of elevation in the flexion plane.
TEST(ArmFollower, TheSingularSetsNearestApproachToARangeIsExact) {
  constexpr double kDeg = std::numbers::pi / 180;
  struct Case {
    double alpha, beta, p0, p1, e0, e1;  // deg
  };
  std::vector<Case> cases{{30, 45, 0, 90, 0, 120}, {0, 20.1562, 0, 90, 0, 120}};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> offset(0, 90), plane(-90, 180), elevation(0, 180);
  for (int i = 0; i < 10; ++i) {
    const double pa = plane(rng), pb = plane(rng), ea = elevation(rng), eb = elevation(rng);
    cases.push_back({offset(rng), offset(rng), std::min(pa, pb), std::max(pa, pb), std::min(ea, eb), std::max(ea, eb)});
  }
  int crossing = 0, clear = 0;
  for (const Case& c : cases) {
    SCOPED_TRACE(testing::Message() << c.alpha << " " << c.beta << " planes " << c.p0 << " " << c.p1 << " elevations " << c.e0
                                    << " " << c.e1);
    ArmDimensions d;
    d.gh_alpha = c.alpha * kDeg, d.gh_beta = c.beta * kDeg;
    const ArmFollower follower(d, GirdleRhythm{});
    const SingularSetApproach near = follower.NearestSingularDirection({c.p0 * kDeg, c.p1 * kDeg}, {c.e0 * kDeg, c.e1 * kDeg});
    double scanned = INFINITY;
    const int np = static_cast<int>(std::ceil((c.p1 - c.p0) / 0.5)), ne = static_cast<int>(std::ceil((c.e1 - c.e0) / 0.5));
    for (int i = 0; i <= np; ++i) {
      for (int j = 0; j <= ne; ++j) {
        const double p = (c.p0 + (c.p1 - c.p0) * i / std::max(np, 1)) * kDeg, e = (c.e0 + (c.e1 - c.e0) * j / std::max(ne, 1)) * kDeg;
        scanned = std::min(scanned, follower.Follow({p, e, 0, 0}).singularity_distance);
      }
    }
    EXPECT_LE(near.distance, scanned + 1e-12);
    EXPECT_LE(scanned, near.distance + 0.71 * kDeg);
    EXPECT_GE(near.plane_of_elevation, c.p0 * kDeg - 1e-12);
    EXPECT_LE(near.plane_of_elevation, c.p1 * kDeg + 1e-12);
    EXPECT_GE(near.elevation, c.e0 * kDeg - 1e-12);
    EXPECT_LE(near.elevation, c.e1 * kDeg + 1e-12);
    EXPECT_NEAR(follower.Follow({near.plane_of_elevation, near.elevation, 0, 0}).singularity_distance, near.distance, 1e-9);
    (near.distance == 0 ? crossing : clear) += 1;
  }
  EXPECT_GE(crossing, 3);
  EXPECT_GE(clear, 3);
  ArmDimensions paper;
  const SingularSetApproach p = ArmFollower(paper, GirdleRhythm{}).NearestSingularDirection({0, 90 * kDeg}, {0, 120 * kDeg});
  EXPECT_NEAR(p.distance / kDeg, 7.18, 0.005);
  EXPECT_NEAR(p.plane_of_elevation / kDeg, 90, 1e-9);  // the range's corner nearest its singularity at 139 deg of flexion
  EXPECT_NEAR(p.elevation / kDeg, 120, 1e-9);
  ArmDimensions optimum;
  optimum.gh_alpha = 0, optimum.gh_beta = 20.1562 * kDeg;
  const SingularSetApproach o = ArmFollower(optimum, GirdleRhythm{}).NearestSingularDirection({0, 90 * kDeg}, {0, 120 * kDeg});
  EXPECT_LT(o.distance, 1e-6);  // alpha = 0: the singular set is +-axis 1, here 90 deg + beta of flexion
  EXPECT_NEAR(o.plane_of_elevation / kDeg, 90, 1e-6);
  EXPECT_NEAR(o.elevation / kDeg, 110.1562, 1e-3);
}

// The closed form against a least-squares solve of the whole chain's hand frame (Ceres,
// from 0.2 rad off): the same three angles to 1e-9.
TEST(ArmFollower, TheWristsClosedFormAgreesWithCeres) {
  std::mt19937 rng(37);
  std::uniform_real_distribution<double> u(-1, 1);
  ArmDimensions d = StudyArm();
  int solved = 0;
  for (int trial = 0; trial < 40; ++trial) {
    d.handle_axis_azimuth = 0.5 * u(rng), d.handle_axis_elevation = 0.5 * u(rng);
    ArmPosture a;
    a.forearm_rotation = 1.2 * u(rng), a.wrist_flexion = 1.0 * u(rng), a.wrist_deviation = 0.5 * u(rng);
    const PostureFollow f = ArmFollower(d, GirdleRhythm{}).Follow(a);
    if (!f.wrist_reachable) continue;  // a handle axis tilted towards the forearm's leaves some hands out of reach
    ++solved;
    const std::array<double, 3> exact{f.q[5], f.q[6], f.handle};
    const WristSolution numeric =
        FollowWristNumerically(d, HandRotation(a), {exact[0] + 0.2, exact[1] - 0.2, exact[2] + 0.2});
    ASSERT_TRUE(numeric.ok) << trial;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(numeric.theta[k], exact[k], 1e-9) << trial << " " << k;
  }
  EXPECT_GT(solved, 30);
}

// With the hand strapped rigidly (the handle joint held at 0) the wrist gives two hand
// rotations: at the palm-to-the-body forearm, deviation (theta9, about the lateral axis) and
// forearm rotation (theta10, about the forearm's) need no handle turn; flexion, about the
// anterior axis, is the third rotation, all of it the handle's.
TEST(ArmFollower, ARigidHandGetsTwoRotationsAndFlexionIsTheThird) {
  const ArmFollower follower(StudyArm(), GirdleRhythm{});
  ArmPosture a;
  a.wrist_deviation = 15 * kDeg;
  EXPECT_NEAR(follower.Follow(a).handle, 0, 1e-12);
  EXPECT_NEAR(follower.Follow(a).q[5], 15 * kDeg, 1e-12);  // radial deviation: theta9 > 0
  a = {};
  a.forearm_rotation = 40 * kDeg;
  EXPECT_NEAR(follower.Follow(a).handle, 0, 1e-12);
  EXPECT_NEAR(follower.Follow(a).q[6], 40 * kDeg, 1e-12);  // pronation: theta10 > 0
  a = {};
  a.wrist_flexion = 30 * kDeg;
  const PostureFollow f = follower.Follow(a);
  EXPECT_NEAR(f.handle, 30 * kDeg, 1e-12);
  EXPECT_NEAR(f.q[5], 0, 1e-12);
  EXPECT_NEAR(f.q[6], 0, 1e-12);
  // Rotated 90 deg, the forearm turns the palm's axis -- the handle's -- onto the lateral
  // one, theta9's: the wrist is singular there, at either end of the forearm's rotation.
  a = {};
  EXPECT_NEAR(std::abs(follower.Follow(a).wrist_determinant), 1, 1e-12);
  for (const double turn : {90 * kDeg, -90 * kDeg}) {
    a.forearm_rotation = turn, a.wrist_flexion = 20 * kDeg;
    EXPECT_NEAR(follower.Follow(a).wrist_determinant, 0, 1e-7);  // the square root of round-off
  }
}

// Why the handle joint's axis passes through the wrist centre: whatever the joints, the
// chain's hand frame 11 stays in the plane through the elbow square to its axis (theta9 is
// parallel to the elbow, theta10 turns about the hand's own line), so a hand turned about an
// axis through the grip would carry the wrist out of that plane, where no slider of the
// chain reaches.
TEST(ArmFollower, TheHandleFrameStaysInTheElbowsPlane) {
  std::mt19937 rng(41);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  const ArmDimensions d = StudyArm();
  for (int trial = 0; trial < 100; ++trial) {
    ArmJoints q;
    for (double& x : q) x = u(rng);
    ArmPose pose;
    ArmForwardKinematics(d, q, pose);
    const Eigen::Vector3d elbow_axis = pose.axes[4];
    EXPECT_NEAR(elbow_axis.dot(pose.handle.translation() - pose.elbow), 0, 1e-12) << trial;
    EXPECT_NEAR(elbow_axis.dot(pose.wrist - pose.elbow), 0, 1e-12) << trial;
  }
}

// WristSolver on its own, at random axes: the angles it gives rebuild the rotation (a product
// of exponentials) to 1e-12; the zero rotation gives zero angles (its branch is the solver's).
TEST(ArmFollower, TheWristSolverInvertsAProductOfExponentials) {
  std::mt19937 rng(43);
  std::normal_distribution<double> n;
  std::uniform_real_distribution<double> angle(-1.0, 1.0);
  int solved = 0;
  for (int trial = 0; trial < 500; ++trial) {
    const Eigen::Vector3d a = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    const Eigen::Vector3d b = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    const Eigen::Vector3d c = Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized();
    if (std::abs(c.dot(a.cross(b))) < 0.05) continue;  // nearly coplanar axes: a wrist near its singularity everywhere
    const WristSolver solver(a, b, c);
    const WristSolution zero = solver.Solve(Eigen::Matrix3d::Identity());
    ASSERT_TRUE(zero.ok);
    for (const double t : zero.theta) EXPECT_NEAR(t, 0, 1e-9) << trial;
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(angle(rng), a) * Eigen::AngleAxisd(angle(rng), b) *
                               Eigen::AngleAxisd(angle(rng), c)).toRotationMatrix();
    const WristSolution w = solver.Solve(r);
    ASSERT_TRUE(w.ok) << trial;  // r is made of the three turns, so some angles give it
    const Eigen::Matrix3d back = (Eigen::AngleAxisd(w.theta[0], a) * Eigen::AngleAxisd(w.theta[1], b) *
                                  Eigen::AngleAxisd(w.theta[2], c)).toRotationMatrix();
    EXPECT_LT((back - r).norm(), 1e-12) << trial;
    ++solved;
  }
  EXPECT_GT(solved, 400);
}

}  // namespace
}  // namespace rehabopt::exoskeleton
