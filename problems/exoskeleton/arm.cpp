#include "problems/exoskeleton/arm.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <string>
#include <tuple>

#include "problems/common/avx2_clone.hpp"
#include "problems/common/dh.hpp"
#include "problems/common/fast_sincos.hpp"
#include "problems/exoskeleton/arm_follower.hpp"

namespace rehabopt::exoskeleton {

const std::vector<ParameterSpec>& ArmParameters() {
  constexpr double pi = std::numbers::pi;
  static const std::vector<ParameterSpec> list{{"base_height", Quantity::kLength, 0.0, 2.0, "l1 + d1: row 1's d"},
      {"shoulder_offset", Quantity::kLength, 0.0, 2.0, "0.5 l3 + l5: row 1's a"},
      {"clavicle", Quantity::kLength, 0.0, 1.0, "l_sg: the parallelogram's link"},
      {"link_angle", Quantity::kAngle, -pi, pi, "g: the link's angle to the sagittal axis"},
      {"gh_height", Quantity::kLength, -1.0, 1.0, "Eq. 15's z: l4 + (0.5 l3 + l5) tan(beta) / cos(alpha)"},
      {"upper_arm", Quantity::kLength, 0.05, 1.0, "l6"},
      {"forearm", Quantity::kLength, 0.05, 1.0, "l7"},
      {"elbow_offset", Quantity::kLength, 0.0, 0.5, "l9"},
      {"forearm_slider", Quantity::kLength, -0.5, 0.5, "d2, a passive slider, locked"},
      {"handle", Quantity::kLength, -0.5, 0.5,
       "d3: wrist centre to the handle frame 11 along z10 (negative: towards the hand, as rows 5 and 8 go down "
       "the arm with negative d)"},
      {"alpha", Quantity::kAngle, -pi, pi, "azimuth of the GH joint's axis-1 offset (Fig. 4b): sets Table 2's rows 2 and 3"},
      {"beta", Quantity::kAngle, -pi / 2, pi / 2, "elevation of the GH joint's axis-1 offset (Fig. 4b)"}};
  static const std::vector<ParameterSpec> with_stops = [] {
    std::vector<ParameterSpec> all = list;
    all[10].default_value = ArmDimensions{}.gh_alpha;
    all[11].default_value = ArmDimensions{}.gh_beta;
    for (const AnatomicalJoint& j : ArmJointTable()) {
      for (const bool upper : {false, true}) {
        ParameterSpec stop{std::string(j.name) + (upper ? "_upper" : "_lower"), Quantity::kAngle, -pi, pi,
                           std::string("the ") + (upper ? "upper" : "lower") + " stop of " + j.name +
                               " (anatomical angle; Table 3's by default)"};
        stop.default_value = upper ? j.upper : j.lower;
        all.push_back(std::move(stop));
      }
    }
    const ArmDimensions defaults;
    for (const auto& [name, what, value] :
         {std::tuple{"p1_lower", "P1's (lateral slider's) travel from rest, least", defaults.p1_lower},
          std::tuple{"p1_upper", "P1's travel from rest, most", defaults.p1_upper},
          std::tuple{"p2_lower", "P2's (upper-arm cuff slider's) travel from rest, least", defaults.p2_lower},
          std::tuple{"p2_upper", "P2's travel from rest, most", defaults.p2_upper}}) {
      ParameterSpec stroke{name, Quantity::kLength, -0.5, 0.5,
                           std::string(what) + " (the paper prints none: +-50 mm by default)"};
      stroke.default_value = value;
      all.push_back(std::move(stroke));
    }
    for (const auto& [name, link, value] : {std::tuple{"upper_arm_adjustment", "upper_arm", defaults.upper_arm_adjustment},
                                            std::tuple{"forearm_adjustment", "forearm", defaults.forearm_adjustment}}) {
      ParameterSpec adjust{name, Quantity::kLength, 0.0, 0.3,
                           std::string("how far the telescoping ") + link +
                               " link adjusts either side of its length to fit a person (the paper prints none: "
                               "+-30 mm by default)"};
      adjust.default_value = value;
      all.push_back(std::move(adjust));
    }
    for (const auto& [name, what, value] :
         {std::tuple{"handle_axis_azimuth", "the handle joint's axis at the zero posture, turned from anterior (across the palm) towards lateral", defaults.handle_axis_azimuth},
          std::tuple{"handle_axis_elevation", "the handle joint's axis turned from there towards the forearm (up)", defaults.handle_axis_elevation},
          std::tuple{"handle_joint_lower", "the handle joint's least turn", defaults.handle_joint_lower},
          std::tuple{"handle_joint_upper", "the handle joint's most turn", defaults.handle_joint_upper}}) {
      ParameterSpec handle{name, Quantity::kAngle, -pi, pi,
                           std::string(what) + " (hand_connection = \"handle\"; the paper has no such joint: across the "
                                               "palm, +-90 deg by default)"};
      handle.default_value = value;
      all.push_back(std::move(handle));
    }
    return all;
  }();
  return with_stops;
}

namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr std::size_t kFirstStop = 12;  // the stops follow the dimensions and (alpha, beta), lower then upper per joint
constexpr std::size_t kFirstStroke = kFirstStop + 2 * kArmJoints;  // then P1's and P2's travel, the links' adjustment
constexpr std::size_t kFirstHandle = kFirstStroke + 6;  // then the handle joint's axis and range
}  // namespace

