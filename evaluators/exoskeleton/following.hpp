#pragma once
// Following target postures with the exoskeleton (issue 13): what the `compatibility`
// evaluator and the `exoskeleton.follow_targets` analysis share -- the settings of the
// targets, limits and girdle rhythm, the target set they give, and one posture's outcome.
#include <array>
#include <cmath>
#include <optional>
#include <span>
#include <vector>

#include "evaluators/exoskeleton/connected_postures.hpp"
#include "evaluators/monte_carlo.hpp"
#include "evaluators/registry.hpp"
#include "evaluators/sigmoid.hpp"
#include "problems/exoskeleton/arm_follower.hpp"
#include "problems/exoskeleton/arm_targets.hpp"
#include "problems/exoskeleton/body_clearance.hpp"

namespace rehabopt::exoskeleton {

// What one posture, or one target (a posture or a path), gave.
struct PostureOutcome {
  bool followed = true, unreachable = false, open = false, singular = false, dull = false, p1 = false, p2 = false;
  // The wrist (with FollowLimits::wrist): no wrist angles give the hand; a rigid hand
  // connection would need a third rotation; the handle joint beyond its range.
  bool wrist_unreachable = false, third_rotation = false, handle = false;
  std::array<bool, kArmJoints> beyond{};
  double smooth = 1;
  double nearest_singularity = INFINITY;  // over the postures within every stop and stroke
  // The humerus's least angle to the GH singular set over all the postures, in reach or
  // not, and the plane of elevation and elevation of the posture where it is least.
  double singular_set_distance = INFINITY;
  std::array<double, 2> singular_set_at{NAN, NAN};
  bool disconnected = false;  // followed alone, but not reached from the hanging arm (ConnectedPostures)
  // The wearer's clearance (with FollowLimits::clearance), measured at the postures within
  // every other limit: the mechanism closer than min_clearance to the body or to itself; the
  // least clearance; a sigmoid of its margin (1 where it is not measured).
  bool touching = false;
  std::array<bool, BodyClearance::kLinks> touching_link{};  // which links come within it
  double clearance = INFINITY, clearance_smooth = 1;

