#include "evaluators/exoskeleton/following.hpp"

#include <algorithm>
#include <cstdio>
#include <numbers>
#include <set>
#include <stdexcept>
#include <string>

namespace rehabopt::exoskeleton {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
// path, plane of elevation, elevation, axial rotation, elbow flexion, forearm rotation, wrist
// flexion, wrist deviation
constexpr int kTargetColumns = 8;
// A rigid hand connection follows a hand rotation whose handle turn is round-off.
constexpr double kRigidTurn = 1e-9;
// At most this many postures to check in a target set (paths made dense by path_step).
constexpr std::size_t kMaxTargetPostures = 10000000;

// The wearer's and the links' sizes, declared once for the settings and their reader.
struct ClearanceSize {
  const char* name;
  double ClearanceModel::*field;
  double lower, upper;
  const char* what;
};
constexpr ClearanceSize kClearanceSizes[] = {
    {"torso_radius", &ClearanceModel::torso_radius, 0.02, 0.3, "half the chest's depth: the torso is two upright capsules of it"},
    {"neck_radius", &ClearanceModel::neck_radius, 0.01, 0.2, "the neck's capsule"},
    {"head_radius", &ClearanceModel::head_radius, 0.02, 0.2, "the head's capsule, at most half the head's height (0.130 H)"},
    {"upper_arm_radius", &ClearanceModel::upper_arm_radius, 0.01, 0.1, "the upper arm's capsule, its cuff included"},
    {"forearm_radius", &ClearanceModel::forearm_radius, 0.01, 0.1, "the forearm's capsule, its cuff included"},
    {"link_radius", &ClearanceModel::link_radius, 0.001, 0.1, "half the thickness of every link of the mechanism"},
    {"gh_link_radius", &ClearanceModel::gh_link_radius, 0.03, 0.5,
     "the radius of the GH joint's two links, arcs round the GH centre"},
    {"parallelogram_offset", &ClearanceModel::parallelogram_offset, -0.5, 0.5,
     "how far behind its equivalent link (Table 2's l_sg) the parallelogram's bar runs (negative: in front)"}};

ArmJoints ToJoints(const std::vector<double>& v) {
  ArmJoints q{};
  std::copy_n(v.begin(), kArmJoints, q.begin());
  return q;
}
}  // namespace

void PostureOutcome::And(const PostureOutcome& o) {
  followed &= o.followed, unreachable |= o.unreachable, open |= o.open, singular |= o.singular, dull |= o.dull;
  p1 |= o.p1, p2 |= o.p2, disconnected |= o.disconnected, touching |= o.touching;
  clearance = std::min(clearance, o.clearance), clearance_smooth = std::min(clearance_smooth, o.clearance_smooth);
  for (int k = 0; k < BodyClearance::kLinks; ++k) touching_link[k] = touching_link[k] || o.touching_link[k];
  wrist_unreachable |= o.wrist_unreachable, third_rotation |= o.third_rotation, handle |= o.handle;
  for (int j = 0; j < kArmJoints; ++j) beyond[j] = beyond[j] || o.beyond[j];
  smooth = std::min(smooth, o.smooth);
  nearest_singularity = std::min(nearest_singularity, o.nearest_singularity);
  if (o.singular_set_distance < singular_set_distance) singular_set_distance = o.singular_set_distance, singular_set_at = o.singular_set_at;
}

