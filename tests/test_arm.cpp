// The 7-DOF exoskeleton chain (Table 2) and quintic trajectories (Eqs. 19-20): finite
// differences, distances the chain must keep, the GH joint of issue 2 inside the chain,
// an independent linear solve and the closed-form peaks of a rest-to-rest quintic.
#include <gtest/gtest.h>

#include <bit>
#include <tbb/global_control.h>

#include <Eigen/Dense>
#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <tuple>

#include "engine/study.hpp"
#include "evaluators/analysis.hpp"
#include "evaluators/exoskeleton/arm_analyses.hpp"
#include "evaluators/monte_carlo.hpp"
#include "evaluators/registry.hpp"
#include "problems/common/dh.hpp"
#include "problems/common/fast_atan2.hpp"
#include "problems/common/fast_sincos.hpp"
#include "problems/common/mobility.hpp"
#include "problems/common/quintic.hpp"
#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/arm_follower.hpp"
#include "problems/exoskeleton/gh_joint.hpp"
#include "problems/exoskeleton/shoulder_chain.hpp"
#include "study_text.hpp"

namespace rehabopt::exoskeleton {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

ArmDimensions SomeDimensions() {
  ArmDimensions d;
  d.base_height = 0.2, d.shoulder_offset = 0.15, d.clavicle = 0.14, d.link_angle = 0.3, d.gh_height = 0.1;
  d.upper_arm = 0.32, d.forearm = 0.245, d.elbow_offset = 0.05, d.forearm_slider = 0.01, d.handle = 0.08;
  return d;
}

ArmJoints Random(std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-std::numbers::pi, std::numbers::pi);
  ArmJoints q;
  for (double& v : q) v = u(rng);
  return q;
}

Eigen::Vector3d Vee(const Eigen::Matrix3d& w) { return {w(2, 1), w(0, 2), w(1, 0)}; }

TEST(Arm, JacobianMatchesFiniteDifferences) {
  std::mt19937 rng(1);
  const ArmDimensions d = SomeDimensions();
  ArmPose pose, plus, minus;
  for (int trial = 0; trial < 50; ++trial) {
    const ArmJoints q = Random(rng);
    ArmForwardKinematics(d, q, pose);
    const auto j = ArmJacobian(pose);
    const double h = 1e-6;
    for (int i = 0; i < kArmJoints; ++i) {
      ArmJoints qp = q, qm = q;
      qp[i] += h, qm[i] -= h;
      ArmForwardKinematics(d, qp, plus);
      ArmForwardKinematics(d, qm, minus);
      const Eigen::Vector3d v = (plus.handle.translation() - minus.handle.translation()) / (2 * h);
      const Eigen::Vector3d w = Vee((plus.handle.linear() - minus.handle.linear()) / (2 * h) * pose.handle.linear().transpose());
      EXPECT_LT((v - j.col(i).head<3>()).norm(), 1e-8) << trial << " joint " << i;
      EXPECT_LT((w - j.col(i).tail<3>()).norm(), 1e-8) << trial << " joint " << i;
    }
  }
}

TEST(Arm, KeepsItsLinkLengthsAndTheParallelogramOnlyTranslates) {
  std::mt19937 rng(2);
  const ArmDimensions d = SomeDimensions();
  ArmPose pose, moved;
  for (int trial = 0; trial < 50; ++trial) {
    const ArmJoints q = Random(rng);
    ArmForwardKinematics(d, q, pose);
    EXPECT_NEAR((pose.elbow - pose.gh_centre).norm(), d.upper_arm, 1e-12);
    EXPECT_NEAR((pose.wrist - pose.elbow).norm(), d.forearm - d.forearm_slider, 1e-12);  // the l9 offsets cancel
    EXPECT_NEAR((pose.handle.translation() - pose.wrist).norm(), d.handle, 1e-12);
    ArmJoints q2 = q;
    q2[0] += 0.4;  // Eq. 4: the parallelogram moves the GH centre, turns nothing
    ArmForwardKinematics(d, q2, moved);
    EXPECT_LT((moved.handle.linear() - pose.handle.linear()).norm(), 1e-12);
    EXPECT_LT(((moved.handle.translation() - pose.handle.translation()) - (moved.gh_centre - pose.gh_centre)).norm(), 1e-12);
    EXPECT_NEAR((moved.gh_centre - pose.gh_centre).norm(), 2 * d.clavicle * std::sin(0.2), 1e-12);
  }
}

// Table 2's rows 7 and 8 turn by -90 deg and back about the same x: Rz(theta7) Rx(-90)
// Rz(0) Rx(90) = Rz(theta7). So theta9 turns about the elbow's axis at every posture, and
// the hand (theta7 + theta9, theta10) has two rotations relative to the upper arm where the
// human forearm and wrist have three: why the wrist is not followed (docs/exoskeleton.md).
TEST(Arm, TheFirstWristJointTurnsAboutTheElbowAxisAtEveryPosture) {
  std::mt19937 rng(5);
  const ArmDimensions d = SomeDimensions();
  ArmPose pose, shifted;
  for (int trial = 0; trial < 50; ++trial) {
    const ArmJoints q = Random(rng);
    ArmForwardKinematics(d, q, pose);
    EXPECT_LT(pose.axes[4].cross(pose.axes[5]).norm(), 1e-12);
    ArmJoints q2 = q;
    q2[4] += 0.3, q2[5] -= 0.3;  // elbow one way, the first wrist joint back: the hand turns as before
    ArmForwardKinematics(d, q2, shifted);
    EXPECT_LT((shifted.handle.linear() - pose.handle.linear()).norm(), 1e-12);
    Eigen::Matrix3d rotations;  // the elbow's and the wrist's axes: rank 2
    for (int j = 0; j < 3; ++j) rotations.col(j) = pose.axes[4 + j];
    EXPECT_EQ(Eigen::FullPivLU<Eigen::Matrix3d>(rotations).setThreshold(1e-9).rank(), 2);
  }
}

