#include "problems/exoskeleton/shoulder_chain.hpp"

#include <array>
#include <cmath>
#include <numbers>

#include "problems/common/dh.hpp"
#include "problems/common/fast_sincos.hpp"

#if REHABOPT_HAVE_CERES
#include "problems/common/ceres_check.hpp"
#endif
#include <stdexcept>

namespace rehabopt::exoskeleton {
namespace {
constexpr double kPi = std::numbers::pi;

Eigen::Matrix3d Rz(double t) { return Eigen::AngleAxisd(t, Eigen::Vector3d::UnitZ()).toRotationMatrix(); }
Eigen::Matrix3d Ry(double t) { return Eigen::AngleAxisd(t, Eigen::Vector3d::UnitY()).toRotationMatrix(); }

Eigen::Matrix3d HumerusRotation(const HumanPose& h) { return Rz(h.alpha) * Ry(-h.phi) * Rz(h.gamma); }

// Frame 1 in frame 0 (0_sT s_1T with d1 = 0): origin at the SC joint, turned by Rz(90 deg).
Eigen::Matrix3d R01() { return Rz(kPi / 2); }

// The constant rotation from frame 2' (= frame 1's axes) to frame 2: Table 1 row 2.
Eigen::Matrix3d R12() { return DhTransform({-kPi / 2, 0, 0, kPi / 2}, 0.0).linear(); }

Eigen::Vector3d ExoGhCentre(const ShoulderChain& c, const ChainUnknowns& x) {
  const double u = c.link_angle + x.theta2;
  return Eigen::Vector3d(x.d1, 0, 0) + R01() * Eigen::Vector3d(-c.clavicle * std::cos(u), -c.clavicle * std::sin(u), 0);
}

Eigen::Isometry3d ExoFrame5(const ShoulderChain& c, const ChainUnknowns& x) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  t.linear() = R01() * R12();
  t.translation() = ExoGhCentre(c, x);
  return t * DhTransform({0, 0, 0, kPi / 2}, x.theta3) * DhTransform({0, 0, 0, -kPi / 2}, x.theta4) *
         DhTransform({0, -c.cuff, 0, 0}, x.theta5);
}

}  // namespace

Eigen::Vector3d HumanGhCentre(const ShoulderChain& c, double phi) {
  // Rz(p) Ry(-e) x = (cos p cos e, sin p cos e, sin e).
  double sp, cp, se, ce;
  FastSinCos(c.rhythm.Protraction(phi), sp, cp);
  FastSinCos(c.rhythm.Elevation(phi), se, ce);
  return c.clavicle * Eigen::Vector3d(cp * ce, sp * ce, se);
}

Eigen::Matrix<double, 6, 1> ShoulderChainResiduals(const ShoulderChain& c, const HumanPose& h, const ChainUnknowns& x) {
  const Eigen::Isometry3d t5 = ExoFrame5(c, x);
  const Eigen::Matrix3d r6 = HumerusRotation(h);
  const Eigen::Vector3d p6 = HumanGhCentre(c, h.phi) + r6 * Eigen::Vector3d(0, 0, -c.cuff - x.d2);
  const Eigen::Vector3d n6 = r6.col(0), o6 = r6.col(1);
  const Eigen::Vector3d o5 = t5.linear().col(1), a5 = t5.linear().col(2);
  Eigen::Matrix<double, 6, 1> r;
  r << t5.translation() - p6, a5.dot(n6), a5.dot(o6), o5.dot(n6);
  return r;
}

ChainSolution SolveShoulderChain(const ShoulderChain& c, const HumanPose& h, double theta2_near) {
  ChainSolution s;
  // Orientation: R01 R12 Rz(t3) Rx(90) Rz(t4) Rx(-90) Rz(t5) = R_h, and the middle is
  // Ry(-t4): so Rz(t3) Ry(-t4) Rz(t5) = M, a ZYZ decomposition with -t4 in [0, pi].
  const Eigen::Matrix3d m = (R01() * R12()).transpose() * HumerusRotation(h);
  const double t4 = -std::acos(std::clamp(m(2, 2), -1.0, 1.0));
  if (std::abs(std::sin(t4)) < 1e-9) {
    s.why = "the GH joint is singular here (theta4 = 0): theta3 and theta5 are not unique";
    return s;
  }
  // With b = -t4 > 0: M(0,2) = cos t3 sin b, M(1,2) = sin t3 sin b, M(2,0) = -sin b cos t5,
  // M(2,1) = sin b sin t5.
  s.x.theta4 = t4;
  s.x.theta3 = std::atan2(m(1, 2), m(0, 2));
  s.x.theta5 = std::atan2(m(2, 1), -m(2, 0));
  // Position: GH_exo = GH_h - d2 z_h (the cuff frames coincide, Eq. 7).
  const GirdleSliders g = SolveGirdleSliders(c, HumanGhCentre(c, h.phi), HumerusRotation(h).col(2), theta2_near);
  if (g.why) {
    s.why = g.why;
    return s;
  }
  s.x.theta2 = g.theta2, s.x.d1 = g.d1, s.x.d2 = g.d2;
  s.ok = true;
  return s;
}