Eigen::Vector3d HandleAxisAtZero(const ArmDimensions& d) {
  const double ce = std::cos(d.handle_axis_elevation);
  return {ce * std::cos(d.handle_axis_azimuth), std::sin(d.handle_axis_elevation), ce * std::sin(d.handle_axis_azimuth)};
}

ArmDimensions ArmFrom(std::span<const double> p) {
  CheckParameterCount(p, ArmParameters().size(), "exoskeleton.arm");
  ArmDimensions d;
  d.base_height = p[0], d.shoulder_offset = p[1], d.clavicle = p[2], d.link_angle = p[3], d.gh_height = p[4];
  d.upper_arm = p[5], d.forearm = p[6], d.elbow_offset = p[7], d.forearm_slider = p[8], d.handle = p[9];
  d.gh_alpha = p[10], d.gh_beta = p[11];
  if (std::abs(std::sin(GhRowsFor(d.gh_alpha, d.gh_beta).row3_twist)) < 1e-9) {
    char text[200];
    std::snprintf(text, sizeof text,
                  "alpha = %g deg, beta = %g deg put the GH joint's axis 1 along axis 2 (sin alpha cos beta = +-1): "
                  "the joint loses a degree of freedom",
                  d.gh_alpha / kDeg, d.gh_beta / kDeg);
    throw std::invalid_argument(text);
  }
  for (int j = 0; j < kArmJoints; ++j) {
    d.stop_lower[j] = p[kFirstStop + 2 * j];
    d.stop_upper[j] = p[kFirstStop + 2 * j + 1];
    if (!(d.stop_lower[j] <= d.stop_upper[j])) {
      const std::string name = ArmJointTable()[j].name;
      char text[160];
      std::snprintf(text, sizeof text, "_lower_deg = %g is above %s_upper_deg = %g", d.stop_lower[j] / kDeg,
                    name.c_str(), d.stop_upper[j] / kDeg);
      throw std::invalid_argument(name + text + ": a joint's lower stop must not exceed its upper one");
    }
  }
  d.p1_lower = p[kFirstStroke], d.p1_upper = p[kFirstStroke + 1];
  d.p2_lower = p[kFirstStroke + 2], d.p2_upper = p[kFirstStroke + 3];
  d.upper_arm_adjustment = p[kFirstStroke + 4], d.forearm_adjustment = p[kFirstStroke + 5];
  for (const auto& [slider, lower, upper] : {std::tuple{"p1", d.p1_lower, d.p1_upper}, std::tuple{"p2", d.p2_lower, d.p2_upper}}) {
    if (!(lower <= upper)) {
      char text[200];
      std::snprintf(text, sizeof text, "%s_lower_mm = %g is above %s_upper_mm = %g: a slider's lower travel must not exceed its upper one",
                    slider, lower * 1e3, slider, upper * 1e3);
      throw std::invalid_argument(text);
    }
  }
  d.handle_axis_azimuth = p[kFirstHandle], d.handle_axis_elevation = p[kFirstHandle + 1];
  d.handle_joint_lower = p[kFirstHandle + 2], d.handle_joint_upper = p[kFirstHandle + 3];
  if (!(d.handle_joint_lower <= d.handle_joint_upper)) {
    char text[200];
    std::snprintf(text, sizeof text, "handle_joint_lower_deg = %g is above handle_joint_upper_deg = %g: the handle joint's "
                  "lower stop must not exceed its upper one", d.handle_joint_lower / kDeg, d.handle_joint_upper / kDeg);
    throw std::invalid_argument(text);
  }
  // At the zero posture theta9 turns about the lateral axis and theta10 about the forearm's
  // (tested), so the handle adds a rotation only with an anterior component.
  if (std::abs(HandleAxisAtZero(d).x()) < 1e-6) {
    char text[240];
    std::snprintf(text, sizeof text, "handle_axis_azimuth_deg = %g, handle_axis_elevation_deg = %g put the handle joint's "
                  "axis in the plane of the wrist's two (lateral and along the forearm): the hand gains no rotation",
                  d.handle_axis_azimuth / kDeg, d.handle_axis_elevation / kDeg);
    throw std::invalid_argument(text);
  }
  return d;
}

