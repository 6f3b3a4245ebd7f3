#pragma once
// Clearance between the exoskeleton and its wearer (issue 31): capsules for the person's
// torso, neck, head, upper arm and forearm, and for the mechanism's links -- the parallelogram's
// bar, the GH joint's two links as arcs round the GH centre, the upper-arm and forearm links --
// at one followed posture, and the least clearance between the pairs that may not touch.
// Paper 000 prints none of these sizes: every one is an assumption of the study
// (docs/exoskeleton.md, "Clearance to the wearer's body").
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <string>

#include "problems/common/capsule.hpp"
#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/arm_follower.hpp"

namespace rehabopt::exoskeleton {

// The capsules' radii and the links' placement (SI). The arm's radii include its cuffs.
struct ClearanceModel {
  double torso_radius = 0.11;      // half the chest's depth
  double neck_radius = 0.06;
  double head_radius = 0.09;
  double upper_arm_radius = 0.05;  // with its cuff
  double forearm_radius = 0.04;    // with its cuff
  double link_radius = 0.015;      // every link's half-thickness
  double gh_link_radius = 0.15;    // the GH joint's links: arcs at this radius round the GH centre
  double parallelogram_offset = 0.15;  // the parallelogram's bar behind its equivalent link (Table 2's l_sg)
};

// The person's body from their upper arm and forearm: the stature H = upper arm / 0.186, and
// from it (Drillis and Contini's proportions) the shoulders' height 0.818 H, the hip's 0.530 H,
// the chin's 0.870 H and the biacromial breadth 0.259 H, the GH centre at half of it from the
// midline. The torso is a stadium (two upright capsules of torso_radius) from hip to shoulder
// height whose side touches the hanging arm; the neck and the head are capsules on the midline.
// Throws std::invalid_argument (naming the setting) for a radius larger than its segment allows.
class BodyClearance {
 public:
  BodyClearance(const ArmFollower& follower, const ClearanceModel& model, double upper_arm, double forearm);
  // The constructor's refusal alone, for a person of these arm lengths.
  static void Check(const ClearanceModel& model, double upper_arm, double forearm);

  // The capsules at a posture that `follower` followed (reachable, the chain closed).
  enum BodyPart { kTorsoLateral, kTorsoMedial, kNeck, kHead, kUpperArm, kForearm, kBodyParts };
  enum Link { kParallelogram, kGhLink12, kGhLink23, kUpperArmLink, kForearmLink, kLinks };
  // A link's capsules: an arc as its chords (at most kMaxChords), the others one.
  static constexpr int kMaxChords = 32;  // 1 mm of sagitta over 180 deg at gh_link_radius 500 mm needs 25
  struct LinkCapsules {
    std::array<Capsule, kMaxChords> capsules;
    int count = 0;
    const Capsule* begin() const { return capsules.data(); }
    const Capsule* end() const { return capsules.data() + count; }
    const Capsule& front() const { return capsules[0]; }
    const Capsule& back() const { return capsules[count - 1]; }
  };
  struct Scene {
    std::array<Capsule, kBodyParts> body;
    std::array<LinkCapsules, kLinks> links;
  };
  Scene Capsules(const ArmPosture& a, const PostureFollow& f) const;

  // The least clearance (m; < 0: overlapping) over the pairs that may not touch, exactly
  // (a pair whose bounding spheres keep it from the least so far and from `threshold` is not
  // measured), and whether each link comes closer than `threshold`: each link
  // with the torso, neck and head; the GH joint's links and the parallelogram with the arm
  // (the upper-arm and forearm links ride on it, the GH link 2-3 ends at its cuff); and the
  // links with those they are not jointed to (parallelogram, GH link 1-2 and 2-3 against the
  // forearm link, the parallelogram and GH link 1-2 against the upper-arm link, the
  // parallelogram against GH link 2-3).
  struct Nearest {
    double clearance = INFINITY;
    int body = -1, link = -1, other_link = -1;  // the pair: a body part and a link, or two links
    std::array<bool, kLinks> link_within{};     // each link closer than the threshold to what it may not touch
  };
  Nearest Clearance(const ArmPosture& a, const PostureFollow& f, double threshold = 0.0) const;

  // Names for outputs and tables ("torso_lateral", "gh_link_23", ...); "" for -1.
  static const char* BodyPartName(int part);
  static const char* LinkName(int link);

 private:
  ArmFollower follower_;  // a copy: the clearance outlives no follower it was made with
  ClearanceModel m_;
  double upper_arm_, forearm_;
  // An arc's chord ends as x u + y v of its end directions (the slerp's weights), fixed by
  // the design: arc 1-2 spans the angle between GH axes 1 and 2, arc 2-3 a right angle.
  struct ArcWeights {
    int chords;
    std::array<std::array<double, 2>, kMaxChords + 1> w;
  };
  static ArcWeights WeightsFor(double angle, double radius);
  void Arc(const Eigen::Vector3d& centre, const Eigen::Vector3d& u, const Eigen::Vector3d& v, const ArcWeights& w,
           LinkCapsules& out) const;
  Eigen::Matrix3d frame2_;    // GH frame 2 in frame 1: axis 1 its z, axis 2 = frame2 (s3 sin t, -c3 sin t, cos t)
  double sin_t_, cos_t_;      // row 3's twist
  Eigen::Vector3d gh_rest_;   // the GH centre with the arm hanging (base frame)
  Eigen::Vector3d rest_frame0_;  // the same in the shoulder chain's frame 0
  std::array<Capsule, 4> trunk_;  // torso (two), neck, head: fixed in the base frame
  double sign1_, sign2_;  // which half of GH axes 1 and 2 carries the links: the lateral one at rest
  ArcWeights arc12_, arc23_;
};

}  // namespace rehabopt::exoskeleton
