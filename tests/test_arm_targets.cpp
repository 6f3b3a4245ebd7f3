// Target motions for the follower (problems/exoskeleton/arm_targets.hpp): ISB angles back
// from a humerus orientation, paths made dense between waypoints, and the human motion of
// the paper's joint trajectory checked against the follower's closed form.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>
#include <stdexcept>

#include "problems/common/quintic.hpp"
#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/arm_follower.hpp"
#include "problems/exoskeleton/arm_targets.hpp"

namespace rehabopt::exoskeleton {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

// PostureOf inverts HumerusAxes: the angles back to 1e-9 away from the hanging arm, and at
// it (where the plane of elevation is not defined) the same axes.
TEST(ArmTargets, PostureOfInvertsHumerusAxes) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> plane(-90 * kDeg, 180 * kDeg), elevation(1 * kDeg, 179 * kDeg),
      rotation(-90 * kDeg, 80 * kDeg), elbow(-5 * kDeg, 145 * kDeg);
  for (int i = 0; i < 1000; ++i) {
    const ArmPosture a{plane(rng), elevation(rng), rotation(rng), elbow(rng)};
    Eigen::Vector3d up, axis;
    HumerusAxes(a, up, axis);
    const ArmPosture b = PostureOf(up, axis, a.elbow_flexion);
    EXPECT_NEAR(b.plane_of_elevation, a.plane_of_elevation, 1e-9) << i;
    EXPECT_NEAR(b.elevation, a.elevation, 1e-9) << i;
    EXPECT_NEAR(b.axial_rotation, a.axial_rotation, 1e-9) << i;
    EXPECT_EQ(b.elbow_flexion, a.elbow_flexion);
  }
  const ArmPosture hanging{70 * kDeg, 0.0, 10 * kDeg, 0.0};
  Eigen::Vector3d up, axis, up2, axis2;
  HumerusAxes(hanging, up, axis);
  const ArmPosture back = PostureOf(up, axis, 0.0);
  EXPECT_EQ(back.plane_of_elevation, 0.0);
  EXPECT_NEAR(back.axial_rotation, 10 * kDeg, 1e-12);  // the hanging arm's rotation, whatever the plane
  HumerusAxes(back, up2, axis2);
  EXPECT_LT((up2 - up).norm() + (axis2 - axis).norm(), 1e-12);
  // Zero axial rotation is a plain swing: one turn by the elevation about the horizontal
  // axis across the plane of elevation (ISB's own third angle there is minus the plane).
  for (const double plane : {-90 * kDeg, 0.0, 45 * kDeg, 90 * kDeg, 150 * kDeg}) {
    HumerusAxes({plane, 60 * kDeg, 0.0, 0.0}, up, axis);
    const Eigen::Matrix3d swing =
        Eigen::AngleAxisd(60 * kDeg, Eigen::Vector3d(-std::cos(plane), 0, std::sin(plane))).toRotationMatrix();
    EXPECT_LT((up - swing.col(1)).norm() + (axis - swing.col(2)).norm(), 1e-12) << plane;
  }
}

// A path is checked at its waypoints and at least every `step` between them; a lone posture
// is one target of one posture; a set that would grow too large is refused whole.
TEST(ArmTargets, PathsAreMadeDenseBetweenTheirWaypoints) {
  TargetSetBuilder b;
  b.Add({{0, 10 * kDeg, 0, 0}}, 1 * kDeg, 1000);
  b.Add({{90 * kDeg, 0, 0, 0}, {90 * kDeg, 10 * kDeg, 0, 5 * kDeg}, {100 * kDeg, 10 * kDeg, 0, 5 * kDeg}}, 1 * kDeg, 1000);
  const TargetSet& s = b.set();
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s.starts[1] - s.starts[0], 1u);
  ASSERT_EQ(s.starts[2] - s.starts[1], 21u);  // 1 + 10 + 10
  EXPECT_EQ(s.postures[1].elevation, 0.0);
  EXPECT_NEAR(s.postures[11].elevation, 10 * kDeg, 1e-15);
  EXPECT_NEAR(s.postures[11].elbow_flexion, 5 * kDeg, 1e-15);
  EXPECT_NEAR(s.postures[21].plane_of_elevation, 100 * kDeg, 1e-15);
  for (std::size_t i = 2; i < s.postures.size(); ++i) {
    EXPECT_LE(std::abs(s.postures[i].elevation - s.postures[i - 1].elevation), 1 * kDeg + 1e-15);
    EXPECT_LE(std::abs(s.postures[i].plane_of_elevation - s.postures[i - 1].plane_of_elevation), 1 * kDeg + 1e-15);
  }
  EXPECT_THROW(b.Add({{0, 0, 0, 0}, {0, 179 * kDeg, 0, 0}}, 0.01 * kDeg, 1000), std::length_error);
  EXPECT_EQ(b.set().size(), 2u);
  EXPECT_EQ(b.set().postures.size(), 22u);
}