const std::array<AnatomicalJoint, kArmJoints>& ArmJointTable() {
  // Table 3's mechanism column, assigned by the motion each joint drives. The wrist's two
  // joints take flexion/extension then adduction/abduction: the trajectory end (theta6 =
  // 30 deg) lies in the flexion range (-40..40) and outside the abduction range (-40..20).
  static const std::array<AnatomicalJoint, kArmJoints> table{{
      {"girdle_protraction", -30 * kDeg, 15 * kDeg},
      {"shoulder_abduction", -30 * kDeg, 120 * kDeg},
      {"shoulder_flexion", -45 * kDeg, 120 * kDeg},
      {"shoulder_rotation", -60 * kDeg, 75 * kDeg},
      {"elbow_flexion", 0.0, 130 * kDeg},
      {"wrist_flexion", -40 * kDeg, 40 * kDeg},
      {"wrist_abduction", -40 * kDeg, 20 * kDeg},
  }};
  return table;
}

GhRows GhRowsFor(double alpha, double beta) {
  return {alpha - 90 * kDeg, 90 * kDeg + beta, std::acos(std::clamp(std::sin(alpha) * std::cos(beta), -1.0, 1.0))};
}

int GhAssemblyBranch(const ArmDimensions& d) {
  return std::cos(d.gh_alpha) * std::cos(d.gh_beta) >= 0 ? +1 : -1;
}

ArmJoints ArmJointZeros(const ArmDimensions& d) {
  // Fig. 4's zero: the humerus up frame 1's z, the elbow axis along its -y (axis 2's).
  const GhSolution gh = FollowHumerus(GhRowsFor(d.gh_alpha, d.gh_beta), Eigen::Vector3d::UnitZ(),
                                      -Eigen::Vector3d::UnitY(), GhAssemblyBranch(d));
  // Always within reach: |z2 . z| = |sin beta| <= sqrt(1 - sin^2 a cos^2 b) = sin(row 3's twist).
  return {0.0, gh.theta[0], gh.theta[1], gh.theta[2], 0.0, 0.0, 0.0};
}

