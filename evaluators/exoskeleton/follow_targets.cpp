// exoskeleton.follow_targets: what the compatibility evaluator counts, target by target.
#include <algorithm>
#include <cmath>
#include <optional>
#include <numbers>
#include <string>

#include "evaluators/analysis.hpp"
#include "evaluators/exoskeleton/arm_analyses.hpp"
#include "evaluators/exoskeleton/following.hpp"

namespace rehabopt::exoskeleton {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kNamedTargets = 50;  // targets with their own value in the summary

class FollowTargets final : public Analysis {
 public:
  explicit FollowTargets(const Settings& s) : rhythm_(ReadRhythm(s)) {
    auto set = ReadTargetSet(s);
    if (!set) throw SettingError("targets_file", "exoskeleton.follow_targets needs targets_file or trajectory_samples > 0");
    if (static_cast<double>(set->size()) > kMaxTableRows) {
      throw SettingError("targets_file", "more targets than an analysis table holds (" + std::to_string(long(kMaxTableRows)) + ")");
    }
    targets_ = std::move(*set);
    limits_ = ReadLimits(s, targets_.MovesWrist());
    reach_grid_ = ReadReachGrid(s, nullptr, &targets_, limits_);
  }

  void CheckDesign(std::span<const double> p) const override { CheckDesignsBodyFits(limits_, p); }

  AnalysisOutput Run(std::span<const double> p) const override {
    const ArmFollower follower(ArmFrom(p), rhythm_);
    const std::optional<BodyClearance> wearer = ClearanceFor(limits_, follower, follower.dims().upper_arm, follower.dims().forearm);
    std::optional<ConnectedPostures> reach;
    if (reach_grid_) reach.emplace(ReachedPostures(*reach_grid_, limits_, follower, Body(wearer)));
    AnalysisTable table{"targets",
                        {"target", "postures", "followed", "first_stop_posture", "first_stop_plane_of_elevation_deg",
                         "first_stop_elevation_deg", "first_stop_axial_rotation_deg", "first_stop_elbow_flexion_deg",
                         "first_stop_forearm_rotation_deg", "first_stop_wrist_flexion_deg", "first_stop_wrist_deviation_deg",
                         "unreachable", "chain_open", "singular", "low_manipulability", "disconnected", "wrist_unreachable",
                         "needs_third_rotation", "beyond_handle_joint", "touching_body", "min_clearance_mm"},
                        {}};
    for (const AnatomicalJoint& j : ArmJointTable()) {
      table.columns.push_back(std::string("beyond_") + j.name);
    }
    table.columns.push_back("beyond_p1");
    table.columns.push_back("beyond_p2");
    AnalysisOutput out;
    int followed = 0;
    for (std::size_t k = 0; k < targets_.size(); ++k) {
      // The first posture along the target that is not followed, and what stops it.
      const std::size_t first = targets_.starts[k], last = targets_.starts[k + 1];
      std::size_t stop = last;
      PostureOutcome at;
      double clearance = INFINITY;  // up to the first stop
      for (std::size_t i = first; i < last && stop == last; ++i) {
        at = ClassifyReached(limits_, follower, reach ? &*reach : nullptr, targets_.postures[i], Body(wearer));
        clearance = std::min(clearance, at.clearance);
        if (!at.followed) stop = i;
      }
      const double clearance_mm = wearer && std::isfinite(clearance) ? clearance * 1e3 : NAN;
      const bool ok = stop == last;
      followed += ok;
      std::vector<double> row{static_cast<double>(k + 1), static_cast<double>(last - first), ok ? 1.0 : 0.0};
      if (ok) {
        row.insert(row.end(), 8, NAN);
        row.insert(row.end(), 9, 0.0);
        row.push_back(clearance_mm);
        row.insert(row.end(), kArmJoints + 2, 0.0);
      } else {
        const ArmPosture& a = targets_.postures[stop];
        row.insert(row.end(), {static_cast<double>(stop - first), a.plane_of_elevation / kDeg, a.elevation / kDeg,
                               a.axial_rotation / kDeg, a.elbow_flexion / kDeg, a.forearm_rotation / kDeg,
                               a.wrist_flexion / kDeg, a.wrist_deviation / kDeg, double(at.unreachable), double(at.open),
                               double(at.singular), double(at.dull), double(at.disconnected), double(at.wrist_unreachable),
                               double(at.third_rotation), double(at.handle), double(at.touching), clearance_mm});
        for (const bool b : at.beyond) row.push_back(b);
        row.push_back(at.p1);
        row.push_back(at.p2);
      }
      if (k < kNamedTargets) out.values.push_back({"target_" + std::to_string(k + 1) + "_stop_elevation_deg", row[5]});
      table.rows.push_back(std::move(row));
    }
    out.values.insert(out.values.begin(), {{"targets", static_cast<double>(targets_.size())}, {"followed", double(followed)}});
    out.tables.push_back(std::move(table));
    return out;
  }

 private:
  FollowLimits limits_;
  GirdleRhythm rhythm_;
  TargetSet targets_;
  std::optional<PostureGrid> reach_grid_;
};
}  // namespace

AnalysisSpec FollowTargetsAnalysisSpec() {
  return {"exoskeleton.follow_targets",
          "each target posture or path of targets_file (and the paper's trajectory) followed by the design, and where and "
          "by what limit it is first stopped (a table; the compatibility evaluator's settings of the same names)",
          {"exoskeleton.arm"},
          JoinSettings(TargetSettings(), JoinSettings(LimitSettings(), JoinSettings(RhythmSettings(), {ReachSetting()}))),
          [](const Settings& s, const ProblemSpec&) { return std::make_unique<FollowTargets>(s); }};
}

}  // namespace rehabopt::exoskeleton
