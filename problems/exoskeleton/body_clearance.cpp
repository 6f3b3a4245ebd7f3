#include "problems/exoskeleton/body_clearance.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include <Eigen/Geometry>

#include "problems/common/fast_sincos.hpp"

namespace rehabopt::exoskeleton {
namespace {
// Drillis and Contini's segment proportions (of the stature H), as in Winter's Biomechanics.
constexpr double kUpperArmOfStature = 0.186, kShoulderHeight = 0.818, kHipHeight = 0.530, kChinHeight = 0.870;
constexpr double kBiacromial = 0.259;
// An arc's chords lie inside it by at most this (the sagitta), which sets how many there are.
constexpr double kChordSagitta = 1e-3;

// Frame 1's axes in the base frame: (x, y, z)_base = (x, z, -y)_1.
Eigen::Vector3d BaseOf(const Eigen::Vector3d& v1) { return {v1.x(), v1.z(), -v1.y()}; }

// The half of an axis a link goes along: the lateral one (z > 0) at rest, else the posterior.
double LateralSign(const Eigen::Vector3d& axis) {
  if (std::abs(axis.z()) > 1e-9) return axis.z() > 0 ? 1.0 : -1.0;
  return axis.x() <= 0 ? 1.0 : -1.0;
}

// A capsule's bounding sphere.
struct Sphere {
  Eigen::Vector3d centre;
  double radius;
};
inline Sphere BoundOf(const Capsule& c) { return {0.5 * (c.a + c.b), 0.5 * (c.b - c.a).norm() + c.radius}; }

// Whether two bounding spheres keep their capsules at least `gap` apart (without a root).
inline bool Apart(const Sphere& x, const Sphere& y, double gap) {
  const double reach = gap + x.radius + y.radius;
  return reach <= 0 || (x.centre - y.centre).squaredNorm() >= reach * reach;
}

// The body's lengths from the upper arm: the stature and what it gives.
struct BodyLengths {
  double stature, torso, head, half_breadth;  // torso: hip to shoulders; half_breadth: GH centre to midline
};
BodyLengths LengthsFrom(double upper_arm) {
  const double h = upper_arm / kUpperArmOfStature;
  return {h, (kShoulderHeight - kHipHeight) * h, (1 - kChinHeight) * h, 0.5 * kBiacromial * h};
}

void Refuse(const char* setting, double value, const char* why, double limit, double upper_arm) {
  char text[320];
  std::snprintf(text, sizeof text, "%s = %g mm is more than %s (%g mm for a person whose upper arm is %g mm)", setting,
                value * 1e3, why, limit * 1e3, upper_arm * 1e3);
  throw std::invalid_argument(text);
}
}  // namespace

BodyClearance::BodyClearance(const ArmFollower& follower, const ClearanceModel& m, double upper_arm, double forearm)
    : follower_(follower), m_(m), upper_arm_(upper_arm), forearm_(forearm) {
  const ArmDimensions& d = follower.dims();
  const GhRows rows = GhRowsFor(d.gh_alpha, d.gh_beta);
  frame2_ = (Eigen::AngleAxisd(rows.row2_theta, Eigen::Vector3d::UnitZ()) *
             Eigen::AngleAxisd(rows.row2_twist, Eigen::Vector3d::UnitX())).toRotationMatrix();
  sin_t_ = std::sin(rows.row3_twist), cos_t_ = std::cos(rows.row3_twist);
  const ArmJoints zero = ArmJointZeros(d);
  ArmPose pose;
  ArmForwardKinematics(d, zero, pose);
  gh_rest_ = pose.gh_centre;
  rest_frame0_ = follower.PersonGhCentre(0.0);
  const GhFrames rest = GhFramesAt(rows, {zero[1], zero[2], zero[3]});
  sign1_ = LateralSign(BaseOf(rest.axis1)), sign2_ = LateralSign(BaseOf(rest.axis2));
  arc12_ = WeightsFor(std::acos(std::clamp(sign1_ * sign2_ * rest.axis1.dot(rest.axis2), -1.0, 1.0)), m.gh_link_radius);
  arc23_ = WeightsFor(std::numbers::pi / 2, m.gh_link_radius);  // axis 2 is square to the humerus (row 4)

  Check(m, upper_arm, forearm);
  const BodyLengths b = LengthsFrom(upper_arm);
  const double torso = b.torso, head = b.head;
  const double x = gh_rest_.x(), top = gh_rest_.y(), midline = gh_rest_.z() - b.half_breadth;
  const double lateral = gh_rest_.z() - m.upper_arm_radius - m.torso_radius, medial = 2 * midline - lateral;
  const double chin = top + (kChinHeight - kShoulderHeight) * b.stature;
  auto upright = [&](double z, double y0, double y1, double r) {
    return Capsule{{x, y0, z}, {x, y1, z}, r};
  };
  trunk_ = {upright(lateral, top - torso + m.torso_radius, top - m.torso_radius, m.torso_radius),
            upright(medial, top - torso + m.torso_radius, top - m.torso_radius, m.torso_radius),
            upright(midline, top, chin, m.neck_radius),
            upright(midline, chin + m.head_radius, chin + head - m.head_radius, m.head_radius)};
}

void BodyClearance::Check(const ClearanceModel& m, double upper_arm, double forearm) {
  const BodyLengths b = LengthsFrom(upper_arm);
  const double torso = b.torso, head = b.head;
  const double half_width = b.half_breadth - m.upper_arm_radius;  // the hanging arm against its side
  if (2 * m.upper_arm_radius > upper_arm) Refuse("upper_arm_radius", m.upper_arm_radius, "half the upper arm", 0.5 * upper_arm, upper_arm);
  if (2 * m.forearm_radius > forearm) Refuse("forearm_radius", m.forearm_radius, "half the forearm", 0.5 * forearm, upper_arm);
  if (m.torso_radius > half_width) {
    Refuse("torso_radius", m.torso_radius, "the torso's half-width (0.1295 H less upper_arm_radius)", half_width, upper_arm);
  }
  if (2 * m.torso_radius > torso) Refuse("torso_radius", m.torso_radius, "half the torso's height (0.144 H)", 0.5 * torso, upper_arm);
  if (2 * m.head_radius > head) Refuse("head_radius", m.head_radius, "half the head's height (0.065 H)", 0.5 * head, upper_arm);
}

BodyClearance::ArcWeights BodyClearance::WeightsFor(double angle, double radius) {
  const double per_chord = 2 * std::acos(std::max(0.0, 1 - kChordSagitta / radius));
  ArcWeights w;
  w.chords = std::clamp(static_cast<int>(std::ceil(angle / per_chord)), 1, kMaxChords);
  const double s = std::sin(angle);
  for (int k = 0; k <= w.chords; ++k) {
    const double t = static_cast<double>(k) / w.chords;
    w.w[k] = s < 1e-9 ? std::array<double, 2>{1.0, 0.0} : std::array<double, 2>{std::sin((1 - t) * angle) / s, std::sin(t * angle) / s};
  }
  return w;
}

void BodyClearance::Arc(const Eigen::Vector3d& centre, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
                        const ArcWeights& w, LinkCapsules& out) const {
  const double r = m_.gh_link_radius;
  Eigen::Vector3d from = centre + r * (w.w[0][0] * u + w.w[0][1] * v);
  for (int k = 1; k <= w.chords; ++k) {
    const Eigen::Vector3d to = centre + r * (w.w[k][0] * u + w.w[k][1] * v);
    out.capsules[k - 1] = {from, to, m_.link_radius};
    from = to;
  }
  out.count = w.chords;
}

BodyClearance::Scene BodyClearance::Capsules(const ArmPosture& a, const PostureFollow& f) const {
  const ArmDimensions& d = follower_.dims();
  Eigen::Vector3d up, e;
  HumerusUpAndElbow(a, up, e);
  // The person's GH centre, moved from rest by the girdle ((x, y, z)_0 = (z, x, y)_base).
  const Eigen::Vector3d shift0 = follower_.PersonGhCentre(a.elevation) - rest_frame0_;
  const Eigen::Vector3d gh = gh_rest_ + Eigen::Vector3d(shift0.y(), shift0.z(), shift0.x());
  const Eigen::Vector3d elbow = gh - upper_arm_ * up;
  double sf, cf;
  FastSinCos(a.elbow_flexion, sf, cf);
  const Eigen::Vector3d wrist = elbow + forearm_ * (sf * up.cross(e) - cf * up);
  Scene s;
  for (int k = 0; k < 4; ++k) s.body[k] = trunk_[k];
  s.body[kUpperArm] = {gh, elbow, m_.upper_arm_radius};
  s.body[kForearm] = {elbow, wrist, m_.forearm_radius};

  // The mechanism's GH centre lies on the humerus, P2 below the person's (SolveGirdleSliders);
  // GH axis 1 is frame 2's z, axis 2 frame 3's (Rz(theta3) Rx(t) of row 3).
  const Eigen::Vector3d centre = gh - f.p2 * up;
  double s3, c3;
  FastSinCos(f.q[1], s3, c3);
  const Eigen::Vector3d u1 = sign1_ * BaseOf(frame2_.col(2));
  const Eigen::Vector3d u2 = sign2_ * BaseOf(frame2_ * Eigen::Vector3d(s3 * sin_t_, -c3 * sin_t_, cos_t_));
  // The parallelogram's equivalent link turns in the horizontal plane about its pivot (Table
  // 2's row 2'); its bar runs parallel to it, behind.
  double sp, cp;
  FastSinCos(d.link_angle + f.q[0], sp, cp);
  const Eigen::Vector3d link(-d.clavicle * cp, 0.0, d.clavicle * sp);
  const Eigen::Vector3d behind(-m_.parallelogram_offset, 0, 0);
  s.links[kParallelogram].capsules[0] = {centre - link + behind, centre + behind, m_.link_radius};
  s.links[kParallelogram].count = 1;
  Arc(centre, u1, u2, arc12_, s.links[kGhLink12]);
  Arc(centre, u2, -up, arc23_, s.links[kGhLink23]);
  // The upper-arm and forearm links beside the arm, l9 out along the elbow's axis (Table 2's
  // rows 7 and 9), the elbow joint on the person's.
  const Eigen::Vector3d out = d.elbow_offset * e;
  s.links[kUpperArmLink].capsules[0] = {centre - m_.gh_link_radius * up + out, elbow + out, m_.link_radius};
  s.links[kForearmLink].capsules[0] = {elbow + out, wrist + out, m_.link_radius};
  s.links[kUpperArmLink].count = s.links[kForearmLink].count = 1;
  return s;
}

BodyClearance::Nearest BodyClearance::Clearance(const ArmPosture& a, const PostureFollow& f, double threshold) const {
  const Scene s = Capsules(a, f);
  // Which body parts each link may not touch: every one but the arm it rides on or ends at.
  static constexpr bool kChecked[kLinks][kBodyParts] = {
      {true, true, true, true, true, true},     // parallelogram
      {true, true, true, true, true, true},     // GH link 1-2
      {true, true, true, true, false, true},    // GH link 2-3: ends at the upper-arm cuff
      {true, true, true, true, false, false},   // upper-arm link
      {true, true, true, true, false, false}};  // forearm link
  static constexpr int kSelf[][2] = {{kParallelogram, kGhLink23},   {kParallelogram, kUpperArmLink},
                                     {kParallelogram, kForearmLink}, {kGhLink12, kUpperArmLink},
                                     {kGhLink12, kForearmLink},      {kGhLink23, kForearmLink}};
  std::array<Sphere, kBodyParts> body_bounds;
  for (int b = 0; b < kBodyParts; ++b) body_bounds[b] = BoundOf(s.body[b]);
  std::array<std::array<Sphere, kMaxChords>, kLinks> link_bounds;
  for (int l = 0; l < kLinks; ++l) {
    for (int k = 0; k < s.links[l].count; ++k) link_bounds[l][k] = BoundOf(s.links[l].capsules[k]);
  }
  Nearest n;
  // A pair is measured unless its bounding spheres keep it from both the least so far and
  // the threshold: the least and the flags are those of measuring every pair.
  auto take = [&](const Capsule& x, const Sphere& bx, const Capsule& y, const Sphere& by, int body, int link, int other) {
    if (Apart(bx, by, std::max(n.clearance, threshold))) return;
    const double c = rehabopt::Clearance(x, y);
    if (c < threshold) {
      n.link_within[link] = true;
      if (other >= 0) n.link_within[other] = true;
    }
    if (c < n.clearance) n.clearance = c, n.body = body, n.link = link, n.other_link = other;
  };
  for (int l = 0; l < kLinks; ++l) {
    for (int k = 0; k < s.links[l].count; ++k) {
      for (int b = 0; b < kBodyParts; ++b) {
        if (kChecked[l][b]) take(s.links[l].capsules[k], link_bounds[l][k], s.body[b], body_bounds[b], b, l, -1);
      }
    }
  }
  for (const auto& [l1, l2] : kSelf) {
    for (int i = 0; i < s.links[l1].count; ++i) {
      for (int j = 0; j < s.links[l2].count; ++j) {
        take(s.links[l1].capsules[i], link_bounds[l1][i], s.links[l2].capsules[j], link_bounds[l2][j], -1, l1, l2);
      }
    }
  }
  return n;
}

const char* BodyClearance::BodyPartName(int part) {
  static const char* const names[kBodyParts] = {"torso_lateral", "torso_medial", "neck", "head", "upper_arm", "forearm"};
  return part >= 0 && part < kBodyParts ? names[part] : "";
}

const char* BodyClearance::LinkName(int link) {
  static const char* const names[kLinks] = {"parallelogram", "gh_link_12", "gh_link_23", "upper_arm_link", "forearm_link"};
  return link >= 0 && link < kLinks ? names[link] : "";
}

}  // namespace rehabopt::exoskeleton