std::array<double, kArmJoints> Table3Stops(bool upper) {
  std::array<double, kArmJoints> stops;
  for (int j = 0; j < kArmJoints; ++j) stops[j] = upper ? ArmJointTable()[j].upper : ArmJointTable()[j].lower;
  return stops;
}

void ArmForwardKinematics(const ArmDimensions& d, const ArmJoints& q, ArmPose& pose) {
  const Eigen::Isometry3d t1 = DhTransform({0.0, d.base_height, d.shoulder_offset, -90 * kDeg}, 0.0);
  // Row 2' (Eq. 15): the parallelogram translates the GH centre, frame 2' keeps frame 1's axes.
  const double phi = d.link_angle + q[0];
  Eigen::Isometry3d t2p = t1;
  t2p.translate(Eigen::Vector3d(-d.clavicle * std::cos(phi), -d.clavicle * std::sin(phi), d.gh_height));
  pose.parallelogram_rate = t1.linear() * Eigen::Vector3d(d.clavicle * std::sin(phi), -d.clavicle * std::cos(phi), 0.0);

  const GhRows gh = GhRowsFor(d.gh_alpha, d.gh_beta);
  const Eigen::Isometry3d t2 = t2p * DhTransform({gh.row2_theta, 0, 0, gh.row2_twist}, 0.0);
  const Eigen::Isometry3d t3 = t2 * DhTransform({0, 0, 0, gh.row3_twist}, q[1]);
  const Eigen::Isometry3d t4 = t3 * DhTransform({0, 0, 0, -90 * kDeg}, q[2]);
  const Eigen::Isometry3d t5 = t4 * DhTransform({0, -d.upper_arm, 0, 90 * kDeg}, q[3]);
  const Eigen::Isometry3d t7 = t5 * DhTransform({0, d.elbow_offset, 0, -90 * kDeg}, q[4]);
  const Eigen::Isometry3d t8 = t7 * DhTransform({0, -d.forearm + d.forearm_slider, 0, 90 * kDeg}, 0.0);
  const Eigen::Isometry3d t9 = t8 * DhTransform({0, -d.elbow_offset, 0, -90 * kDeg}, q[5]);
  const Eigen::Isometry3d t10 = t9 * DhTransform({0, 0, 0, 0}, q[6]);
  pose.handle = t10 * DhTransform({0, d.handle, 0, 0}, 0.0);
  pose.gh_centre = t2p.translation();
  pose.elbow = t5.translation();
  pose.wrist = t10.translation();
  // Joint i turns about the z axis of the frame before it; the parallelogram translates.
  const Eigen::Isometry3d* before[kArmJoints] = {&t1, &t2, &t3, &t4, &t5, &t8, &t9};
  for (int i = 0; i < kArmJoints; ++i) {
    pose.axes[i] = before[i]->linear().col(2);
    pose.origins[i] = before[i]->translation();
  }
}

namespace {
// Row (d, a, alpha) then Rz(theta), applied to a point: T p = Rz(theta) (Rx(alpha) p + (a, 0, d)).
inline void ApplyRow(double d, double a, double ca, double sa, double ct, double st, Eigen::Vector3d& p) {
  const double y = ca * p.y() - sa * p.z(), z = sa * p.y() + ca * p.z(), x = p.x() + a;
  p = Eigen::Vector3d(ct * x - st * y, st * x + ct * y, z + d);
}
}  // namespace

