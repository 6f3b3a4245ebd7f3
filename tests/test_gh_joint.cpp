// The GH joint model against the paper's closed forms (Eqs. 9, 11, 13), against finite
// differences of its own orientation, and against brute-force sampling.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <random>

#include "problems/exoskeleton/gh_joint.hpp"

namespace rehabopt::exoskeleton {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

Eigen::Vector3d Vee(const Eigen::Matrix3d& w) { return {w(2, 1), w(0, 2), w(1, 0)}; }

TEST(GhJoint, JacobianMatchesFiniteDifferencesOfOrientation) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  for (int trial = 0; trial < 50; ++trial) {
    const GhJointModel m = GhJointModel::WithOffsetAxis1(angle(rng), angle(rng) / 2);
    const Eigen::Vector3d q(angle(rng), angle(rng), angle(rng));
    const Eigen::Matrix3d j = GhJacobian(m, q);
    const double h = 1e-6;
    for (int i = 0; i < 3; ++i) {
      Eigen::Vector3d qp = q, qm = q;
      qp[i] += h;
      qm[i] -= h;
      // Spatial angular velocity: (dR/dq_i) R^T is skew with vee = column i.
      const Eigen::Matrix3d dr = (GhOrientation(m, qp) - GhOrientation(m, qm)) / (2 * h);
      const Eigen::Vector3d omega = Vee(dr * GhOrientation(m, q).transpose());
      EXPECT_LT((omega - j.col(i)).norm(), 1e-8) << "trial " << trial << " joint " << i;
    }
  }
}

TEST(GhJoint, OrthogonalCaseIsEquation9) {
  const GhJointModel m = GhJointModel::Orthogonal();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> angle(-3.0, 3.0);
  for (int trial = 0; trial < 50; ++trial) {
    const double t1 = angle(rng), t2 = angle(rng);
    const Eigen::Matrix3d j = GhJacobian(m, {t1, t2, angle(rng)});
    Eigen::Matrix3d eq9;  // J1 as printed
    eq9 << -1, 0, -std::sin(t2), 0, -std::cos(t1), std::cos(t2) * std::sin(t1), 0, std::sin(t1),
        std::cos(t1) * std::cos(t2);
    EXPECT_LT((j - eq9).norm(), 1e-12);
    EXPECT_NEAR(j.determinant(), std::cos(t2), 1e-12);
  }
}

TEST(GhJoint, DeterminantFromGeometryIsEquation11) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  for (int trial = 0; trial < 200; ++trial) {
    const double a = angle(rng), b = angle(rng) / 2;
    const Eigen::Vector3d q(angle(rng), angle(rng), angle(rng));
    const GhJointModel m = GhJointModel::WithOffsetAxis1(a, b);
    const double eq11 = std::sin(b) * std::sin(q[1]) + std::cos(a) * std::cos(b) * std::cos(q[1]);
    EXPECT_NEAR(GhJacobian(m, q).determinant(), eq11, 1e-12);
    EXPECT_NEAR(GhFlexionDeterminant(m).At(q[1]), eq11, 1e-12);
  }
}

// Eq. 10 as printed: columns 1 and 2 and A23 follow from the geometry; A13 and A33 do
// not (docs/gh-joint.md). Its determinant, Eq. 11, is right all the same.
TEST(GhJoint, PrintedEquation10AgreesButForA13AndA33) {
  const double a = 30 * kDeg, b = 45 * kDeg, t1 = 0.7, t2 = 1.1;
  const double ca = std::cos(a), sa = std::sin(a), cb = std::cos(b), sb = std::sin(b);
  const double c1 = std::cos(t1), s1 = std::sin(t1), c2 = std::cos(t2), s2 = std::sin(t2);
  const Eigen::Matrix3d j = GhJacobian(GhJointModel::WithOffsetAxis1(a, b), {t1, t2, 0.3});
  const Eigen::Vector3d col1(-ca * cb, -cb * sa, -sb);
  const Eigen::Vector3d col2(ca * cb * cb * sa * (c1 - 1) - sb * s1,
                             -(c1 - 1) * (ca * ca * cb * cb + sb * sb) - 1,
                             ca * cb * s1 + cb * sa * sb * (c1 - 1));
  EXPECT_LT((j.col(0) - col1).norm(), 1e-12);
  EXPECT_LT((j.col(1) - col2).norm(), 1e-12);
  const double printed_a13 = -c2 * (cb * sa * s1 + ca * cb * sb * (c1 - 1)) -
                             s2 * (cb * sa * s1 - ca * cb * sb * (c1 - 1));
  EXPECT_GT(std::abs(j(0, 2) - printed_a13), 0.1);
  const double printed_a23 = c2 * (ca * cb * s1 - cb * sa * sb * (c1 - 1)) + s2 * (ca * sa * (c1 - 1) * cb * cb + sb * s1);
  EXPECT_NEAR(j(1, 2), printed_a23, 1e-12);  // A23 is right
  const double printed_a33 = c2 * ((c1 - 1) * (cb * cb + 1)) - s2 * (cb * sa * s1 - ca * cb * sb * (c1 - 1));
  EXPECT_GT(std::abs(j(2, 2) - printed_a33), 0.1);
  // What the geometry gives for that entry (Rodrigues' formula about axis 1).
  const double a13 = -s2 * (c1 + ca * ca * cb * cb * (1 - c1)) - sa * cb * c2 * s1 +
                     ca * cb * sb * c2 * (1 - c1);
  EXPECT_NEAR(j(0, 2), a13, 1e-12);
}