// The GH joint of issue 2 inside the chain: det[z2 z3 z4] = -sin t sin theta4 with t row 3's
// twist, so mu_max = sin t = sqrt(1 - sin^2 a cos^2 b), issue 2's amplitude exactly (0.9354 at
// (30, 45) deg; Table 2's rounded 69 deg gives 0.9336). Singular at D-H theta4 = 0 and 180 deg:
// 139.1 deg of flexion from the hanging arm (the paper's 139 deg, beyond the mechanism's
// 120) and 40.9 deg of extension, inside Table 3's -45 deg.
TEST(Arm, ContainsTheOffsetGhJoint) {
  std::mt19937 rng(3);
  ArmDimensions d = SomeDimensions();
  ArmPose pose;
  for (int trial = 0; trial < 50; ++trial) {
    std::uniform_real_distribution<double> u(-1.5, 1.5);
    d.gh_alpha = 2 * u(rng), d.gh_beta = u(rng);
    const double twist = GhRowsFor(d.gh_alpha, d.gh_beta).row3_twist;
    const ArmJoints q = Random(rng);
    ArmForwardKinematics(d, q, pose);
    Eigen::Matrix3d gh;
    gh << pose.axes[1], pose.axes[2], pose.axes[3];
    EXPECT_NEAR(gh.determinant(), -std::sin(twist) * std::sin(q[2]), 1e-12) << trial;
    const double amplitude = GhFlexionDeterminant(GhJointModel::WithOffsetAxis1(d.gh_alpha, d.gh_beta)).Amplitude();
    EXPECT_NEAR(std::sin(twist), amplitude, 1e-12) << trial;
  }
  d = SomeDimensions();
  const double exact = GhRowsFor(d.gh_alpha, d.gh_beta).row3_twist;
  EXPECT_NEAR(exact / kDeg - 69.0, 0.2952, 5e-5);  // Table 2's rounding
  EXPECT_NEAR(std::sin(69 * kDeg), 0.9336, 5e-5);
  EXPECT_NEAR(std::sin(exact), 0.9354, 5e-5);
  const double zero = ArmJointZeros(d)[2];
  const double flexion = ArmJointTable()[2].upper, extension = ArmJointTable()[2].lower;
  EXPECT_NEAR(-zero / kDeg, 139.1, 0.05);
  EXPECT_GT(-zero, flexion);                                 // beyond the mechanism's 120 deg
  EXPECT_NEAR((-std::numbers::pi - zero) / kDeg, -40.9, 0.05);  // and inside its -45 deg
  EXPECT_GT(-std::numbers::pi - zero, extension);
}

// Row 2 and row 3 from (alpha, beta): (30, 45) deg gives Table 2's printed rows but for row
// 3's 69 deg (69.295 deg exactly), and the printed chain is this one with that twist; the
// difference in the handle is at most the 0.295 deg turn at the GH centre times the reach.
// (0, 0) gives Table 1's orthogonal rows (-90, 90, 90 deg).
TEST(Arm, GhRowsFollowFromTheAxisOffset) {
  const GhRows paper = GhRowsFor(30 * kDeg, 45 * kDeg);
  EXPECT_NEAR(paper.row2_theta / kDeg, -60.0, 1e-12);
  EXPECT_NEAR(paper.row2_twist / kDeg, 135.0, 1e-12);
  EXPECT_NEAR(paper.row3_twist, std::acos(std::sin(30 * kDeg) * std::cos(45 * kDeg)), 1e-15);
  const GhRows orthogonal = GhRowsFor(0, 0);
  EXPECT_NEAR(orthogonal.row2_theta / kDeg, -90.0, 1e-12);
  EXPECT_NEAR(orthogonal.row2_twist / kDeg, 90.0, 1e-12);
  EXPECT_NEAR(orthogonal.row3_twist / kDeg, 90.0, 1e-12);
  // Row 2 turns frame 1's z onto issue 2's axis 1 for any offset.
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int trial = 0; trial < 20; ++trial) {
    const double a = 2 * u(rng), b = u(rng);
    const GhFrames f = GhFramesAt(GhRowsFor(a, b), {0, 0, 0});
    EXPECT_LT((f.axis1 - GhJointModel::WithOffsetAxis1(a, b).axis1).norm(), 1e-15) << trial;
  }
  // Table 2 as printed, as an independent D-H product of its rows.
  const ArmDimensions d = SomeDimensions();
  auto printed = [&](const ArmJoints& q, double row3_twist) -> Eigen::Vector3d {
    const Eigen::Isometry3d t = DhTransform({0.0, d.base_height, d.shoulder_offset, -90 * kDeg}, 0.0);
    Eigen::Isometry3d t2p = t;
    const double phi = d.link_angle + q[0];
    t2p.translate(Eigen::Vector3d(-d.clavicle * std::cos(phi), -d.clavicle * std::sin(phi), d.gh_height));
    return (t2p * DhTransform({-60 * kDeg, 0, 0, 135 * kDeg}, 0) * DhTransform({0, 0, 0, row3_twist}, q[1]) *
            DhTransform({0, 0, 0, -90 * kDeg}, q[2]) * DhTransform({0, -d.upper_arm, 0, 90 * kDeg}, q[3]) *
            DhTransform({0, d.elbow_offset, 0, -90 * kDeg}, q[4]) *
            DhTransform({0, -d.forearm + d.forearm_slider, 0, 90 * kDeg}, 0) *
            DhTransform({0, -d.elbow_offset, 0, -90 * kDeg}, q[5]) * DhTransform({0, 0, 0, 0}, q[6]) *
            DhTransform({0, d.handle, 0, 0}, 0))
        .translation();
  };
  const double reach = d.upper_arm + d.forearm + d.elbow_offset + std::abs(d.handle);
  double largest = 0;
  ArmPose pose;
  for (int trial = 0; trial < 200; ++trial) {
    const ArmJoints q = Random(rng);
    ArmForwardKinematics(d, q, pose);
    EXPECT_LT((pose.handle.translation() - printed(q, paper.row3_twist)).norm(), 1e-12) << trial;
    largest = std::max(largest, (pose.handle.translation() - printed(q, 69 * kDeg)).norm());
  }
  EXPECT_LE(largest, reach * (paper.row3_twist - 69 * kDeg));
  EXPECT_GT(largest, 0.1 * reach * (paper.row3_twist - 69 * kDeg));
}