PostureOutcome ClassifyPosture(const FollowLimits& l, const ArmFollower& follower, const ArmPosture& a,
                               const BodyClearance* body) {
  const PostureFollow f = follower.Follow(a);
  const ArmDimensions& d = follower.dims();
  PostureOutcome o;
  // The smooth output's product, one factor per limit: the GH joint's reach (signed angle
  // to the singular cone) and determinant first; stops and strokes where they are defined.
  const double reach = f.reachable ? f.singularity_distance : -f.singularity_distance;
  o.smooth = Sigmoid(reach / l.width_angle) *
             Sigmoid((std::abs(f.reachable ? f.gh_determinant : 0.0) - l.min_determinant) / l.width_determinant);
  bool inside = f.reachable && !f.open;
  o.unreachable = !f.reachable;
  if (f.open) {
    o.open = true;
    o.smooth = 0;  // no travel to measure a margin on
  }
  o.singular = f.reachable && std::abs(f.gh_determinant) < l.min_determinant;
  if (l.min_manipulability > 0 && f.reachable) {  // the whole arm at the handle, the wrist where the follower put it
    ArmPose pose;
    const double m = ScaledManipulability(d, f.q, pose);
    o.dull = m < l.min_manipulability;
    o.smooth *= Sigmoid((m - l.min_manipulability) / l.width_manipulability);
  }
  if (l.wrist) {
    o.wrist_unreachable = !f.wrist_reachable;
    if (!f.wrist_reachable) {
      inside = false, o.smooth = 0;
    } else if (l.rigid_hand) {  // a need of the target, not of the design: all or nothing
      if (std::abs(f.handle) > kRigidTurn) o.third_rotation = true, inside = false, o.smooth = 0;
    } else {
      const double margin = std::min(f.handle - d.handle_joint_lower, d.handle_joint_upper - f.handle);
      if (margin < 0) o.handle = true, inside = false;
      o.smooth *= Sigmoid(margin / l.width_angle);
    }
  }
  // The girdle's joint is known when the chain closes, the GH joint's when it is in reach,
  // the wrist's when it is followed and in reach.
  const int joints = l.wrist && f.wrist_reachable ? kArmJoints : kShoulderAndElbowJoints;
  for (int j = 0; j < joints; ++j) {
    const bool known = j == 0 ? !f.open : (j <= 3 ? f.reachable : true);
    if (!known) continue;
    const double margin = std::min(f.anatomical[j] - d.stop_lower[j], d.stop_upper[j] - f.anatomical[j]);
    if (margin < 0) o.beyond[j] = true, inside = false;
    o.smooth *= Sigmoid(margin / l.width_angle);
  }
  if (!f.open) {
    const double m1 = std::min(f.p1 - d.p1_lower, d.p1_upper - f.p1), m2 = std::min(f.p2 - d.p2_lower, d.p2_upper - f.p2);
    if (m1 < 0) o.p1 = true, inside = false;
    if (m2 < 0) o.p2 = true, inside = false;
    o.smooth *= Sigmoid(m1 / l.width_length) * Sigmoid(m2 / l.width_length);
  }
  // The wearer's clearance where the mechanism could otherwise be there: beyond a stroke or
  // a stop its links' places are not ones it can take (P2 past its travel puts the GH links
  // down the arm).
  if (l.clearance && inside) {
    const BodyClearance::Nearest n = body->Clearance(a, f, l.min_clearance);
    const double margin = n.clearance - l.min_clearance;
    o.clearance = n.clearance;
    o.touching_link = n.link_within;
    o.clearance_smooth = Sigmoid(margin / l.width_length);
    o.smooth *= o.clearance_smooth;
    if (margin < 0) o.touching = true, inside = false;
  }
  o.singular_set_distance = f.singularity_distance;
  o.singular_set_at = {a.plane_of_elevation, a.elevation};
  if (inside) o.nearest_singularity = f.singularity_distance;
  o.followed = inside && !o.singular && !o.dull;
  return o;
}