ArmHandleKinematics::ArmHandleKinematics(const ArmDimensions& d) : dims_(d) {
  auto row = [](double dd, double a, double alpha) { return Row{dd, a, std::cos(alpha), std::sin(alpha)}; };
  // Table 2 rows in chain order: 1, 2, 3, 4, 5, 7, 8, 9, 10, 11 (row 2' is the parallelogram).
  const GhRows gh = GhRowsFor(d.gh_alpha, d.gh_beta);
  rows_ = {row(d.base_height, d.shoulder_offset, -90 * kDeg), row(0, 0, gh.row2_twist), row(0, 0, gh.row3_twist),
           row(0, 0, -90 * kDeg),         row(-d.upper_arm, 0, 90 * kDeg), row(d.elbow_offset, 0, -90 * kDeg),
           row(-d.forearm + d.forearm_slider, 0, 90 * kDeg), row(-d.elbow_offset, 0, -90 * kDeg), row(0, 0, 0),
           row(d.handle, 0, 0)};
  fixed_theta_cos_sin_ = {std::cos(gh.row2_theta), std::sin(gh.row2_theta)};
}

Eigen::Vector3d ArmHandleKinematics::HandlePosition(const ArmJoints& q) const {
  // From the handle's origin back to the base: rows 11, 10, 9, 8, 7, 5, 4, 3, 2, 2', 1.
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  const auto& r = rows_;
  auto revolute = [&](const Row& row, double theta) {
    double st, ct;
    FastSinCos(theta, st, ct);
    ApplyRow(row.d, row.a, row.cos_alpha, row.sin_alpha, ct, st, p);
  };
  auto fixed = [&](const Row& row, double ct, double st) { ApplyRow(row.d, row.a, row.cos_alpha, row.sin_alpha, ct, st, p); };
  fixed(r[9], 1.0, 0.0);           // 11: d3
  revolute(r[8], q[6]);            // 10
  revolute(r[7], q[5]);            // 9
  fixed(r[6], 1.0, 0.0);           // 8
  revolute(r[5], q[4]);            // 7
  revolute(r[4], q[3]);            // 5
  revolute(r[3], q[2]);            // 4
  revolute(r[2], q[1]);            // 3
  fixed(r[1], fixed_theta_cos_sin_[0], fixed_theta_cos_sin_[1]);  // 2
  double su, cu;  // 2': the parallelogram translates
  FastSinCos(dims_.link_angle + q[0], su, cu);
  p += Eigen::Vector3d(-dims_.clavicle * cu, -dims_.clavicle * su, dims_.gh_height);
  fixed(r[0], 1.0, 0.0);           // 1
  return p;
}

REHABOPT_AVX2_CLONE
void ArmHandleKinematics::HandlePositions(const std::array<Lanes, kArmJoints>& q, std::array<Lanes, 3>& out) const {
  const std::array<Row, 10> r = rows_;  // a local copy: `out` cannot alias it, so the loop vectorizes
  const double fc = fixed_theta_cos_sin_[0], fs = fixed_theta_cos_sin_[1];
  const double link = dims_.link_angle, clavicle = dims_.clavicle, gh = dims_.gh_height;
  for (int i = 0; i < kLanes; ++i) {
    // HandlePosition's steps with plain doubles: handle origin back to the base.
    double x = 0, y = 0, z = 0;
    auto apply = [&](const Row& row, double ct, double st) {
      const double yy = row.cos_alpha * y - row.sin_alpha * z, zz = row.sin_alpha * y + row.cos_alpha * z, xx = x + row.a;
      x = ct * xx - st * yy, y = st * xx + ct * yy, z = zz + row.d;
    };
    auto revolute = [&](const Row& row, double theta) {
      double st, ct;
      FastSinCos(theta, st, ct);
      apply(row, ct, st);
    };
    apply(r[9], 1.0, 0.0);
    revolute(r[8], q[6][i]);
    revolute(r[7], q[5][i]);
    apply(r[6], 1.0, 0.0);
    revolute(r[5], q[4][i]);
    revolute(r[4], q[3][i]);
    revolute(r[3], q[2][i]);
    revolute(r[2], q[1][i]);
    apply(r[1], fc, fs);
    double su, cu;
    FastSinCos(link + q[0][i], su, cu);
    x += -clavicle * cu, y += -clavicle * su, z += gh;
    apply(r[0], 1.0, 0.0);
    out[0][i] = x, out[1][i] = y, out[2][i] = z;
  }
}