// The zero posture for any offset: the arm hangs (elbow below the GH centre, base -y), the
// elbow axis is lateral (base z), and 90 deg of anatomical flexion from it points the arm
// forward (+x). At (30, 45) deg it is the paper's theta0 = (112, -139, 0) deg to Table 2's
// rounding; at (0, 0) the orthogonal chain's theta3 = 90, theta4 = -90 deg (ShoulderWorkspace).
TEST(Arm, ZeroPostureHangsTheArmForAnyOffset) {
  ArmDimensions d;
  d.clavicle = 0.15, d.link_angle = 90 * kDeg, d.shoulder_offset = 0.15, d.upper_arm = 0.3215;
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  ArmPose pose;
  for (int trial = 0; trial < 30; ++trial) {
    d.gh_alpha = 2 * u(rng), d.gh_beta = u(rng);
    ArmJoints q = ArmJointZeros(d);
    ArmForwardKinematics(d, q, pose);
    EXPECT_LT((pose.elbow - pose.gh_centre - Eigen::Vector3d(0, -d.upper_arm, 0)).norm(), 1e-12) << trial;
    EXPECT_LT((pose.axes[4] - Eigen::Vector3d::UnitZ()).norm(), 1e-12) << trial;
    // Fig. 4's zero: GH axis 2 parallel to the elbow axis, det = Eq. 11's cos a cos b.
    EXPECT_LT((pose.axes[2] - Eigen::Vector3d::UnitZ()).norm(), 1e-12) << trial;
    Eigen::Matrix3d gh;
    gh << pose.axes[1], pose.axes[2], pose.axes[3];
    EXPECT_NEAR(gh.determinant(), std::cos(d.gh_alpha) * std::cos(d.gh_beta), 1e-12) << trial;
  }
  d.gh_alpha = 30 * kDeg, d.gh_beta = 45 * kDeg;
  const ArmJoints paper = ArmJointZeros(d);
  EXPECT_NEAR(paper[1] / kDeg, 112.0, 0.5);
  EXPECT_NEAR(paper[2] / kDeg, -139.0, 0.5);
  EXPECT_NEAR(paper[3] / kDeg, 0.0, 0.5);
  ArmJoints q = paper;
  q[2] += 90 * kDeg;
  ArmForwardKinematics(d, q, pose);
  EXPECT_LT((pose.elbow - pose.gh_centre - Eigen::Vector3d(d.upper_arm, 0, 0)).norm(), 1e-12);
  d.gh_alpha = 0, d.gh_beta = 0;
  const ArmJoints orthogonal = ArmJointZeros(d);
  EXPECT_NEAR(orthogonal[1] / kDeg, 90.0, 1e-9);
  EXPECT_NEAR(orthogonal[2] / kDeg, -90.0, 1e-9);
}

// With the zero from (alpha, beta), D-H theta4 = zero + t makes the chain's GH determinant
// issue 2's Eq. 11 at flexion t: the zero ties the two models together.
TEST(Arm, ChainDeterminantIsEquationElevenAtTheAnatomicalFlexion) {
  ArmDimensions d = SomeDimensions();
  std::mt19937 rng(10);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int trial = 0; trial < 50; ++trial) {
    d.gh_alpha = 2 * u(rng), d.gh_beta = u(rng);
    const double t = 2 * u(rng);
    const double chain = -std::sin(GhRowsFor(d.gh_alpha, d.gh_beta).row3_twist) * std::sin(ArmJointZeros(d)[2] + t);
    const double eq11 = GhFlexionDeterminant(GhJointModel::WithOffsetAxis1(d.gh_alpha, d.gh_beta)).At(t);
    EXPECT_NEAR(chain, eq11, 1e-12) << trial;
  }
}

TEST(Quintic, BoundaryConditionsAndAnIndependentSolve) {
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-2, 2);
  for (int trial = 0; trial < 100; ++trial) {
    const QuinticState s{u(rng), u(rng), u(rng)}, e{u(rng), u(rng), u(rng)};
    const double T = 0.5 + std::abs(u(rng));
    const QuinticSegment seg(s, e, T);
    const QuinticState a = seg.At(0), b = seg.At(T);
    EXPECT_NEAR(a.position, s.position, 1e-12);
    EXPECT_NEAR(a.velocity, s.velocity, 1e-12);
    EXPECT_NEAR(a.acceleration, s.acceleration, 1e-12);
    EXPECT_NEAR(b.position, e.position, 1e-12);
    EXPECT_NEAR(b.velocity, e.velocity, 1e-12);
    EXPECT_NEAR(b.acceleration, e.acceleration, 1e-12);
    // The six conditions as a linear system, solved independently of Eq. 20.
    Eigen::Matrix<double, 6, 6> m = Eigen::Matrix<double, 6, 6>::Zero();
    for (int k = 0; k < 6; ++k) {
      m(0, k) = k == 0, m(1, k) = k == 1, m(2, k) = k == 2 ? 2 : 0;
      m(3, k) = std::pow(T, k);
      m(4, k) = k * std::pow(T, k - 1);
      m(5, k) = k * (k - 1) * std::pow(T, k - 2);
    }
    Eigen::Matrix<double, 6, 1> rhs;
    rhs << s.position, s.velocity, s.acceleration, e.position, e.velocity, e.acceleration;
    const Eigen::Matrix<double, 6, 1> c = m.fullPivLu().solve(rhs);
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(seg.coefficients()[k], c[k], 1e-9 * (1 + std::abs(c[k])));
  }
}

TEST(Quintic, RestToRestPeaksHaveClosedForms) {
  // The paper's case: 5 s, zero end velocities and accelerations. Peak speed 15/8 h/T at
  // T/2, peak acceleration 10 / sqrt(3) h / T^2 at T/2 -+ T/(2 sqrt 3).
  const double h = 1.3, T = 5.0;
  const QuinticSegment seg({0.2, 0, 0}, {0.2 + h, 0, 0}, T);
  double vmax = 0, amax = 0;
  for (int k = 0; k <= 100000; ++k) {
    const QuinticState st = seg.At(T * k / 100000);
    vmax = std::max(vmax, std::abs(st.velocity));
    amax = std::max(amax, std::abs(st.acceleration));
  }
  EXPECT_NEAR(vmax, 15.0 / 8.0 * h / T, 1e-9);
  EXPECT_NEAR(amax, 10.0 / std::sqrt(3.0) * h / (T * T), 1e-7);
}