std::optional<TargetSet> ReadTargetSet(const Settings& s) {
  const std::vector<double>& rows = s.at("targets_file");
  const long long trajectory = WholeValue(s, "trajectory_samples");
  if (rows.empty() && trajectory == 0) return std::nullopt;
  if (trajectory == 1) throw SettingError("trajectory_samples", "trajectory_samples must be 0 (none) or at least 2, got 1");
  const double step = s.at("path_step")[0];
  // The paths' waypoints first, so that a set too large to check is refused before any of
  // it is made dense.
  std::vector<std::vector<ArmPosture>> paths;
  double id = -1;
  std::set<double> seen;
  for (std::size_t r = 0; r * kTargetColumns < rows.size(); ++r) {
    const double* row = &rows[r * kTargetColumns];
    if (paths.empty() || row[0] != id || row[0] < 0) {  // a new target: path -1 is a posture on its own
      id = row[0];
      if (id >= 0 && !seen.insert(id).second) {
        throw SettingError("targets_file", "targets_file: path " + std::to_string(static_cast<long long>(id)) +
                                               " continues at row " + std::to_string(r + 1) +
                                               " after other rows: a path's rows must be consecutive");
      }
      paths.emplace_back();
    }
    paths.back().push_back({row[1], row[2], row[3], row[4], row[5], row[6], row[7]});
  }
  if (trajectory > 0) {
    paths.push_back(PaperMechanismMotion(ToJoints(s.at("trajectory_start")), ToJoints(s.at("trajectory_end")),
                                         static_cast<int>(trajectory)));
  }
  double postures = 0;
  for (const auto& path : paths) postures += TargetSetBuilder::Postures(path, step);
  if (postures > static_cast<double>(kMaxTargetPostures)) {
    char text[200];
    std::snprintf(text, sizeof text, "the target set has %.4g postures to check at path_step %g deg, more than %zu; make it larger",
                  postures, step * 180 / std::numbers::pi, kMaxTargetPostures);
    throw SettingError("path_step", text);
  }
  TargetSetBuilder set;
  for (const auto& path : paths) set.Add(path, step, kMaxTargetPostures);
  return set.set();
}

namespace {
// The reach grid's finest step and most nodes (5 M nodes: about a second of a design's
// evaluation on two cores).
constexpr double kMinReachStep = 0.5 * kDeg;
constexpr double kMaxReachNodes = 5e6;
}  // namespace

SettingSpec ReachSetting() {
  return NumberSetting("reach_step", Quantity::kAngle, 0.0,
                       "> 0: a posture counts as followed only if the mechanism can move to it from the hanging arm "
                       "through followed postures, judged on a grid of this step over the ranges (docs/exoskeleton.md)",
                       0.0, 45 * kDeg);
}

std::optional<PostureGrid> ReadReachGrid(const Settings& s, const std::array<std::array<double, 2>, 4>* ranges,
                                         const TargetSet* targets, const FollowLimits& limits) {
  const double step = s.at("reach_step")[0];
  if (step == 0) return std::nullopt;
  if (step < kMinReachStep) {
    char text[120];
    std::snprintf(text, sizeof text, "reach_step must be 0 (no check) or at least 0.5 deg, got %g deg", step / kDeg);
    throw SettingError("reach_step", text);
  }
  PostureGrid grid{{}, step, std::nullopt};
  bool empty = true;
  auto include = [&](const ArmPosture& a) {
    const double x[4] = {a.plane_of_elevation, a.elevation, a.axial_rotation, a.elbow_flexion};
    for (int k = 0; k < 4; ++k) {
      grid.ranges[k] = empty ? std::array<double, 2>{x[k], x[k]}
                             : std::array<double, 2>{std::min(grid.ranges[k][0], x[k]), std::max(grid.ranges[k][1], x[k])};
    }
    empty = false;
  };
  if (ranges) {
    for (const int end : {0, 1}) include({(*ranges)[0][end], (*ranges)[1][end], (*ranges)[2][end], (*ranges)[3][end]});
  }
  if (targets) std::for_each(targets->postures.begin(), targets->postures.end(), include);
  // The hanging arm: every plane of elevation is the same posture there, so its plane is
  // taken within the planes already covered.
  include({empty ? 0.0 : std::clamp(0.0, grid.ranges[0][0], grid.ranges[0][1]), 0, 0, 0});
  if (limits.min_manipulability == 0) grid.elbow_node = 0.0;  // placed within the stops per design
  if (grid.NodeCount() > kMaxReachNodes) {
    char text[200];
    std::snprintf(text, sizeof text, "the reach grid has %.4g nodes at reach_step %g deg, more than %.0f; make it larger",
                  grid.NodeCount(), step / kDeg, kMaxReachNodes);
    throw SettingError("reach_step", text);
  }
  return grid;
}