Eigen::Isometry3d ArmHandleKinematics::HandleFrame(const ArmJoints& q) const {
  // Base to handle, row by row: R <- R Rz(theta) Rx(alpha), p <- p + R (a cos, a sin, d).
  // R is kept row-wise in plain doubles so that each row's update is 12 independent lines.
  double m[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}, p[3] = {0, 0, 0};
  auto step = [&](const Row& row, double ct, double st) {
    for (int i = 0; i < 3; ++i) {
      const double c0 = m[i][0] * ct + m[i][1] * st, c1 = m[i][1] * ct - m[i][0] * st, c2 = m[i][2];
      p[i] += row.a * c0 + row.d * c2;
      m[i][0] = c0;
      m[i][1] = c1 * row.cos_alpha + c2 * row.sin_alpha;
      m[i][2] = c2 * row.cos_alpha - c1 * row.sin_alpha;
    }
  };
  auto revolute = [&](const Row& row, double theta) {
    double st, ct;
    FastSinCos(theta, st, ct);
    step(row, ct, st);
  };
  const auto& r = rows_;
  step(r[0], 1.0, 0.0);  // 1
  double su, cu;         // 2': the parallelogram translates, in frame 1
  FastSinCos(dims_.link_angle + q[0], su, cu);
  const double t[3] = {-dims_.clavicle * cu, -dims_.clavicle * su, dims_.gh_height};
  for (int i = 0; i < 3; ++i) p[i] += m[i][0] * t[0] + m[i][1] * t[1] + m[i][2] * t[2];
  step(r[1], fixed_theta_cos_sin_[0], fixed_theta_cos_sin_[1]);  // 2
  revolute(r[2], q[1]);  // 3
  revolute(r[3], q[2]);  // 4
  revolute(r[4], q[3]);  // 5
  revolute(r[5], q[4]);  // 7
  step(r[6], 1.0, 0.0);  // 8
  revolute(r[7], q[5]);  // 9
  revolute(r[8], q[6]);  // 10
  step(r[9], 1.0, 0.0);  // 11: d3
  Eigen::Isometry3d frame;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) frame.matrix()(i, j) = m[i][j];
    frame.matrix()(i, 3) = p[i];
  }
  frame.matrix().row(3) << 0, 0, 0, 1;
  return frame;
}

Eigen::Matrix<double, 6, kArmJoints> ArmJacobian(const ArmPose& pose) {
  Eigen::Matrix<double, 6, kArmJoints> j;
  j.col(0) << pose.parallelogram_rate, Eigen::Vector3d::Zero();
  const Eigen::Vector3d p = pose.handle.translation();
  for (int i = 1; i < kArmJoints; ++i) {
    j.col(i) << pose.axes[i].cross(p - pose.origins[i]), pose.axes[i];
  }
  return j;
}

ArmDexterity Dexterity(const Eigen::Matrix<double, 6, kArmJoints>& jacobian) {
  // The singular values of J are the square roots of the eigenvalues of J J^T (6 x 6).
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>> eig(jacobian * jacobian.transpose());
  const Eigen::Matrix<double, 6, 1> s = eig.eigenvalues().cwiseMax(0.0).cwiseSqrt();  // ascending
  return {s.prod(), s[0] > 0 ? s[5] / s[0] : INFINITY};
}

double ScaledManipulability(const ArmDimensions& dims, const ArmJoints& q, ArmPose& pose) {
  ArmForwardKinematics(dims, q, pose);
  Eigen::Matrix<double, 6, kArmJoints> j = ArmJacobian(pose);
  j.topRows<3>() /= dims.upper_arm + dims.forearm;
  return Dexterity(j).manipulability;
}

}  // namespace rehabopt::exoskeleton