TEST(Quintic, PathsAreSmoothThroughViaPoints) {
  const QuinticPath path({0, 1, 2.5, 4}, {0, 1, 0.5, 2}, 0.1, -0.2, 0.3, 0);
  for (double t : {1.0, 2.5}) {
    const QuinticState l = path.At(t - 1e-9), r = path.At(t + 1e-9);
    EXPECT_NEAR(l.position, r.position, 1e-8);
    EXPECT_NEAR(l.velocity, r.velocity, 1e-7);
    EXPECT_NEAR(l.acceleration, r.acceleration, 1e-6);
  }
  EXPECT_NEAR(path.At(1.0).position, 1.0, 1e-12);
  EXPECT_NEAR(path.At(1.0).velocity, 0.0, 1e-12);  // the path turns back there
  EXPECT_NEAR(path.At(0).velocity, 0.1, 1e-12);
  EXPECT_NEAR(path.At(0).acceleration, 0.3, 1e-12);
  EXPECT_NEAR(path.At(4).velocity, -0.2, 1e-12);
  EXPECT_THROW(QuinticPath({0, 1, 1}, {0, 1, 2}), std::invalid_argument);
}

// The problem's declared parameters and the arm they give are one list: each value lands in
// the field of its name, and a vector of another length is refused.
TEST(Arm, EachParameterSetsTheDimensionOfItsName) {
  const auto& specs = ArmParameters();
  std::vector<double> p(specs.size());
  for (std::size_t i = 0; i < p.size(); ++i) p[i] = 0.01 * static_cast<double>(i + 1);
  const ArmDimensions d = ArmFrom(p);
  std::map<std::string, double> field{
      {"base_height", d.base_height}, {"shoulder_offset", d.shoulder_offset}, {"clavicle", d.clavicle},
      {"link_angle", d.link_angle},   {"gh_height", d.gh_height},             {"upper_arm", d.upper_arm},
      {"forearm", d.forearm},         {"elbow_offset", d.elbow_offset},       {"forearm_slider", d.forearm_slider},
      {"handle", d.handle},           {"alpha", d.gh_alpha},                  {"beta", d.gh_beta}};
  for (int j = 0; j < kArmJoints; ++j) {
    const std::string joint = ArmJointTable()[j].name;
    field[joint + "_lower"] = d.stop_lower[j];
    field[joint + "_upper"] = d.stop_upper[j];
    // The stops default to Table 3's mechanism column.
    EXPECT_EQ(specs[12 + 2 * j].default_value, ArmJointTable()[j].lower) << joint;
    EXPECT_EQ(specs[13 + 2 * j].default_value, ArmJointTable()[j].upper) << joint;
  }
  field["p1_lower"] = d.p1_lower, field["p1_upper"] = d.p1_upper;
  field["p2_lower"] = d.p2_lower, field["p2_upper"] = d.p2_upper;
  field["upper_arm_adjustment"] = d.upper_arm_adjustment, field["forearm_adjustment"] = d.forearm_adjustment;
  field["handle_axis_azimuth"] = d.handle_axis_azimuth, field["handle_axis_elevation"] = d.handle_axis_elevation;
  field["handle_joint_lower"] = d.handle_joint_lower, field["handle_joint_upper"] = d.handle_joint_upper;
  // (alpha, beta) default to the paper's (30, 45) deg.
  EXPECT_EQ(specs[10].default_value, 30 * kDeg);
  EXPECT_EQ(specs[11].default_value, 45 * kDeg);
  ASSERT_EQ(field.size(), specs.size());
  for (std::size_t i = 0; i < specs.size(); ++i) EXPECT_EQ(field.at(specs[i].name), p[i]) << specs[i].name;
  EXPECT_THROW(ArmFrom(std::vector<double>(3, 0.1)), std::invalid_argument);
  // A lower stop above the upper one is no mechanism.
  std::vector<double> crossed = p;
  std::swap(crossed[14], crossed[15]);  // shoulder_abduction
  try {
    ArmFrom(crossed);
    ADD_FAILURE() << "crossed stops accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("shoulder_abduction_lower_deg = 9.16732 is above shoulder_abduction_upper_deg = 8.59437"),
              std::string::npos)
        << e.what();
  }
  // So is a slider whose least travel is above its most.
  std::vector<double> slider = p;
  std::swap(slider[26], slider[27]);  // p1
  try {
    ArmFrom(slider);
    ADD_FAILURE() << "crossed strokes accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("p1_lower_mm = 280 is above p1_upper_mm = 270"), std::string::npos) << e.what();
  }
  // And a handle joint whose range is crossed, or whose axis is in the plane of the wrist's
  // two (lateral, along the forearm: no anterior component), which adds no rotation.
  std::vector<double> handle = p;
  std::swap(handle[34], handle[35]);
  EXPECT_THROW(ArmFrom(handle), std::invalid_argument);
  for (const auto& [azimuth, elevation] : {std::pair{90 * kDeg, 0.0}, std::pair{0.0, -90 * kDeg}, std::pair{-90 * kDeg, 30 * kDeg}}) {
    handle = p;
    handle[32] = azimuth, handle[33] = elevation;
    try {
      ArmFrom(handle);
      ADD_FAILURE() << "a handle axis in the wrist's plane accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("the hand gains no rotation"), std::string::npos) << e.what();
    }
  }
  const std::vector<double> gh{0.1, 0.2};
  EXPECT_EQ(GhOffsetFrom(gh).alpha, 0.1);
  EXPECT_EQ(GhOffsetFrom(gh).beta, 0.2);
  EXPECT_EQ(GhJointParameters()[0].name, "alpha");
  EXPECT_EQ(GhJointParameters()[1].name, "beta");
  EXPECT_THROW(GhOffsetFrom(std::vector<double>(3, 0.1)), std::invalid_argument);
}

}  // namespace
}  // namespace rehabopt::exoskeleton