TEST(GhJoint, PaperChoiceReproducesMuMaxAndSingularAngle) {
  const FlexionDeterminant det = GhFlexionDeterminant(GhJointModel::WithOffsetAxis1(30 * kDeg, 45 * kDeg));
  EXPECT_NEAR(det.Amplitude(), 0.935, 0.001);  // paper: mu = 0.935
  const auto zeros = SingularFlexionAngles(det, 90 * kDeg, 180 * kDeg);
  ASSERT_EQ(zeros.size(), 1u);
  EXPECT_NEAR(zeros[0] / kDeg, 139.0, 0.5);  // paper: theta2 = 139 deg
  // Eq. 13's closed form for mu_max.
  EXPECT_NEAR(det.Amplitude(), std::sqrt(0.5 + 0.75 * 0.5), 1e-12);
}

TEST(GhJoint, EverySingularAngleInTheRangeIsFound) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  for (int trial = 0; trial < 50; ++trial) {
    const FlexionDeterminant det = GhFlexionDeterminant(GhJointModel::WithOffsetAxis1(angle(rng), angle(rng) / 2));
    const double lo = -2 * std::numbers::pi, hi = 2 * std::numbers::pi;
    const auto zeros = SingularFlexionAngles(det, lo, hi);
    int sign_changes = 0;  // dense sampling, an independent count
    const int n = 200000;
    for (int k = 0; k < n; ++k) {
      const double t0 = lo + (hi - lo) * k / n, t1 = lo + (hi - lo) * (k + 1) / n;
      if ((det.At(t0) > 0) != (det.At(t1) > 0)) ++sign_changes;
    }
    EXPECT_EQ(static_cast<int>(zeros.size()), sign_changes);
    for (double z : zeros) {
      EXPECT_NEAR(det.At(z), 0.0, 1e-12);
      EXPECT_GE(z, lo);
      EXPECT_LE(z, hi);
    }
  }
}

TEST(GhJoint, MinAndMeanAbsDeterminantMatchDenseSampling) {
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> angle(-std::numbers::pi, std::numbers::pi);
  for (int trial = 0; trial < 50; ++trial) {
    const FlexionDeterminant det = GhFlexionDeterminant(GhJointModel::WithOffsetAxis1(angle(rng), angle(rng) / 2));
    double lo = angle(rng), hi = angle(rng) + 2.0;
    if (lo > hi) std::swap(lo, hi);
    const FlexionDeterminantStats s = AbsDeterminantStats(det, lo, hi);
    const int n = 100000;  // midpoint rule; its error near the kinks of |det| is ~h^2
    double sum = 0, mn = INFINITY;
    for (int k = 0; k < n; ++k) sum += std::abs(det.At(lo + (hi - lo) * (k + 0.5) / n));
    for (int k = 0; k <= n; ++k) mn = std::min(mn, std::abs(det.At(lo + (hi - lo) * k / n)));
    EXPECT_NEAR(s.mean_abs, sum / n, 1e-7);
    EXPECT_NEAR(s.min_abs, mn, 1e-4);  // a zero lies between samples at most (hi-lo)/n away
  }
}

TEST(GhJoint, AxisOneOnAxisTwoIsSingularEverywhere) {
  const FlexionDeterminant det = GhFlexionDeterminant(GhJointModel::WithOffsetAxis1(90 * kDeg, 0.0));
  EXPECT_TRUE(det.IsIdenticallyZero());
  EXPECT_TRUE(SingularFlexionAngles(det, 0, 3).empty());
}

}  // namespace
}  // namespace rehabopt::exoskeleton
