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
#include <vector>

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
  struct Scene {
    std::array<Capsule, kBodyParts> body;
    std::array<std::vector<Capsule>, kLinks> links;  // an arc as its chords, the others one capsule
  };
  Scene Capsules(const ArmPosture& a, const PostureFollow& f) const;

  // The least clearance (m; < 0: overlapping) over the pairs that may not touch: each link
  // with the torso, neck and head; the GH joint's links and the parallelogram with the arm
  // (the upper-arm and forearm links ride on it, the GH link 2-3 ends at its cuff); and the
  // links with those they are not jointed to (parallelogram, GH link 1-2 and 2-3 against the
  // forearm link, the parallelogram and GH link 1-2 against the upper-arm link, the
  // parallelogram against GH link 2-3).
  struct Nearest {
    double clearance = INFINITY;
    int body = -1, link = -1, other_link = -1;  // the pair: a body part and a link, or two links
    std::array<double, kLinks> of_link;         // each link's least clearance to what it may not touch
  };
  Nearest Clearance(const ArmPosture& a, const PostureFollow& f) const;

  // Names for outputs and tables ("torso_lateral", "gh_link_23", ...); "" for -1.
  static const char* BodyPartName(int part);
  static const char* LinkName(int link);

 private:
  ArmFollower follower_;  // a copy: the clearance outlives no follower it was made with
  ClearanceModel m_;
  double upper_arm_, forearm_;
  GhRows rows_;
  Eigen::Vector3d gh_rest_;   // the GH centre with the arm hanging (base frame)
  Eigen::Vector3d rest_frame0_;  // the same in the shoulder chain's frame 0
  std::array<Capsule, 4> trunk_;  // torso (two), neck, head: fixed in the base frame
  double sign1_, sign2_;  // which half of GH axes 1 and 2 carries the links: the lateral one at rest
  int chords12_, chords23_;
};

}  // namespace rehabopt::exoskeleton