namespace rehabopt::exoskeleton {
namespace {

// The study files' dimensions (exo_workspace.toml), SI, in the problem's parameter order:
// the ten given, every other parameter at its default ((alpha, beta), Table 3's stops, the strokes).
std::vector<double> WithDefaults(std::vector<double> p) {
  for (std::size_t i = p.size(); i < ArmParameters().size(); ++i) p.push_back(ArmParameters()[i].default_value.value());
  return p;
}
std::size_t ArmIndex(const std::string& name) {
  const int i = SmallestProblem("exoskeleton.arm")->IndexOf(name);
  if (i < 0) throw std::invalid_argument("no arm parameter " + name);
  return static_cast<std::size_t>(i);
}
const std::vector<double> kStudyArm =
    WithDefaults({0.0, 0.15, 0.15, 0.0, 0.0, 0.3215, 0.2435, 0.05, 0.0, 0.08});  // upper arm 321.5 mm

AnalysisOutput RunArm(const std::string& kind, Settings overrides = {}) {
  const AnalysisSpec* spec = FindAnalysis(kind);
  Settings s;
  for (const auto& ss : spec->settings) s[ss.name] = ss.default_value;
  for (auto& [k, v] : overrides) s[k] = v;
  return spec->Make(s)->Run(kStudyArm);
}

std::map<std::string, double> ValuesOf(const AnalysisOutput& o) { return {o.values.begin(), o.values.end()}; }

TEST(ArmAnalyses, PaperTrajectoryPeaksAreTheQuinticClosedForms) {
  const AnalysisOutput out = RunArm("exoskeleton.trajectory");
  const auto v = ValuesOf(out);
  const double start[7] = {0, 112, -139, 0, 0, 0, 0}, end[7] = {15, 158, -83, 0, 45, 30, 0};
  for (int i = 0; i < 7; ++i) {
    const double h = std::abs(end[i] - start[i]);
    EXPECT_NEAR(v.at("peak_speed_joint" + std::to_string(i + 1) + "_deg_s"), 15.0 / 8.0 * h / 5.0, 1e-9) << i;
    // Sampled every 10 ms: the acceleration peaks fall between samples.
    EXPECT_NEAR(v.at("peak_acceleration_joint" + std::to_string(i + 1) + "_deg_s2"), 10.0 / std::sqrt(3.0) * h / 25.0,
                1e-3 * (1 + h)) << i;
  }
  EXPECT_EQ(v.at("within_mechanism_ranges"), 1.0);
  const AnalysisTable& t = out.tables.at(0);
  for (int i = 0; i < 7; ++i) {  // the boundary conditions, exactly
    EXPECT_NEAR(t.rows.front()[1 + i], start[i], 1e-12);
    EXPECT_NEAR(t.rows.back()[1 + i], end[i], 1e-12);
    EXPECT_NEAR(t.rows.front()[8 + i], 0.0, 1e-12);
    EXPECT_NEAR(t.rows.back()[8 + i], 0.0, 1e-12);
    EXPECT_NEAR(t.rows.front()[15 + i], 0.0, 1e-12);
    EXPECT_NEAR(t.rows.back()[15 + i], 0.0, 1e-12);
  }
}

TEST(ArmAnalyses, WorkspaceExtentsGrowTowardTheirSupremumAndDoNotDependOnThreads) {
  double previous = -INFINITY;
  for (double n : {1e3, 1e4, 1e5}) {
    const auto v = ValuesOf(RunArm("exoskeleton.workspace", {{"samples", {n}}}));
    // Sample sets are nested (the first n samples do not depend on the total): the max only grows.
    EXPECT_GE(v.at("max_x_from_gh_mm"), previous);
    previous = v.at("max_x_from_gh_mm");
    // And no sample reaches beyond the arm's full length.
    for (const char* a : {"x", "y", "z"}) {
      EXPECT_LE(v.at(std::string("max_") + a + "_from_gh_mm"), (0.3215 + 0.2435 + 0.08) * 1e3 + 1e-6);
      // The wrist centre of each sample lies 80 mm from its handle: the two maxima differ
      // by at most that.
      EXPECT_LE(std::abs(v.at(std::string("max_") + a + "_from_gh_mm") - v.at(std::string("max_") + a + "_wrist_from_gh_mm")),
                80.0 + 1e-9) << a;
    }
  }
  AnalysisOutput one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = RunArm("exoskeleton.workspace");
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = RunArm("exoskeleton.workspace");
  }
  EXPECT_EQ(one.values, two.values);
  EXPECT_EQ(one.tables.at(0).rows, two.tables.at(0).rows);
}

}  // namespace
}  // namespace rehabopt::exoskeleton


namespace rehabopt {
namespace {

// Section 1.2: the shoulder loop (F_s = 4, f_k = 8, l = 1) needs 2 passive DOF, the whole
// exoskeleton-arm system (F_w = 7, f_k = 15, l = 2) needs 4.
TEST(Mobility, ReproducesThePapersPassiveJointCounts) {
  EXPECT_EQ(PassiveDofNeeded(4, 8, 1), 2);
  EXPECT_EQ(PassiveDofNeeded(7, 15, 2), 4);
  // The same from the chains themselves. Shoulder loop: the exoskeleton's 4 active
  // revolutes and 2 passive sliders, the human GH (3) and girdle elevation (1) -- one loop
  // of 8 joints and 8 links: F = 4 + 2 + 4 - 6 = 4.
  const MobilityChain shoulder{{1, 1, 1, 1, 1, 1, 3, 1}, 8, 6};
  EXPECT_EQ(IndependentLoops(shoulder), 1);
  EXPECT_EQ(Mobility(shoulder), 4);
  // A planar four-bar: 1 DOF; a planar five-bar: 2.
  EXPECT_EQ(Mobility({{1, 1, 1, 1}, 4, 3}), 1);
  EXPECT_EQ(Mobility({{1, 1, 1, 1, 1}, 5, 3}), 2);
  EXPECT_THROW(PassiveDofNeeded(1, 10, 1), std::invalid_argument);
  EXPECT_THROW(IndependentLoops({{1}, 5, 6}), std::invalid_argument);
}

}  // namespace
}  // namespace rehabopt