  // A path is what all its postures are: followed only if each is, stopped by what stops any.
  void And(const PostureOutcome& o);
};

// The limits a followed posture keeps, and the smooth output's sigmoid widths.
struct FollowLimits {
  double min_determinant, min_manipulability;
  double width_angle, width_length, width_determinant, width_manipulability;
  bool rigid_hand;     // hand_connection = "rigid": the hand fixed to frame 11, no handle joint
  bool wrist = false;  // the targets move the forearm or the wrist: the wrist's limits are checked
  bool clearance = false;  // clearance = "on": a posture is followed only with min_clearance to the body
  double min_clearance = 0;
  ClearanceModel body{};
};

// Where the limits check the clearance: throws SettingError naming the radius that a person
// of these arm lengths cannot carry, `whose` (" (population_file, row 2)") after the message.
void CheckBodyFits(const FollowLimits& limits, double upper_arm, double forearm, const std::string& whose = "");
// The body a person of these arm lengths wears the design on, where the limits check the
// clearance (else none); throws as CheckBodyFits.
// CheckBodyFits for the design's own arm, from its parameters (an Evaluator's or Analysis's
// CheckDesign); parameters that make no arm are left to the problem's own check.
void CheckDesignsBodyFits(const FollowLimits& limits, std::span<const double> params);
std::optional<BodyClearance> ClearanceFor(const FollowLimits& limits, const ArmFollower& follower, double upper_arm,
                                          double forearm);
inline const BodyClearance* Body(const std::optional<BodyClearance>& b) { return b ? &*b : nullptr; }


// One posture's outcome. A limit is counted for every posture that passes it. `body`: the
// wearer's (ClearanceFor), where the limits check the clearance.
PostureOutcome ClassifyPosture(const FollowLimits& limits, const ArmFollower& follower, const ArmPosture& a,
                               const BodyClearance* body = nullptr);

// The uniform ranges the targets are drawn over when no targets are given: the seven
// posture angles' intervals (ArmPosture's order).
struct PostureRanges {
  std::array<std::array<double, 2>, 7> ranges;
  // Whether a range moves the forearm or the wrist (ReadRanges); else they are not drawn (the
  // shoulder's four random numbers per posture) and not checked.
  bool moves_wrist;
  int Draws() const { return moves_wrist ? 7 : 4; }
  std::array<std::array<double, 2>, 4> Shoulder() const { return {ranges[0], ranges[1], ranges[2], ranges[3]}; }
  ArmPosture Draw(CounterRng& rng) const {  // inline: once per posture in the evaluation's loop
    ArmPosture a;
    a.plane_of_elevation = rng.Uniform(ranges[0][0], ranges[0][1]);
    a.elevation = rng.Uniform(ranges[1][0], ranges[1][1]);
    a.axial_rotation = rng.Uniform(ranges[2][0], ranges[2][1]);
    a.elbow_flexion = rng.Uniform(ranges[3][0], ranges[3][1]);
    if (moves_wrist) {
      a.forearm_rotation = rng.Uniform(ranges[4][0], ranges[4][1]);
      a.wrist_flexion = rng.Uniform(ranges[5][0], ranges[5][1]);
      a.wrist_deviation = rng.Uniform(ranges[6][0], ranges[6][1]);
    }
    return a;
  }
};
std::vector<SettingSpec> RangeSettings();
PostureRanges ReadRanges(const Settings& s);

// What `compatibility` and `exoskeleton.compatibility_gain` count over: the given targets
// (targets_file, trajectory_samples) or else the uniform ranges, the limits (the wrist's
// checked where the targets move it), the girdle rhythm, and the reach grid over them.
struct FollowingTargets {
  std::optional<TargetSet> targets;
  PostureRanges ranges;  // drawn from where no targets are given
  FollowLimits limits;
  GirdleRhythm rhythm;
  std::optional<PostureGrid> reach_grid;
};
// From settings with RangeSettings, TargetSettings, LimitSettings, RhythmSettings and
// ReachSetting; throws SettingError as ReadTargetSet and ReadReachGrid do.
FollowingTargets ReadFollowingTargets(const Settings& s);

// targets_file, path_step and the trajectory_* settings; the limits' settings; the girdle
// rhythm's four.
std::vector<SettingSpec> TargetSettings();
std::vector<SettingSpec> LimitSettings();
std::vector<SettingSpec> RhythmSettings();

// reach_step: postures count only if reached from the hanging arm (ConnectedPostures).
SettingSpec ReachSetting();

// The reach grid of reach_step (none for 0; SettingError for a step below 0.5 deg or a grid
// over 5,000,000 nodes): over `ranges` (if any), widened to the hanging arm and to every
// posture of `targets` (if any), so that a motion from home may leave the ranges through
// followed postures; the elbow one node unless the manipulability couples it to the
// shoulder.
std::optional<PostureGrid> ReadReachGrid(const Settings& s, const std::array<std::array<double, 2>, 4>* ranges,
                                         const TargetSet* targets, const FollowLimits& limits);

// The postures one design reaches on that grid, its elbow node inside the design's elbow
// stops where the grid's elbow range allows.
ConnectedPostures ReachedPostures(const PostureGrid& grid, const FollowLimits& limits, const ArmFollower& follower,
                                  const BodyClearance* body = nullptr);

// ClassifyPosture, not followed (and `disconnected`) where the design cannot move to it from
// home; `reached` null: no such check.
PostureOutcome ClassifyReached(const FollowLimits& limits, const ArmFollower& follower, const ConnectedPostures* reached,
                               const ArmPosture& a, const BodyClearance* body = nullptr);

// The limits' settings; `wrist` as the evaluator's targets say.
FollowLimits ReadLimits(const Settings& s, bool wrist);
GirdleRhythm ReadRhythm(const Settings& s);
// The target set of targets_file and trajectory_samples, none if neither is given; throws
// SettingError for a path whose rows are not consecutive or a set too large to check.
std::optional<TargetSet> ReadTargetSet(const Settings& s);

}  // namespace rehabopt::exoskeleton