ConnectedPostures ReachedPostures(const PostureGrid& grid, const FollowLimits& limits, const ArmFollower& follower,
                                  const BodyClearance* body) {
  PostureGrid g = grid;
  if (g.elbow_node) {
    const ArmDimensions& d = follower.dims();
    const double lo = std::max(g.ranges[3][0], d.stop_lower[4]), hi = std::min(g.ranges[3][1], d.stop_upper[4]);
    g.elbow_node = lo <= hi ? 0.5 * (lo + hi) : g.ranges[3][0];
  }
  return ConnectedPostures(g, [&](const ArmPosture& a) { return ClassifyPosture(limits, follower, a, body).followed; });
}

PostureOutcome ClassifyReached(const FollowLimits& limits, const ArmFollower& follower, const ConnectedPostures* reached,
                               const ArmPosture& a, const BodyClearance* body) {
  PostureOutcome o = ClassifyPosture(limits, follower, a, body);
  if (reached && o.followed && !reached->Reaches(a)) o.followed = false, o.disconnected = true;
  return o;
}

FollowLimits ReadLimits(const Settings& s, bool wrist) {
  FollowLimits l{s.at("min_gh_determinant")[0], s.at("min_manipulability")[0], s.at("smooth_angle")[0],
                 s.at("smooth_length")[0],       s.at("smooth_determinant")[0], s.at("smooth_manipulability")[0],
                 s.at("hand_connection")[0] == 0 /* "rigid" */, wrist};
  l.clearance = s.at("clearance")[0] == 1 /* "on" */;
  l.min_clearance = s.at("min_clearance")[0];
  for (const ClearanceSize& c : kClearanceSizes) l.body.*c.field = s.at(c.name)[0];
  return l;
}

void CheckBodyFits(const FollowLimits& l, double upper_arm, double forearm, const std::string& whose) {
  if (!l.clearance) return;
  try {
    BodyClearance::Check(l.body, upper_arm, forearm);
  } catch (const std::invalid_argument& e) {  // it begins with the setting's name
    const std::string what = e.what();
    throw SettingError(what.substr(0, what.find(' ')), what + whose);
  }
}

void CheckDesignsBodyFits(const FollowLimits& l, std::span<const double> p) {
  if (!l.clearance) return;
  ArmDimensions dims;
  try {
    dims = ArmFrom(p);
  } catch (const std::invalid_argument&) {
    return;  // the problem's own check says why
  }
  CheckBodyFits(l, dims.upper_arm, dims.forearm);
}

std::optional<BodyClearance> ClearanceFor(const FollowLimits& l, const ArmFollower& follower, double upper_arm, double forearm) {
  CheckBodyFits(l, upper_arm, forearm);
  if (!l.clearance) return std::nullopt;
  return BodyClearance(follower, l.body, upper_arm, forearm);
}

GirdleRhythm ReadRhythm(const Settings& s) {
  GirdleRhythm r;
  r.elevation_start = s.at("girdle_elevation_start")[0];
  r.elevation_slope = s.at("girdle_elevation_slope")[0];
  r.protraction_start = s.at("protraction_start")[0];
  r.protraction_slope = s.at("protraction_slope")[0];
  return r;
}

PostureRanges ReadRanges(const Settings& s) {
  PostureRanges r;
  const char* const names[7] = {"plane_of_elevation", "elevation",     "axial_rotation", "elbow_flexion",
                                "forearm_rotation",   "wrist_flexion", "wrist_deviation"};
  for (int k = 0; k < 7; ++k) r.ranges[k] = {s.at(names[k])[0], s.at(names[k])[1]};
  r.moves_wrist = std::any_of(r.ranges.begin() + 4, r.ranges.end(), [](const std::array<double, 2>& x) { return x[0] != 0 || x[1] != 0; });
  return r;
}