namespace rehabopt::exoskeleton {
namespace {

ShoulderChain StudyChain() { return {0.15, 90 * kDeg, 0.15, GirdleRhythm{}}; }

TEST(ShoulderChain, KlopcarRhythmAsPublished) {
  const GirdleRhythm r;
  EXPECT_EQ(r.Elevation(20 * kDeg), 0.0);
  EXPECT_NEAR(r.Elevation(90 * kDeg) / kDeg, 0.31 * 90 - 9.3, 1e-12);
  EXPECT_EQ(r.Protraction(60 * kDeg), 0.0);
  EXPECT_NEAR(r.Protraction(120 * kDeg) / kDeg, -0.21 * 120 + 14.7, 1e-12);
  // The GH centre stays l_sg from the sternoclavicular joint.
  EXPECT_NEAR(HumanGhCentre(StudyChain(), 110 * kDeg).norm(), 0.15, 1e-15);
}

TEST(ShoulderChain, ClosedFormSatisfiesEquation7AndAgreesWithCeres) {
  const ShoulderChain chain = StudyChain();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> plane(0, 90 * kDeg), elevation(0, 75 * kDeg), rotation(-60 * kDeg, 75 * kDeg);
  int solved = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const HumanPose h{plane(rng), elevation(rng), rotation(rng)};
    const ChainSolution s = SolveShoulderChain(chain, h);
    if (!s.ok) continue;
    ++solved;
    EXPECT_LT(ShoulderChainResiduals(chain, h, s.x).norm(), 1e-9) << trial;
    if (trial % 10 == 0) {
      const ChainSolution n = SolveShoulderChainNumerically(
          chain, h, {s.x.theta2 + 0.2, s.x.theta3 - 0.2, s.x.theta4 + 0.2, s.x.theta5 - 0.2, s.x.d1 + 0.02, s.x.d2 + 0.02});
      ASSERT_TRUE(n.ok) << n.why;
      EXPECT_NEAR(n.x.d1, s.x.d1, 1e-9);
      EXPECT_NEAR(n.x.d2, s.x.d2, 1e-9);
      EXPECT_NEAR(std::remainder(n.x.theta3 - s.x.theta3, 2 * std::numbers::pi), 0.0, 1e-9);
      EXPECT_NEAR(std::remainder(n.x.theta4 - s.x.theta4, 2 * std::numbers::pi), 0.0, 1e-9);
    }
  }
  EXPECT_GT(solved, 180);  // below 75 deg of elevation the chain closes
}

// Eq. 8 as printed: theta4 = -arccos(sin a sin phi) is right; theta3 = -arctan(cos phi /
// (cos a sin phi)) is the right ratio in the wrong quadrant over the whole range (cos a sin
// phi > 0 puts the true angle in (90, 270) deg): off by exactly 180 deg.
TEST(ShoulderChain, PrintedEquation8NeedsAtan2) {
  const ShoulderChain chain = StudyChain();
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> plane(1 * kDeg, 89 * kDeg), elevation(5 * kDeg, 75 * kDeg),
      rotation(-60 * kDeg, 75 * kDeg);
  for (int trial = 0; trial < 200; ++trial) {
    const HumanPose h{plane(rng), elevation(rng), rotation(rng)};
    const ChainSolution s = SolveShoulderChain(chain, h);
    ASSERT_TRUE(s.ok) << s.why;
    const auto e8 = PrintedEquation8(h);
    EXPECT_NEAR(e8[1], s.x.theta4, 1e-12);
    EXPECT_NEAR(std::abs(std::remainder(e8[0] - s.x.theta3, 2 * std::numbers::pi)), std::numbers::pi, 1e-9);
    EXPECT_GT(ShoulderChainResiduals(chain, h, {0, e8[0], e8[1], e8[2], 0, 0}).tail<3>().norm(), 1e-6);
  }
}

// P2 along the upper arm takes up the GH centre's rise: d2 = l_sg sin(elevation) / cos(phi),
// which grows without bound as the arm nears horizontal.
TEST(ShoulderChain, CuffSliderStrokeHasAClosedForm) {
  const ShoulderChain chain = StudyChain();
  for (double phi : {40.0, 60.0, 70.0, 80.0}) {
    const HumanPose h{0.0, phi * kDeg, 0.0};
    const ChainSolution s = SolveShoulderChain(chain, h);
    ASSERT_TRUE(s.ok) << phi << ": " << s.why;
    const double e = chain.rhythm.Elevation(h.phi);
    EXPECT_NEAR(s.x.d2, 0.15 * std::sin(e) / std::cos(h.phi), 1e-12) << phi;
  }
  EXPECT_FALSE(SolveShoulderChain(chain, {0.0, 90 * kDeg, 0.0}).ok);
}

}  // namespace
}  // namespace rehabopt::exoskeleton

namespace rehabopt::exoskeleton {
namespace {

// The share of flexion angles (uniform over the range) where |sin(twist) sin(theta4)| < eps,
// by integration on a fine grid: an independent check of the Monte-Carlo count.
double NearSingularShare(double twist, double zero, double lo, double hi, double eps) {
  const int n = 2000000;
  int near = 0;
  for (int k = 0; k < n; ++k) {
    const double f = lo + (hi - lo) * (k + 0.5) / n;
    near += std::abs(std::sin(twist) * std::sin(zero + f)) < eps;
  }
  return static_cast<double>(near) / n;
}

TEST(ArmAnalyses, ShoulderWorkspaceBeforeAndAfterTheOffset) {
  const AnalysisOutput out = RunArm("exoskeleton.shoulder_workspace");
  const auto v = ValuesOf(out);
  const double n = 20000;
  for (const auto& [name, twist, zero] : {std::tuple{"orthogonal", 90 * kDeg, -90 * kDeg},
                                          std::tuple{"offset", 69 * kDeg, -139 * kDeg}}) {
    const double share = NearSingularShare(twist, zero, -45 * kDeg, 120 * kDeg, 0.1);
    EXPECT_NEAR(v.at(std::string(name) + "_near_singular_fraction"), share, 4 * std::sqrt(share * (1 - share) / n)) << name;
    EXPECT_GT(share, 0.0) << name;  // both mechanisms meet a singularity inside Table 3's range
  }
  // The orthogonal joint is singular at 90 deg of flexion; the offset one at 139 deg (outside
  // the 120 deg range) and at 139 - 180 = -41 deg, inside the -45 deg of extension.
  EXPECT_NEAR(std::sin(-90 * kDeg + 90 * kDeg), 0.0, 1e-15);
  EXPECT_NEAR(std::sin(-139 * kDeg + (-41 * kDeg)), 0.0, 1e-15);
  EXPECT_NEAR(v.at("front_fraction_gain"), v.at("offset_front_fraction") - v.at("orthogonal_front_fraction"), 1e-15);
  // Every elbow lies one upper arm from the GH centre.
  for (const auto& row : out.tables.at(0).rows) ASSERT_NEAR(std::hypot(row[1], row[2], row[3]), 321.5, 1e-9);
}

}  // namespace
}  // namespace rehabopt::exoskeleton


namespace rehabopt::exoskeleton {
namespace {

TEST(ArmAnalyses, WorkspaceIsTheSameWithEightThreads) {
  AnalysisOutput one, eight;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = RunArm("exoskeleton.workspace");
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 8);
    eight = RunArm("exoskeleton.workspace");
  }
  EXPECT_EQ(one.tables.at(0).rows, eight.tables.at(0).rows);
}

