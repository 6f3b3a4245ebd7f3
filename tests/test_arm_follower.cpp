// The GH joint's closed-form follower (problems/exoskeleton/arm_follower.hpp) against the
// chain's forward kinematics and an independent least-squares solve (Ceres).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/arm_follower.hpp"

namespace rehabopt::exoskeleton {
namespace {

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