GirdleSliders SolveGirdleSliders(const ShoulderChain& c, const Eigen::Vector3d& gh, const Eigen::Vector3d& z,
                                 double theta2_near) {
  GirdleSliders g;
  // The exoskeleton's GH centre stays in the horizontal plane z = 0: P2 takes up the
  // person's rise along the humerus, which it cannot do with the arm horizontal -- unless
  // there is no rise to take up (the girdle still, or below the rhythm's start).
  if (std::abs(z.z()) < 1e-6 && gh.z() != 0.0) {
    g.why = "the upper arm is horizontal: slider P2 cannot take up the GH centre's vertical motion";
    return g;
  }
  g.d2 = gh.z() == 0.0 ? 0.0 : gh.z() / z.z();
  const Eigen::Vector3d target = gh - g.d2 * z;
  if (c.clavicle == 0.0 && target.y() == 0.0) {  // no link and nothing to take up: any theta2
    g.theta2 = theta2_near, g.d1 = target.x();
    return g;
  }
  // R01 (-l cos u, -l sin u, 0) = (l sin u, -l cos u, 0): the y equation gives cos u.
  const double cu = -target.y() / c.clavicle;
  if (!(std::abs(cu) <= 1.0)) {
    g.why = "the parallelogram cannot reach the GH centre's anterior position";
    return g;
  }
  // The two branches u = +-acos(cu); keep the one whose theta2 is nearer theta2_near.
  const double u1 = std::acos(cu), u2 = -u1;
  const double t2a = u1 - c.link_angle, t2b = u2 - c.link_angle;
  // |t - near| modulo 2 pi, in [0, pi]; a few steps for the angles met here (each within
  // a turn or two), no library call.
  auto dist = [&](double t) {
    double d = std::abs(t - theta2_near);
    if (d > 8 * kPi) d = std::fmod(d, 2 * kPi);  // a far-off theta2_near: bound the loop
    while (d > kPi) d = std::abs(d - 2 * kPi);
    return d;
  };
  const bool first = dist(t2a) <= dist(t2b);
  g.theta2 = first ? t2a : t2b;
  // sin(g + theta2) = sin(+-acos cu) = +-sqrt(1 - cu^2).
  g.d1 = target.x() - c.clavicle * (first ? 1.0 : -1.0) * std::sqrt(1.0 - cu * cu);
  return g;
}

#if REHABOPT_HAVE_CERES
namespace {
struct Eq7Residuals {
  const ShoulderChain& chain;
  const HumanPose& human;
  bool operator()(const double* x, double* r) const {
    const Eigen::Matrix<double, 6, 1> v = ShoulderChainResiduals(chain, human, {x[0], x[1], x[2], x[3], x[4], x[5]});
    for (int i = 0; i < 6; ++i) r[i] = v[i];
    return true;
  }
};
}  // namespace

ChainSolution SolveShoulderChainNumerically(const ShoulderChain& c, const HumanPose& h, const ChainUnknowns& start) {
  std::array<double, 6> x{start.theta2, start.theta3, start.theta4, start.theta5, start.d1, start.d2};
  ceres::Problem problem;
  problem.AddResidualBlock(
      new ceres::NumericDiffCostFunction<Eq7Residuals, ceres::CENTRAL, 6, 6>(new Eq7Residuals{c, h}), nullptr, x.data());
  ceres::Solver::Summary summary;
  ceres::Solve(TightCeresOptions(), &problem, &summary);
  ChainSolution s;
  s.x = {x[0], x[1], x[2], x[3], x[4], x[5]};
  s.ok = summary.IsSolutionUsable() && ShoulderChainResiduals(c, h, s.x).norm() < 1e-9;
  if (!s.ok) s.why = "Ceres: " + summary.message;
  return s;
}
#else
ChainSolution SolveShoulderChainNumerically(const ShoulderChain&, const HumanPose&, const ChainUnknowns&) {
  throw std::runtime_error("the numeric shoulder-chain solve needs the Ceres build (-DREHABOPT_WITH_CERES=ON)");
}
#endif

std::array<double, 3> PrintedEquation8(const HumanPose& h) {
  const double ca = std::cos(h.alpha), sa = std::sin(h.alpha), cp = std::cos(h.phi), sp = std::sin(h.phi);
  const double cg = std::cos(h.gamma), sg = std::sin(h.gamma);
  return {-std::atan(cp / (ca * sp)), -std::acos(sa * sp), -std::atan((ca * cg - sa * cp * sg) / (ca * sg + sa * cp * cg))};
}

}  // namespace rehabopt::exoskeleton