// workspace_coverage: postures inside the mechanism ranges are independent uniform draws,
// so their share is the product of the per-joint overlaps of Table 3's two columns.
TEST(ArmEvaluators, WorkspaceCoverageMatchesTheRangeOverlapAndIsDeterministic) {
  const EvaluatorSpec* spec = FindEvaluator("workspace_coverage");
  Settings s = spec->Defaults();
  s["samples"] = {40000};
  const auto e = spec->Make(s);
  std::vector<double> out(3), again(3);
  ASSERT_TRUE(e->Eval(kStudyArm, out).ok());
  ASSERT_TRUE(e->Eval(kStudyArm, again).ok());
  EXPECT_EQ(out, again);  // common random numbers
  const double overlap = 1.0 * (150.0 / 230) * (165.0 / 245) * (135.0 / 170) * (130.0 / 150) * (80.0 / 155) * 1.0;
  EXPECT_NEAR(out[2], overlap, 4 * std::sqrt(overlap * (1 - overlap) / 40000));
  EXPECT_LE(out[0], out[2]);
  EXPECT_NEAR(out[1], std::sqrt(out[0] * (1 - out[0]) / 40000), 1e-15);
  // A stricter threshold can only lower the share.
  s["min_manipulability"] = {0.05};
  std::vector<double> strict(3);
  ASSERT_TRUE(spec->Make(s)->Eval(kStudyArm, strict).ok());
  EXPECT_LE(strict[0], out[0]);
  EXPECT_EQ(strict[2], out[2]);
  // The stops are the design's: at the targets' own ranges every target is inside them;
  // halving the elbow's stroke (0..65 of the human -5..145 deg) halves the share.
  std::vector<double> human = kStudyArm, half_elbow = kStudyArm;
  for (int j = 0; j < kArmJoints; ++j) {
    human[ArmIndex(std::string(ArmJointTable()[j].name) + "_lower")] = s.at("targets")[2 * j];
    human[ArmIndex(std::string(ArmJointTable()[j].name) + "_upper")] = s.at("targets")[2 * j + 1];
  }
  half_elbow[ArmIndex("elbow_flexion_upper")] = 65 * kDeg;
  std::vector<double> all(3), half(3);
  ASSERT_TRUE(e->Eval(human, all).ok());
  ASSERT_TRUE(e->Eval(half_elbow, half).ok());
  EXPECT_EQ(all[2], 1.0);
  EXPECT_NEAR(half[2], overlap / 2, 4 * std::sqrt(overlap / 2 * (1 - overlap / 2) / 40000));
  EXPECT_LE(half[2], out[2]);  // the same samples, a smaller box
}

// A study sets a joint's stops in [problem], or leaves them to Table 3 (written into the
// resolved study); crossed stops are an error at [problem] naming the joint.
TEST(ArmStudy, JointStopsAreParametersWithTable3Defaults) {
  const std::string text = "[study]\nname = \"stops\"\n" + study_text::kArmProblem + R"(elbow_flexion_upper_deg = 100.0
[[analysis]]
kind = "exoskeleton.workspace"
samples = 100
)";
  const Study s = ParseStudy(text, "s.toml");
  const ProblemSpec& spec = *s.problem;
  EXPECT_NEAR(s.parameters[spec.IndexOf("elbow_flexion_upper")], 100 * kDeg, 1e-15);
  EXPECT_EQ(s.parameters[spec.IndexOf("shoulder_flexion_lower")], -45 * kDeg);
  const std::string resolved = SpecText(s.resolved);
  EXPECT_NE(resolved.find("shoulder_flexion_lower_deg = -45.0\n"), std::string::npos) << resolved;
  EXPECT_NE(resolved.find("girdle_protraction_lower_deg = -30.0\n"), std::string::npos) << resolved;
  EXPECT_NE(resolved.find("elbow_flexion_upper_deg = 100.0\n"), std::string::npos) << resolved;
  EXPECT_EQ(ParseStudy(resolved, "r.toml").parameters, s.parameters);  // the resolved study runs the same arm
  try {
    ParseStudy(std::string(text).replace(text.find("elbow_flexion_upper_deg = 100.0"), 31,
                                         "elbow_flexion_upper_deg = -10.0"),
               "s.toml");
    ADD_FAILURE() << "crossed stops accepted";
  } catch (const StudyError& e) {
    ASSERT_EQ(e.issues().size(), 1u);
    EXPECT_NE(e.issues()[0].find("s.toml:3:1: "), std::string::npos) << e.issues()[0];
    EXPECT_NE(e.issues()[0].find("elbow_flexion_lower_deg = 0 is above elbow_flexion_upper_deg = -10"), std::string::npos)
        << e.issues()[0];
  }
}

// The GH offset is a parameter of the whole arm, (30, 45) deg by default (written into the
// resolved study); an offset that puts axis 1 on axis 2 is an error at [problem].
TEST(ArmStudy, GhOffsetIsAParameterWithThePapersDefault) {
  const std::string text = "[study]\nname = \"offset\"\n" + study_text::kArmProblem + R"([[analysis]]
kind = "exoskeleton.workspace"
samples = 100
)";
  const Study s = ParseStudy(text, "s.toml");
  const ProblemSpec& spec = *s.problem;
  EXPECT_NEAR(s.parameters[spec.IndexOf("alpha")], 30 * kDeg, 1e-15);
  EXPECT_NEAR(s.parameters[spec.IndexOf("beta")], 45 * kDeg, 1e-15);
  const std::string resolved = SpecText(s.resolved);
  EXPECT_NE(resolved.find("alpha_deg = 30.0\n"), std::string::npos) << resolved;
  EXPECT_NE(resolved.find("beta_deg = 45.0\n"), std::string::npos) << resolved;
  const std::string along = std::string(text).replace(text.find("[[analysis]]"), 0, "alpha_deg = 90.0\nbeta_deg = 0.0\n");
  try {
    ParseStudy(along, "s.toml");
    ADD_FAILURE() << "a degenerate GH joint accepted";
  } catch (const StudyError& e) {
    ASSERT_EQ(e.issues().size(), 1u);
    EXPECT_NE(e.issues()[0].find("s.toml:3:1: "), std::string::npos) << e.issues()[0];
    EXPECT_NE(e.issues()[0].find("alpha = 90 deg, beta = 0 deg put the GH joint's axis 1 along axis 2"),
              std::string::npos)
        << e.issues()[0];
  }
}

}  // namespace
}  // namespace rehabopt::exoskeleton