FollowingTargets ReadFollowingTargets(const Settings& s) {
  FollowingTargets f{ReadTargetSet(s), ReadRanges(s), {}, ReadRhythm(s), std::nullopt};
  f.limits = ReadLimits(s, f.targets ? f.targets->MovesWrist() : f.ranges.moves_wrist);
  // Given targets, the ranges are unused: the grid covers the targets and home only.
  const std::array<std::array<double, 2>, 4> shoulder = f.ranges.Shoulder();
  f.reach_grid = f.targets ? ReadReachGrid(s, nullptr, &*f.targets, f.limits) : ReadReachGrid(s, &shoulder, nullptr, f.limits);
  return f;
}

std::vector<SettingSpec> RangeSettings() {
  // Each range within the anatomical limits (Table 3's human column where it has one).
  return {IntervalSetting("plane_of_elevation", Quantity::kAngle, 0.0, 90 * kDeg,
                          "ISB plane of elevation of the targets (Table 3's abduction plane 0 to its flexion plane 90 "
                          "deg; -90 deg is extension, 180 deg across the body)",
                          -90 * kDeg, 180 * kDeg),
          IntervalSetting("elevation", Quantity::kAngle, 0.0, 180 * kDeg,
                          "ISB humeral elevation of the targets (Table 3's human limit: 180 deg)", 0.0, 180 * kDeg),
          IntervalSetting("axial_rotation", Quantity::kAngle, -90 * kDeg, 80 * kDeg,
                          "axial rotation of the targets, internal > 0, from a plain swing in the plane of elevation "
                          "(ISB's third angle plus the plane; Table 3's human limits)", -90 * kDeg,
                          80 * kDeg),
          IntervalSetting("elbow_flexion", Quantity::kAngle, -5 * kDeg, 145 * kDeg,
                          "elbow flexion of the targets (Table 3's human limits)", -5 * kDeg, 145 * kDeg),
          IntervalSetting("forearm_rotation", Quantity::kAngle, -85 * kDeg, 75 * kDeg,
                          "forearm rotation of the targets, pronation > 0 from the palm towards the body (Table 3's "
                          "human limits); [0, 0] with the wrist's two: the wrist is not checked",
                          -85 * kDeg, 75 * kDeg),
          IntervalSetting("wrist_flexion", Quantity::kAngle, -70 * kDeg, 85 * kDeg,
                          "wrist flexion of the targets, > 0 towards the palm (Table 3's human limits)", -70 * kDeg,
                          85 * kDeg),
          IntervalSetting("wrist_deviation", Quantity::kAngle, -40 * kDeg, 20 * kDeg,
                          "wrist radial deviation of the targets (Table 3's abduction) > 0, ulnar < 0 (Table 3's "
                          "human limits)",
                          -40 * kDeg, 20 * kDeg)};
}

std::vector<SettingSpec> TargetSettings() {
  return {
      TableSetting("targets_file",
                   {{"path", Quantity::kDimensionless, -1, 1e9, -1.0, true},
                    {"plane_of_elevation", Quantity::kAngle, -90 * kDeg, 180 * kDeg, std::nullopt},
                    {"elevation", Quantity::kAngle, 0.0, 180 * kDeg, std::nullopt},
                    {"axial_rotation", Quantity::kAngle, -90 * kDeg, 80 * kDeg, std::nullopt},
                    {"elbow_flexion", Quantity::kAngle, -5 * kDeg, 145 * kDeg, std::nullopt},
                    {"forearm_rotation", Quantity::kAngle, -85 * kDeg, 75 * kDeg, 0.0},
                    {"wrist_flexion", Quantity::kAngle, -70 * kDeg, 85 * kDeg, 0.0},
                    {"wrist_deviation", Quantity::kAngle, -40 * kDeg, 20 * kDeg, 0.0}},
                   "target postures and paths instead of the uniform ranges: one posture per row, ISB angles "
                   "within the anatomical limits (the forearm's and wrist's optional, neutral if absent); rows of "
                   "one path id (consecutive) are one path through those waypoints, path -1 or no path column a posture on its own (docs/exoskeleton.md)"),
      NumberSetting("path_step", Quantity::kAngle, 1 * kDeg,
                    "a path is checked at its waypoints and between them, no angle moving more than this",
                    0.01 * kDeg, 30 * kDeg),
      CountSetting("trajectory_samples", 0, 0,
                   "> 0: the human motion of the paper's mechanism on its joint trajectory (section 3.3), "
                   "at this many time steps, is one more target path",
                   100000),
      NumbersSetting("trajectory_start", Quantity::kAngle,
            {kPaperTrajectoryStart.begin(), kPaperTrajectoryStart.end()},
            "D-H angles of the paper's mechanism at the trajectory's start (section 3.3's theta0)",
            -std::numbers::pi, std::numbers::pi),
      NumbersSetting("trajectory_end", Quantity::kAngle, {kPaperTrajectoryEnd.begin(), kPaperTrajectoryEnd.end()},
            "D-H angles at its end (section 3.3's thetaf)", -std::numbers::pi, std::numbers::pi)};
}

