#include "problems/exoskeleton/body_clearance.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "problems/exoskeleton/arm_targets.hpp"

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

int ChordsFor(double angle, double radius) {
  const double per_chord = 2 * std::acos(std::max(0.0, 1 - kChordSagitta / radius));
  return std::clamp(static_cast<int>(std::ceil(angle / per_chord)), 1, 64);
}

// The arc of `radius` round `centre` from direction u to v (unit, the shorter way) as chords.
void ArcChords(const Eigen::Vector3d& centre, const Eigen::Vector3d& u, const Eigen::Vector3d& v, double radius,
               double thickness, int chords, std::vector<Capsule>& out) {
  out.clear();
  const double angle = std::acos(std::clamp(u.dot(v), -1.0, 1.0));
  const double s = std::sin(angle);
  auto at = [&](int k) -> Eigen::Vector3d {
    const double t = static_cast<double>(k) / chords;
    if (s < 1e-9) return centre + radius * u;
    return centre + radius * (std::sin((1 - t) * angle) / s * u + std::sin(t * angle) / s * v);
  };
  Eigen::Vector3d from = at(0);
  for (int k = 1; k <= chords; ++k) {
    const Eigen::Vector3d to = at(k);
    out.push_back({from, to, thickness});
    from = to;
  }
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
  rows_ = GhRowsFor(d.gh_alpha, d.gh_beta);
  const ArmJoints zero = ArmJointZeros(d);
  ArmPose pose;
  ArmForwardKinematics(d, zero, pose);
  gh_rest_ = pose.gh_centre;
  rest_frame0_ = follower.PersonGhCentre(0.0);
  const GhFrames rest = GhFramesAt(rows_, {zero[1], zero[2], zero[3]});
  sign1_ = LateralSign(BaseOf(rest.axis1)), sign2_ = LateralSign(BaseOf(rest.axis2));
  chords12_ = ChordsFor(std::acos(std::clamp(sign1_ * sign2_ * rest.axis1.dot(rest.axis2), -1.0, 1.0)), m.gh_link_radius);
  chords23_ = ChordsFor(std::numbers::pi / 2, m.gh_link_radius);  // axis 2 is square to the humerus (row 4)

  Check(m, upper_arm, forearm);
  const double h = upper_arm / kUpperArmOfStature;
  const double torso = (kShoulderHeight - kHipHeight) * h, head = (1 - kChinHeight) * h;
  const double x = gh_rest_.x(), top = gh_rest_.y(), midline = gh_rest_.z() - 0.5 * kBiacromial * h;
  const double lateral = gh_rest_.z() - m.upper_arm_radius - m.torso_radius, medial = 2 * midline - lateral;
  const double chin = top + (kChinHeight - kShoulderHeight) * h;
  auto upright = [&](double z, double y0, double y1, double r) {
    return Capsule{{x, y0, z}, {x, y1, z}, r};
  };
  trunk_ = {upright(lateral, top - torso + m.torso_radius, top - m.torso_radius, m.torso_radius),
            upright(medial, top - torso + m.torso_radius, top - m.torso_radius, m.torso_radius),
            upright(midline, top, chin, m.neck_radius),
            upright(midline, chin + m.head_radius, chin + head - m.head_radius, m.head_radius)};
}

void BodyClearance::Check(const ClearanceModel& m, double upper_arm, double forearm) {
  const double h = upper_arm / kUpperArmOfStature;
  const double torso = (kShoulderHeight - kHipHeight) * h, head = (1 - kChinHeight) * h;
  const double half_width = 0.5 * kBiacromial * h - m.upper_arm_radius;  // the hanging arm against its side
  if (2 * m.upper_arm_radius > upper_arm) Refuse("upper_arm_radius", m.upper_arm_radius, "half the upper arm", 0.5 * upper_arm, upper_arm);
  if (2 * m.forearm_radius > forearm) Refuse("forearm_radius", m.forearm_radius, "half the forearm", 0.5 * forearm, upper_arm);
  if (m.torso_radius > half_width) {
    Refuse("torso_radius", m.torso_radius, "the torso's half-width (0.1295 H less upper_arm_radius)", half_width, upper_arm);
  }
  if (2 * m.torso_radius > torso) Refuse("torso_radius", m.torso_radius, "half the torso's height (0.144 H)", 0.5 * torso, upper_arm);
  if (2 * m.head_radius > head) Refuse("head_radius", m.head_radius, "half the head's height (0.065 H)", 0.5 * head, upper_arm);
}