// The human motion of the paper's trajectory, followed by the paper's own design, gives back
// the trajectory's GH joint angles, and the wrist's: the follower's closed form against the
// quintic. It starts at the hanging arm (theta0 is the zero posture to Table 2's rounding).
TEST(ArmTargets, ThePaperMechanismsMotionGivesBackItsJointTrajectory) {
  const std::vector<ArmPosture> motion = PaperMechanismMotion(kPaperTrajectoryStart, kPaperTrajectoryEnd, 101);
  ASSERT_EQ(motion.size(), 101u);
  EXPECT_LT(motion.front().elevation, 0.5 * kDeg);
  ArmDimensions d;  // the paper's offset by default
  d.upper_arm = 0.3215, d.forearm = 0.2435, d.clavicle = 0.15;
  const ArmFollower follower(d, GirdleRhythm{});
  const GhJointSolver gh(GhRowsFor(d.gh_alpha, d.gh_beta));
  const int branch = GhAssemblyBranch(d);
  for (std::size_t i = 0; i < motion.size(); ++i) {
    const double t = static_cast<double>(i) / 100;
    Eigen::Vector3d up, axis;
    HumerusAxes(motion[i], up, axis);
    // Into frame 1: (x, y, z)_1 = (x, -z, y)_base.
    const GhSolution s = gh.Solve({up.x(), -up.z(), up.y()}, {axis.x(), -axis.z(), axis.y()}, branch);
    ASSERT_TRUE(s.ok) << i;
    for (int j = 0; j < 3; ++j) {
      const double q = QuinticSegment({kPaperTrajectoryStart[1 + j], 0, 0}, {kPaperTrajectoryEnd[1 + j], 0, 0}, 1.0).At(t).position;
      EXPECT_NEAR(std::remainder(s.theta[j] - q, 2 * std::numbers::pi), 0.0, 1e-9) << i << " joint " << j;
    }
    EXPECT_NEAR(motion[i].elbow_flexion,
                QuinticSegment({kPaperTrajectoryStart[4], 0, 0}, {kPaperTrajectoryEnd[4], 0, 0}, 1.0).At(t).position, 1e-15);
    // The hand: the follower's wrist gives back theta9 and theta10, the handle joint at rest.
    const PostureFollow f = follower.Follow(motion[i]);
    for (const int j : {5, 6}) {
      const double q = QuinticSegment({kPaperTrajectoryStart[j], 0, 0}, {kPaperTrajectoryEnd[j], 0, 0}, 1.0).At(t).position;
      EXPECT_NEAR(f.q[j], q, 1e-12) << i << " joint " << j;
    }
    EXPECT_NEAR(f.handle, 0, 1e-12) << i;
  }
  // Where it ends, as docs/exoskeleton.md says: 81 deg of elevation in the plane 49 deg, 19.8
  // deg of external rotation (ISB's third angle, 68.4 deg, is not the clinical rotation), 45
  // deg of elbow flexion.
  const ArmPosture& end = motion.back();
  EXPECT_NEAR(end.elevation / kDeg, 81, 0.5);
  EXPECT_NEAR(end.plane_of_elevation / kDeg, 49, 0.5);
  EXPECT_NEAR(end.axial_rotation / kDeg, -19.8, 0.05);
  EXPECT_NEAR((end.axial_rotation - end.plane_of_elevation) / kDeg, -68.4, 0.05);  // ISB's third angle, > 0 internal
  EXPECT_NEAR(end.elbow_flexion / kDeg, 45, 1e-9);
  // theta9's 30 deg, with the palm towards the body, is 30 deg of radial deviation: beyond
  // Table 3's human 20 deg (docs/exoskeleton.md, "The hand connection").
  EXPECT_NEAR(end.wrist_deviation / kDeg, 30, 1e-9);
  EXPECT_NEAR(end.wrist_flexion, 0, 1e-12);
  EXPECT_NEAR(end.forearm_rotation, 0, 1e-12);
  EXPECT_THROW(PaperMechanismMotion(kPaperTrajectoryStart, kPaperTrajectoryEnd, 1), std::invalid_argument);
}

// SetHandAngles inverts HandRotation where the flexion is within +-90 deg.
TEST(ArmTargets, HandAnglesComeBackFromTheHandsRotation) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int i = 0; i < 1000; ++i) {
    ArmPosture a, back;
    a.forearm_rotation = 3 * u(rng), a.wrist_flexion = 1.5 * u(rng), a.wrist_deviation = 3 * u(rng);
    SetHandAngles(HandRotation(a), back);
    EXPECT_NEAR(back.forearm_rotation, a.forearm_rotation, 1e-12) << i;
    EXPECT_NEAR(back.wrist_flexion, a.wrist_flexion, 1e-12) << i;
    EXPECT_NEAR(back.wrist_deviation, a.wrist_deviation, 1e-12) << i;
  }
}

}  // namespace
}  // namespace rehabopt::exoskeleton