namespace rehabopt::exoskeleton {
namespace {
TEST(Arm, HandleKinematicsMatchesTheFullChain) {
  std::mt19937 rng(11);
  const ArmDimensions d = SomeDimensions();
  const ArmHandleKinematics fast(d);
  ArmPose pose;
  for (int trial = 0; trial < 200; ++trial) {
    const ArmJoints q = Random(rng);
    ArmForwardKinematics(d, q, pose);
    EXPECT_LT((fast.HandlePosition(q) - pose.handle.translation()).norm(), 1e-12) << trial;
    const Eigen::Isometry3d frame = fast.HandleFrame(q);
    EXPECT_LT((frame.matrix() - pose.handle.matrix()).cwiseAbs().maxCoeff(), 1e-12) << trial;
  }
  // Several postures at once (vectorised): the same bits as one at a time.
  std::array<ArmHandleKinematics::Lanes, kArmJoints> lanes;
  std::array<ArmHandleKinematics::Lanes, 3> out;
  for (int trial = 0; trial < 50; ++trial) {
    std::array<ArmJoints, ArmHandleKinematics::kLanes> qs;
    for (int l = 0; l < ArmHandleKinematics::kLanes; ++l) {
      qs[l] = Random(rng);
      for (int j = 0; j < kArmJoints; ++j) lanes[j][l] = qs[l][j];
    }
    fast.HandlePositions(lanes, out);
    for (int l = 0; l < ArmHandleKinematics::kLanes; ++l) {
      const Eigen::Vector3d one = fast.HandlePosition(qs[l]);
      for (int k = 0; k < 3; ++k) ASSERT_EQ(std::bit_cast<std::uint64_t>(out[k][l]), std::bit_cast<std::uint64_t>(one[k]));
    }
  }
}
}  // namespace
}  // namespace rehabopt::exoskeleton


namespace rehabopt {
namespace {
TEST(FastSinCos, AgreesWithTheStandardLibrary) {
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-20, 20);
  double worst = 0;
  for (int k = 0; k < 1000000; ++k) {
    const double x = u(rng);
    double s, c;
    FastSinCos(x, s, c);
    worst = std::max(worst, std::max(std::abs(s - std::sin(x)), std::abs(c - std::cos(x))));
  }
  EXPECT_LT(worst, 1e-15);
  // Every quadrant and sign, including the boundaries where the mask picks sin for cos.
  for (double x : {0.0, -0.0, std::numbers::pi / 4, std::numbers::pi / 2, std::numbers::pi, -std::numbers::pi / 2,
                   3 * std::numbers::pi / 4, -3 * std::numbers::pi / 4, 5.0, -5.0, 7 * std::numbers::pi / 4}) {
    double s, c;
    FastSinCos(x, s, c);
    EXPECT_NEAR(s, std::sin(x), 2.3e-16);
    EXPECT_NEAR(c, std::cos(x), 2.3e-16);
  }
}
// FastAtan2 against the standard library: within 2 ulp of its value over points spread
// over every direction and many magnitudes, on the reduction's interval ends, on the axes
// and at the origin.
TEST(FastAtan2, AgreesWithTheStandardLibrary) {
  std::mt19937 rng(13);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi), exponent(-30, 30);
  auto ulps = [](double got, double want) {
    return std::abs(got - want) / std::max(std::nextafter(std::abs(want), INFINITY) - std::abs(want), 1e-320);
  };
  double worst = 0;
  for (int k = 0; k < 1000000; ++k) {
    const double r = std::pow(10.0, exponent(rng)), a = angle(rng);
    const double y = r * std::sin(a), x = r * std::cos(a);
    worst = std::max(worst, ulps(FastAtan2(y, x), std::atan2(y, x)));
  }
  EXPECT_LE(worst, 2.0);
  const double reduced = 0.41421356237309503;  // tan(pi/8), where the reduction starts
  for (const double t : {0.0, 1e-300, reduced, std::nextafter(reduced, 0.0), std::nextafter(reduced, 1.0), 1.0,
                         std::nextafter(1.0, 0.0), 0.5, 0.25}) {
    for (const double sx : {1.0, -1.0}) {
      for (const double sy : {1.0, -1.0}) {
        EXPECT_LE(ulps(FastAtan2(sy * t, sx), std::atan2(sy * t, sx)), 2.0) << t << " " << sx << " " << sy;
        EXPECT_LE(ulps(FastAtan2(sx, sy * t), std::atan2(sx, sy * t)), 2.0) << t << " " << sx << " " << sy;
      }
    }
  }
  for (const double y : {0.0, -0.0}) {
    for (const double x : {0.0, -0.0}) EXPECT_EQ(FastAtan2(y, x), std::atan2(y, x)) << y << " " << x;
  }
}

// The Monte-Carlo workspace goes to the threads in chunks of 512 samples, each starting its
// block's stream at its first sample (7 draws per sample): the same handles as drawing each
// block from its start, one sample after the other, with the one-posture kinematics.
TEST(MonteCarlo, ChunkedWorkspaceEqualsBlockBySampleOrder) {
  exoskeleton::ArmDimensions d;
  d.shoulder_offset = 0.15, d.clavicle = 0.15, d.link_angle = std::numbers::pi / 2, d.upper_arm = 0.3215;
  d.forearm = 0.2435, d.elbow_offset = 0.05, d.handle = -0.08;
  constexpr long long n = 10000;  // two whole blocks and part of a third
  const std::vector<Eigen::Vector3d> chunked = exoskeleton::SampleHandleWorkspace(d, n, 3);
  const exoskeleton::ArmHandleKinematics fk(d);
  const exoskeleton::ArmJoints zero = exoskeleton::ArmJointZeros(d);
  for (long long b = 0; b * kMonteCarloBlock < n; ++b) {
    CounterRng rng(3, static_cast<std::uint64_t>(b));
    for (long long i = b * kMonteCarloBlock; i < std::min(n, (b + 1) * kMonteCarloBlock); ++i) {
      exoskeleton::ArmJoints q;
      for (int j = 0; j < exoskeleton::kArmJoints; ++j) {
        const exoskeleton::AnatomicalJoint& a = exoskeleton::ArmJointTable()[j];
        q[j] = (zero[j] + a.lower) + (a.upper - a.lower) * rng.Uniform();
      }
      const Eigen::Vector3d p = fk.HandlePosition(q);
      ASSERT_EQ(chunked[i], p) << i;
    }
  }
  // And a skip ahead is exact: Skip(k) then a draw equals the k+1-th draw.
  CounterRng a(5, 2), b(5, 2);
  for (int k = 0; k < 37; ++k) a.Next();
  b.Skip(37);
  EXPECT_EQ(a.Next(), b.Next());
}

}  // namespace
}  // namespace rehabopt