std::vector<SettingSpec> LimitSettings() {
  std::vector<SettingSpec> l{
      ChoiceSetting("hand_connection", {"rigid", "handle"}, 1,
                    "how the hand is held at Table 2's frame 11: \"rigid\" (strapped as printed: the wrist's two joints "
                    "give two hand rotations, and a target needing a third is not followed) or \"handle\" (a passive "
                    "revolute through the wrist centre, exoskeleton.arm's handle_axis_*: three); docs/exoskeleton.md"),
      NumberSetting("min_gh_determinant", Quantity::kDimensionless, 0.1,
                    "a posture with the GH joint's |det J| below this counts as singular", 0.0, 1.0),
      NumberSetting("min_manipulability", Quantity::kDimensionless, 0.0,
                    "> 0: a posture whose whole-arm manipulability at the handle (sqrt(det(J J^T)), linear rows "
                    "over l6 + l7, the wrist where the follower puts it) is below this is not followed either",
                    0.0, 10.0),
      NumberSetting("smooth_manipulability", Quantity::kDimensionless, 0.005,
                    "sigmoid width of the manipulability's margin (smooth)", 1e-6, 1.0),
      NumberSetting("smooth_angle", Quantity::kAngle, 5 * kDeg, "sigmoid width of the angular margins (smooth)",
                    1e-6, std::numbers::pi),
      NumberSetting("smooth_length", Quantity::kLength, 0.005, "sigmoid width of the sliders' margins (smooth)",
                    1e-6, 1.0),
      NumberSetting("smooth_determinant", Quantity::kDimensionless, 0.05,
                    "sigmoid width of the GH determinant's margin (smooth)", 1e-6, 1.0)};
  const ClearanceModel m;
  l.push_back(ChoiceSetting("clearance", {"off", "on"}, 0,
                            "\"on\": a posture is followed only if the mechanism keeps min_clearance from the wearer's "
                            "torso, neck, head and arm and from itself (capsules; docs/exoskeleton.md, \"Clearance to the "
                            "wearer's body\")"));
  l.push_back(NumberSetting("min_clearance", Quantity::kLength, 0.0,
                            "the least distance a link may keep from the body or another link (clearance = \"on\")", 0.0, 0.2));
  for (const ClearanceSize& c : kClearanceSizes) {
    l.push_back(NumberSetting(c.name, Quantity::kLength, m.*c.field,
                              std::string(c.what) + " (clearance = \"on\"; an assumption)", c.lower, c.upper));
  }
  return l;
}

std::vector<SettingSpec> RhythmSettings() {
  return {
      NumberSetting("girdle_elevation_start", Quantity::kAngle, 30 * kDeg,
                    "Klopcar & Lenarcic (2006): 0.31 phi - 9.3 deg", -std::numbers::pi, std::numbers::pi),
      NumberSetting("girdle_elevation_slope", Quantity::kDimensionless, 0.31,
                    "from the humeral elevation given by its start", -10, 10),
      NumberSetting("protraction_start", Quantity::kAngle, 70 * kDeg,
                    "Klopcar & Lenarcic (2006): -0.21 phi + 14.7 deg", -std::numbers::pi, std::numbers::pi),
      NumberSetting("protraction_slope", Quantity::kDimensionless, -0.21,
                    "from the humeral elevation given by its start", -10, 10)};
}

}  // namespace rehabopt::exoskeleton