BodyClearance::Scene BodyClearance::Capsules(const ArmPosture& a, const PostureFollow& f) const {
  const ArmDimensions& d = follower_.dims();
  Eigen::Vector3d up, e;
  HumerusAxes(a, up, e);
  // The person's GH centre, moved from rest by the girdle ((x, y, z)_0 = (z, x, y)_base).
  const Eigen::Vector3d shift0 = follower_.PersonGhCentre(a.elevation) - rest_frame0_;
  const Eigen::Vector3d gh = gh_rest_ + Eigen::Vector3d(shift0.y(), shift0.z(), shift0.x());
  const Eigen::Vector3d elbow = gh - upper_arm_ * up;
  const Eigen::Vector3d forearm = -std::cos(a.elbow_flexion) * up + std::sin(a.elbow_flexion) * up.cross(e);
  const Eigen::Vector3d wrist = elbow + forearm_ * forearm;
  Scene s;
  for (int k = 0; k < 4; ++k) s.body[k] = trunk_[k];
  s.body[kUpperArm] = {gh, elbow, m_.upper_arm_radius};
  s.body[kForearm] = {elbow, wrist, m_.forearm_radius};

  // The mechanism's GH centre lies on the humerus, P2 below the person's (SolveGirdleSliders).
  const Eigen::Vector3d centre = gh - f.p2 * up;
  const GhFrames frames = GhFramesAt(rows_, {f.q[1], f.q[2], f.q[3]});
  const Eigen::Vector3d u1 = sign1_ * BaseOf(frames.axis1), u2 = sign2_ * BaseOf(frames.axis2);
  // The parallelogram's equivalent link turns in the horizontal plane about its pivot (Table
  // 2's row 2'); its bar runs parallel to it, behind.
  const double phi = d.link_angle + f.q[0];
  const Eigen::Vector3d link(-d.clavicle * std::cos(phi), 0.0, d.clavicle * std::sin(phi));
  const Eigen::Vector3d behind(-m_.parallelogram_offset, 0, 0);
  s.links[kParallelogram] = {{centre - link + behind, centre + behind, m_.link_radius}};
  ArcChords(centre, u1, u2, m_.gh_link_radius, m_.link_radius, chords12_, s.links[kGhLink12]);
  ArcChords(centre, u2, -up, m_.gh_link_radius, m_.link_radius, chords23_, s.links[kGhLink23]);
  // The upper-arm and forearm links beside the arm, l9 out along the elbow's axis (Table 2's
  // rows 7 and 9), the elbow joint on the person's.
  const Eigen::Vector3d out = d.elbow_offset * e;
  s.links[kUpperArmLink] = {{centre - m_.gh_link_radius * up + out, elbow + out, m_.link_radius}};
  s.links[kForearmLink] = {{elbow + out, wrist + out, m_.link_radius}};
  return s;
}

BodyClearance::Nearest BodyClearance::Clearance(const ArmPosture& a, const PostureFollow& f) const {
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
  Nearest n;
  n.of_link.fill(INFINITY);
  auto take = [&](double x, int body, int link, int other) {
    n.of_link[link] = std::min(n.of_link[link], x);
    if (other >= 0) n.of_link[other] = std::min(n.of_link[other], x);
    if (x < n.clearance) n.clearance = x, n.body = body, n.link = link, n.other_link = other;
  };
  for (int l = 0; l < kLinks; ++l) {
    for (const Capsule& c : s.links[l]) {
      for (int b = 0; b < kBodyParts; ++b) {
        if (kChecked[l][b]) take(rehabopt::Clearance(c, s.body[b]), b, l, -1);
      }
    }
  }
  for (const auto& [l1, l2] : kSelf) {
    for (const Capsule& c1 : s.links[l1]) {
      for (const Capsule& c2 : s.links[l2]) take(rehabopt::Clearance(c1, c2), -1, l1, l2);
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
