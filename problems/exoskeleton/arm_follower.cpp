#include "problems/exoskeleton/arm_follower.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "problems/common/fast_atan2.hpp"
#include "problems/common/fast_sincos.hpp"

#if REHABOPT_HAVE_CERES
#include "problems/common/ceres_check.hpp"
#endif

namespace rehabopt::exoskeleton {
namespace {
constexpr double kQuarter = std::numbers::pi / 2;

// A D-H row's rotation, Rz(theta) Rx(twist).
Eigen::Matrix3d RowRotation(double theta, double twist) {
  return (Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(twist, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Matrix3d Frame2(const GhRows& r) { return RowRotation(r.row2_theta, r.row2_twist); }
}  // namespace

GhFrames GhFramesAt(const GhRows& r, const std::array<double, 3>& theta) {
  const Eigen::Matrix3d f2 = Frame2(r);
  const Eigen::Matrix3d f3 = f2 * RowRotation(theta[0], r.row3_twist);
  const Eigen::Matrix3d f4 = f3 * RowRotation(theta[1], -kQuarter);
  const Eigen::Matrix3d f5 = f4 * RowRotation(theta[2], kQuarter);
  return {f2.col(2), f3.col(2), f4.col(2), f5.col(2)};
}

GhJointSolver::GhJointSolver(const GhRows& r)
    : rows_(r), frame2_t_(Frame2(r).transpose()), axis1_(Frame2(r).col(2)), sin_t_(std::sin(r.row3_twist)),
      cos_t_(std::cos(r.row3_twist)) {}

GhSolution GhJointSolver::Solve(const Eigen::Vector3d& h, const Eigen::Vector3d& e, int branch) const {
  GhSolution s;
  const Eigen::Vector3d& z2 = axis1_;
  const double k = z2.dot(h);
  s.reach_margin = sin_t_ - std::abs(k);
  // Analytically sin t >= |k| at the zero posture; round-off may cross it by an ulp or two.
  const double disc = sin_t_ * sin_t_ - k * k;
  const double one_minus = 1.0 - k * k;
  if (s.reach_margin < -1e-12 || !(one_minus > 0.0)) return s;
  const double a = cos_t_ / one_minus, b = -a * k;
  const double c = -(branch >= 0 ? 1.0 : -1.0) * std::sqrt(std::max(disc, 0.0)) / one_minus;
  const Eigen::Vector3d z3 = a * z2 + b * h + c * z2.cross(h);
  // Rz(theta) Rx(t) e_z = (sin theta sin t, -cos theta sin t, cos t): theta3 from z3 in frame
  // 2. Then h and e are carried into frames 3 and 4 with the same sines and cosines: for
  // Rz(theta) Rx(t), v -> Rx(t)^T Rz(theta)^T v; z4 = (-sin theta4, cos theta4, 0) in frame
  // 3 (twist -90 deg), z5 = (sin theta5, -cos theta5, 0) in frame 4 (twist 90 deg).
  const Eigen::Vector3d v = frame2_t_ * z3;
  s.theta[0] = std::atan2(v.x(), -v.y());
  const double r3 = std::sqrt(v.x() * v.x() + v.y() * v.y());  // sin t, up to round-off (unit vectors: no hypot needed)
  const double c3 = -v.y() / r3, s3 = v.x() / r3;
  auto into_frame3 = [&](const Eigen::Vector3d& x) {
    const Eigen::Vector3d g = frame2_t_ * x;
    const double rx = c3 * g.x() + s3 * g.y(), ry = -s3 * g.x() + c3 * g.y();
    return Eigen::Vector3d(rx, cos_t_ * ry + sin_t_ * g.z(), -sin_t_ * ry + cos_t_ * g.z());
  };
  const Eigen::Vector3d w = into_frame3(h);
  s.theta[1] = std::atan2(-w.x(), w.y());
  const double r4 = std::sqrt(w.x() * w.x() + w.y() * w.y());
  const double c4 = w.y() / r4, s4 = -w.x() / r4;
  const Eigen::Vector3d e3 = into_frame3(e);
  // Into frame 4: Rz(theta4)^T, then Rx(-90 deg)^T = Rx(90 deg): (x, y, z) -> (x, -z, y).
  // u = (c4 e3.x + s4 e3.y, -e3.z, ...): theta5 = atan2(u.x, -u.y).
  s.theta[2] = std::atan2(c4 * e3.x() + s4 * e3.y(), e3.z());
  s.determinant = -c * one_minus;  // z2 . (z3 x h)
  s.ok = true;
  return s;
}

GhSolution FollowHumerus(const GhRows& r, const Eigen::Vector3d& h, const Eigen::Vector3d& e, int branch) {
  return GhJointSolver(r).Solve(h, e, branch);
}

namespace {
// The sines and cosines of the hand's three angles: forearm rotation, wrist flexion, deviation.
void HandSinCos(const ArmPosture& a, double (&sn)[3], double (&cs)[3]) {
  const double angles[3] = {a.forearm_rotation, a.wrist_flexion, a.wrist_deviation};
  for (int k = 0; k < 3; ++k) FastSinCos(angles[k], sn[k], cs[k]);
}
}  // namespace

Eigen::Matrix3d HandRotation(const ArmPosture& a) {
  // Ry(p) Rx(f) Rz(d) in closed form.
  double sines[3], cosines[3];
  HandSinCos(a, sines, cosines);
  const double sp = sines[0], cp = cosines[0], sf = sines[1], cf = cosines[1], sd = sines[2], cd = cosines[2];
  const Eigen::Vector3d c0(cp, 0, -sp), c1(sp * sf, cf, cp * sf), c2(sp * cf, -sf, cp * cf);  // Ry(p) Rx(f)
  Eigen::Matrix3d r;
  r.col(0) = cd * c0 + sd * c1;
  r.col(1) = cd * c1 - sd * c0;
  r.col(2) = c2;
  return r;
}

void SetHandAngles(const Eigen::Matrix3d& r, ArmPosture& a) {
  // Ry(p) Rx(f) Rz(d): column 2 is (sin p cos f, -sin f, cos p cos f), row 1 (cos f sin d, cos f cos d, -sin f).
  a.wrist_flexion = std::asin(std::clamp(-r(1, 2), -1.0, 1.0));
  a.forearm_rotation = std::atan2(r(0, 2), r(2, 2));
  a.wrist_deviation = std::atan2(r(1, 0), r(1, 1));
}

WristSolver::WristSolver(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c)
    : a_(a.normalized()), b_(b.normalized()), c_(c.normalized()), ab_(a_.cross(b_)), bc_cross_(b_.cross(c_)),
      cab_(a_.dot(b_)), bc_(b_.dot(c_)), ac_(a_.dot(c_)), det_(c_.dot(ab_)), ab_bc_(ab_.dot(bc_cross_)),
      inv_ab_norm2_(1 / ab_.squaredNorm()), inv_off_c_(1 / (1 - bc_ * bc_)),
      w_from_z_(ab_.squaredNorm() / bc_cross_.squaredNorm()), branch_(det_ >= 0 ? 1.0 : -1.0) {}

WristSolution WristSolver::Solve(const Eigen::Matrix3d& r) const { return Solve(r * c_, r.transpose() * a_); }

WristSolution WristSolver::Solve(const ArmPosture& hand) const {
  // HandRotation's R = Ry(p) Rx(f) Rz(d) applied to c and R^T to a, one turn at a time.
  double sn[3], cs[3];
  HandSinCos(hand, sn, cs);
  const double c1 = cs[2] * c_.x() - sn[2] * c_.y(), c2 = sn[2] * c_.x() + cs[2] * c_.y();     // Rz(d) c
  const double c3 = cs[1] * c2 - sn[1] * c_.z(), c4 = sn[1] * c2 + cs[1] * c_.z();            // Rx(f)
  const Eigen::Vector3d q(cs[0] * c1 + sn[0] * c4, c3, cs[0] * c4 - sn[0] * c1);             // Ry(p)
  const double a1 = cs[0] * a_.x() - sn[0] * a_.z(), a2 = sn[0] * a_.x() + cs[0] * a_.z();     // Ry(-p) a
  const double a3 = cs[1] * a_.y() + sn[1] * a2, a4 = cs[1] * a2 - sn[1] * a_.y();            // Rx(-f)
  const Eigen::Vector3d m(cs[2] * a1 + sn[2] * a3, cs[2] * a3 - sn[2] * a1, a4);             // Rz(-d)
  return Solve(q, m);
}

WristSolution WristSolver::Solve(const Eigen::Vector3d& q, const Eigen::Vector3d& m) const {
  WristSolution s;
  const double u = a_.dot(q);  // = c . m
  const double x = (u - cab_ * bc_) * inv_ab_norm2_, y = (bc_ - cab_ * u) * inv_ab_norm2_;
  const double g2 = (1 - x * x - y * y - 2 * x * y * cab_) * inv_ab_norm2_;
  if (g2 < -1e-12) return s;
  const double g = branch_ * std::sqrt(std::max(g2, 0.0));
  // z = x a + y b + g (a x b). The same from the hand's side: R^T a = exp(-c th) exp(-b t10) a,
  // so w = exp(-b t10) a has b.w = a.b, c.w = u and |w| = 1: w = xw b + yw c + gw (b x c),
  // where w . (b x c) = z . (a x b) (both are det[a, b, z]) gives gw from g. Both
  // intermediates at once keep the three angles apart.
  const double xw = (cab_ - bc_ * u) * inv_off_c_, yw = (u - bc_ * cab_) * inv_off_c_, gw = g * w_from_z_;
  // Each angle turns a vector into another about an axis: z into q about a (both have a . q
  // = u along a), c into z about b (both b . c), m into w about c (both u). Taken square to
  // the axis k, v and v' of component h along it have sine k . (v x v') and cosine v . v' -
  // h^2 (times their length squared, which atan2 does not need); with z and w written out,
  // each is a few products of q's and m's components along a, b and the crosses.
  const double qb = b_.dot(q), qab = ab_.dot(q), mb = b_.dot(m), mbc = bc_cross_.dot(m);
  const double sines[3] = {y * qab + g * (cab_ * u - qb), x * det_ + g * ab_bc_, xw * mbc + gw * (bc_ * u - mb)};
  const double cosines[3] = {x * u + y * qb + g * qab - u * u, x * ac_ + y * bc_ + g * det_ - bc_ * bc_,
                             xw * mb + yw * u + gw * mbc - u * u};
  for (int k = 0; k < 3; ++k) s.theta[k] = FastAtan2(sines[k], cosines[k]);  // t9, t10, th
  s.determinant = g / inv_ab_norm2_;  // det[a, b, z], which the turn about a leaves
  s.ok = true;
  return s;
}

Eigen::Matrix3d HandFrame(const ArmDimensions& dims, const ArmJoints& q, double handle) {
  ArmPose pose, zero;
  ArmForwardKinematics(dims, q, pose);
  ArmForwardKinematics(dims, ArmJointZeros(dims), zero);
  const Eigen::Vector3d axis = zero.handle.linear().transpose() * HandleAxisAtZero(dims);  // in frame 11
  return pose.handle.linear() * Eigen::AngleAxisd(handle, axis).toRotationMatrix();
}

namespace {
WristSolver WristOf(const ArmDimensions& dims) {
  ArmPose zero;
  ArmForwardKinematics(dims, ArmJointZeros(dims), zero);
  return WristSolver(zero.axes[5], zero.axes[6], HandleAxisAtZero(dims));
}
}  // namespace

ArmFollower::ArmFollower(const ArmDimensions& dims, const GirdleRhythm& rhythm, double human_clavicle)
    : dims_(dims),
      girdle_{dims.clavicle, dims.link_angle, 0.0, rhythm},  // the cuff's own position does not enter the girdle
      gh_(GhRowsFor(dims.gh_alpha, dims.gh_beta)),
      zero_(ArmJointZeros(dims)),
      branch_(GhAssemblyBranch(dims)),
      folded_twist_(std::min(gh_.twist(), std::numbers::pi - gh_.twist())),
      human_(girdle_),
      wrist_(WristOf(dims)) {
  if (!std::isnan(human_clavicle)) human_.clavicle = human_clavicle;
}

PostureFollow ArmFollower::Follow(const ArmPosture& a) const {
  PostureFollow f;
  Eigen::Vector3d up, elbow;  // the humerus frame's y (up the arm) and z (the elbow's axis) columns
  HumerusUpAndElbow(a, up, elbow);
  // Frame 1 = the base turned by Rx(-90 deg): (x, y, z)_base = (x, -z, y)_1.
  const Eigen::Vector3d up1(up.x(), -up.z(), up.y()), elbow1(elbow.x(), -elbow.z(), elbow.y());
  const GhSolution gh = gh_.Solve(up1, elbow1, branch_);
  f.reachable = gh.ok;
  // Frame 0 of the shoulder chain: x lateral, y anterior, z up.
  // The person's GH centre, moved from the rest position both GH centres share.
  const GirdleSliders g = SolveGirdleSliders(girdle_, PersonGhCentre(a.elevation), Eigen::Vector3d(up.z(), up.x(), up.y()));
  f.open = g.why;
  f.q = {g.theta2, gh.theta[0], gh.theta[1], gh.theta[2], a.elbow_flexion, zero_[5], zero_[6]};
  f.wrist_determinant = wrist_.ZeroDeterminant();
  if (a.MovesWrist()) FollowWrist(a, f);  // else the hand is at its zero, and so are the wrist and the handle
  constexpr double kPi = std::numbers::pi;
  for (int j = 0; j < kShoulderAndElbowJoints; ++j) {
    double d = f.q[j] - zero_[j];  // both in [-pi, pi] (the elbow's: a target within its bounds)
    d = d > kPi ? d - 2 * kPi : (d <= -kPi ? d + 2 * kPi : d);
    f.anatomical[j] = std::abs(d) <= kPi ? d : std::remainder(d, 2 * kPi);
  }
  f.p1 = g.d1, f.p2 = g.d2;
  f.gh_determinant = gh.determinant;
  // The humerus at angle acos(k) = 90 deg - asin(k) from axis 1; singular where |k| = sin t,
  // at 90 deg -+ t: the distance is | t - |asin k| | with t folded into [0, 90] deg.
  const double k = std::clamp(gh_.axis1().dot(up1), -1.0, 1.0);
  f.singularity_distance = std::abs(folded_twist_ - std::abs(std::asin(k)));
  return f;
}

Eigen::Vector3d ArmFollower::PersonGhCentre(double elevation) const {
  return human_.clavicle == girdle_.clavicle
             ? HumanGhCentre(girdle_, elevation)
             : Eigen::Vector3d(HumanGhCentre(human_, elevation) + Eigen::Vector3d(girdle_.clavicle - human_.clavicle, 0, 0));
}

void ArmFollower::FollowWrist(const ArmPosture& a, PostureFollow& f) const {
  const WristSolution w = wrist_.Solve(a);
  f.wrist_reachable = w.ok;
  f.q[5] = zero_[5] + w.theta[0], f.q[6] = zero_[6] + w.theta[1];  // the wrist's zero is 0 (ArmJointZeros)
  f.anatomical[5] = w.theta[0], f.anatomical[6] = w.theta[1];
  f.handle = w.theta[2], f.wrist_determinant = w.determinant;
}

SingularSetApproach ArmFollower::NearestSingularDirection(const std::array<double, 2>& planes,
                                                           const std::array<double, 2>& elevations) const {
  constexpr double kPi = std::numbers::pi;
  // Axis 1 in the base frame ((x, y, z)_base = (x, z, -y)_1); the humerus direction of
  // (p, e) is (-sin e sin p, cos e, -sin e cos p), so its cosine to axis 1 is
  // c(p, e) = -sin e (a_x sin p + a_z cos p) + a_y cos e.
  const Eigen::Vector3d a(gh_.axis1().x(), gh_.axis1().z(), -gh_.axis1().y());
  auto cosine = [&](double p, double e) {
    return std::clamp(-std::sin(e) * (a.x() * std::sin(p) + a.z() * std::cos(p)) + a.y() * std::cos(e), -1.0, 1.0);
  };
  // The angle of |asin c| from the folded twist: the distance to the singular set.
  auto distance = [&](double c) { return std::abs(folded_twist_ - std::abs(std::asin(c))); };
  std::vector<std::array<double, 2>> candidates;
  auto add_plane = [&](double p) {  // p and its turns within the planes
    for (int k = -2; k <= 2; ++k) {
      const double q = p + 2 * kPi * k;
      if (q >= planes[0] && q <= planes[1]) candidates.push_back({q, NAN});
    }
  };
  for (const double p : planes) {
    for (const double e : elevations) candidates.push_back({p, e});
    // Along the edge at plane p, c = A sin e + B cos e is stationary where tan e = A / B.
    const double A = -(a.x() * std::sin(p) + a.z() * std::cos(p)), B = a.y();
    for (int k = -1; k <= 2; ++k) {
      const double e = std::atan2(A, B) + kPi * k;
      if (e >= elevations[0] && e <= elevations[1]) candidates.push_back({p, e});
    }
  }
  // Along an edge at elevation e, c is stationary where a_x cos p = a_z sin p.
  const std::size_t before = candidates.size();
  add_plane(std::atan2(a.x(), a.z()));
  add_plane(std::atan2(a.x(), a.z()) + kPi);
  for (std::size_t i = before, end = candidates.size(); i < end; ++i) {
    candidates[i][1] = elevations[0];
    candidates.push_back({candidates[i][0], elevations[1]});
  }
  // +-axis 1 itself, if the range holds it: c = +-1 there.
  for (const double sign : {1.0, -1.0}) {
    const double e = std::acos(std::clamp(sign * a.y(), -1.0, 1.0));
    if (e < elevations[0] || e > elevations[1]) continue;
    const std::size_t first = candidates.size();
    add_plane(std::atan2(-sign * a.x(), -sign * a.z()));
    for (std::size_t i = first; i < candidates.size(); ++i) candidates[i][1] = e;
  }
  std::array<double, 2> low = candidates[0], high = candidates[0];
  double c_low = cosine(low[0], low[1]), c_high = c_low;
  for (const auto& x : candidates) {
    const double c = cosine(x[0], x[1]);
    if (c < c_low) c_low = c, low = x;
    if (c > c_high) c_high = c, high = x;
  }
  // |asin c| takes every value between its least (0 if c changes sign) and its largest.
  const double g_high = std::max(std::abs(std::asin(c_low)), std::abs(std::asin(c_high)));
  const double g_low = c_low <= 0 && c_high >= 0 ? 0.0 : std::min(std::abs(std::asin(c_low)), std::abs(std::asin(c_high)));
  SingularSetApproach out;
  if (folded_twist_ > g_high || folded_twist_ < g_low) {
    const std::array<double, 2>& at = distance(c_low) < distance(c_high) ? low : high;
    out.distance = std::min(distance(c_low), distance(c_high));
    out.plane_of_elevation = at[0], out.elevation = at[1];
    return out;
  }
  // It crosses: along the segment from the least to the largest cosine, c passes +-sin t;
  // bisect on the side that does (the range is a box, so the segment lies in it).
  const double s = std::sin(folded_twist_);
  const double target = c_high >= s ? s : -s;
  std::array<double, 2> from = low, to = high;  // c(from) < target <= c(to)
  if (cosine(from[0], from[1]) >= target) return {0, from[0], from[1]};
  for (int i = 0; i < 60; ++i) {
    const std::array<double, 2> mid{0.5 * (from[0] + to[0]), 0.5 * (from[1] + to[1])};
    (cosine(mid[0], mid[1]) < target ? from : to) = mid;
  }
  return {0, to[0], to[1]};
}

#if REHABOPT_HAVE_CERES
namespace {
struct AxisResiduals {
  const GhRows& rows;
  const Eigen::Vector3d &h, &e;
  bool operator()(const double* x, double* res) const {
    const GhFrames f = GhFramesAt(rows, {x[0], x[1], x[2]});
    for (int i = 0; i < 3; ++i) res[i] = f.humerus[i] - h[i], res[3 + i] = f.elbow_axis[i] - e[i];
    return true;
  }
};
}  // namespace

GhSolution FollowHumerusNumerically(const GhRows& rows, const Eigen::Vector3d& h, const Eigen::Vector3d& e,
                                    const std::array<double, 3>& start) {
  std::array<double, 3> x = start;
  ceres::Problem problem;
  problem.AddResidualBlock(new ceres::NumericDiffCostFunction<AxisResiduals, ceres::CENTRAL, 6, 3>(
                               new AxisResiduals{rows, h, e}),
                           nullptr, x.data());
  ceres::Solver::Summary summary;
  ceres::Solve(TightCeresOptions(), &problem, &summary);
  GhSolution s;
  for (int i = 0; i < 3; ++i) s.theta[i] = std::remainder(x[i], 2 * std::numbers::pi);
  const GhFrames f = GhFramesAt(rows, s.theta);
  s.determinant = f.axis1.dot(f.axis2.cross(f.humerus));
  s.ok = summary.IsSolutionUsable() && (f.humerus - h).norm() < 1e-9 && (f.elbow_axis - e).norm() < 1e-9;
  return s;
}
namespace {
struct HandResiduals {
  const ArmDimensions& dims;
  const Eigen::Matrix3d& target;  // the hand frame to reach
  bool operator()(const double* x, double* res) const {
    ArmJoints q = ArmJointZeros(dims);
    q[5] += x[0], q[6] += x[1];
    const Eigen::Matrix3d h = HandFrame(dims, q, x[2]);
    for (int i = 0; i < 9; ++i) res[i] = h(i % 3, i / 3) - target(i % 3, i / 3);
    return true;
  }
};
}  // namespace

WristSolution FollowWristNumerically(const ArmDimensions& dims, const Eigen::Matrix3d& r, const std::array<double, 3>& start) {
  // At the zero posture the forearm frame is the base frame: the hand frame to reach is
  // R times the zero posture's.
  const Eigen::Matrix3d target = r * HandFrame(dims, ArmJointZeros(dims), 0.0);
  std::array<double, 3> x = start;
  ceres::Problem problem;
  problem.AddResidualBlock(new ceres::NumericDiffCostFunction<HandResiduals, ceres::CENTRAL, 9, 3>(
                               new HandResiduals{dims, target}),
                           nullptr, x.data());
  ceres::Solver::Summary summary;
  ceres::Solve(TightCeresOptions(), &problem, &summary);
  WristSolution s;
  for (int i = 0; i < 3; ++i) s.theta[i] = std::remainder(x[i], 2 * std::numbers::pi);
  ArmJoints q = ArmJointZeros(dims);
  q[5] += s.theta[0], q[6] += s.theta[1];
  s.ok = summary.IsSolutionUsable() && (HandFrame(dims, q, s.theta[2]) - target).norm() < 1e-9;
  return s;
}
#else
WristSolution FollowWristNumerically(const ArmDimensions&, const Eigen::Matrix3d&, const std::array<double, 3>&) {
  throw std::runtime_error("the numeric wrist solve needs the Ceres build (-DREHABOPT_WITH_CERES=ON)");
}
GhSolution FollowHumerusNumerically(const GhRows&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                                    const std::array<double, 3>&) {
  throw std::runtime_error("the numeric GH solve needs the Ceres build (-DREHABOPT_WITH_CERES=ON)");
}
#endif

}  // namespace rehabopt::exoskeleton
