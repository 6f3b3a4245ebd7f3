// The `compatibility` evaluator (evaluators/exoskeleton/compatibility.cpp): deterministic
// for any thread count, its share against an independent recount, its smooth companion's
// limit, and the GH offset moving the singular postures as the singularity analysis says.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <Eigen/LU>
#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>
#include <numbers>
#include <random>
#include <string>

#include "evaluators/analysis.hpp"
#include "evaluators/registry.hpp"
#include "problems/registry.hpp"
#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/arm_follower.hpp"
#include "problems/exoskeleton/arm_targets.hpp"
#include "problems/exoskeleton/body_clearance.hpp"

namespace rehabopt::exoskeleton {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

std::size_t Index(const std::string& name) {
  const int i = SmallestProblem("exoskeleton.arm")->IndexOf(name);
  if (i < 0) throw std::invalid_argument("no arm parameter " + name);
  return static_cast<std::size_t>(i);
}

// exo_workspace.toml's arm, every other parameter at its default.
std::vector<double> StudyArm() {
  std::vector<double> p{0.0, 0.15, 0.15, 90 * kDeg, 0.0, 0.3215, 0.2435, 0.05, 0.0, -0.08};
  for (std::size_t i = p.size(); i < ArmParameters().size(); ++i) p.push_back(*ArmParameters()[i].default_value);
  return p;
}

// Stops and strokes out of the way: only the GH joint's reach and determinant decide.
std::vector<double> Unlimited(std::vector<double> p) {
  for (const AnatomicalJoint& j : ArmJointTable()) {
    p[Index(std::string(j.name) + "_lower")] = -std::numbers::pi;
    p[Index(std::string(j.name) + "_upper")] = std::numbers::pi;
  }
  for (const char* s : {"p1_lower", "p2_lower"}) p[Index(s)] = -0.5;
  for (const char* s : {"p1_upper", "p2_upper"}) p[Index(s)] = 0.5;
  return p;
}

std::vector<double> Eval(const Settings& s, const std::vector<double>& p) {
  const auto e = FindEvaluator("compatibility")->Make(s);
  std::vector<double> out(e->outputs().size());
  const EvalStatus status = e->Eval(p, out);
  EXPECT_TRUE(status.ok()) << status.message;
  return out;
}

std::vector<double> EvalOnThreads(const Settings& s, const std::vector<double>& p, int threads) {
  tbb::global_control c(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  return Eval(s, p);
}

// The evaluator's defaults with the forearm and wrist held neutral: the shoulder's tests.
Settings ShoulderDefaults() {
  Settings s = FindEvaluator("compatibility")->Defaults();
  for (const char* k : {"forearm_rotation", "wrist_flexion", "wrist_deviation"}) s[k] = {0.0, 0.0};
  return s;
}

std::size_t Output(const std::string& name) {
  const auto e = FindEvaluator("compatibility")->Make(FindEvaluator("compatibility")->Defaults());
  for (std::size_t i = 0; i < e->outputs().size(); ++i) {
    if (e->outputs()[i].name == name) return i;
  }
  throw std::invalid_argument(name);
}

// The whole arm, forearm and wrist drawn over Table 3's human ranges, the hand on its handle.
TEST(Compatibility, SameNumbersForAnyThreadCountAndAgainstAnIndependentRecount) {
  Settings s = FindEvaluator("compatibility")->Defaults();
  s["samples"] = {20000};
  const std::vector<double> p = StudyArm();
  const std::vector<double> one = EvalOnThreads(s, p, 1), two = EvalOnThreads(s, p, 2);
  EXPECT_EQ(one, two);  // bit for bit, the smooth mean included
  EXPECT_EQ(Eval(s, p), one);  // common random numbers
  // An independent recount: other random numbers, the follower's raw output checked against
  // the design's limits here.
  const ArmDimensions d = ArmFrom(p);
  const ArmFollower follower(d, GirdleRhythm{});
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> plane(0, 90 * kDeg), elevation(0, 180 * kDeg), rotation(-90 * kDeg, 80 * kDeg),
      elbow(-5 * kDeg, 145 * kDeg), forearm(-85 * kDeg, 75 * kDeg), flexion(-70 * kDeg, 85 * kDeg),
      deviation(-40 * kDeg, 20 * kDeg);
  const int n = 40000;
  int followed = 0;
  for (int i = 0; i < n; ++i) {
    const PostureFollow f = follower.Follow(
        {plane(rng), elevation(rng), rotation(rng), elbow(rng), forearm(rng), flexion(rng), deviation(rng)});
    bool ok = f.reachable && !f.open && std::abs(f.gh_determinant) >= 0.1 && f.wrist_reachable &&
              f.handle >= d.handle_joint_lower && f.handle <= d.handle_joint_upper;
    for (int j = 0; ok && j < kArmJoints; ++j) ok = f.anatomical[j] >= d.stop_lower[j] && f.anatomical[j] <= d.stop_upper[j];
    ok = ok && f.p1 >= d.p1_lower && f.p1 <= d.p1_upper && f.p2 >= d.p2_lower && f.p2 <= d.p2_upper;
    followed += ok;
  }
  const double recount = static_cast<double>(followed) / n;
  const double fraction = one[Output("fraction")], se = one[Output("standard_error")];
  EXPECT_NEAR(se, std::sqrt(fraction * (1 - fraction) / 20000), 1e-15);
  EXPECT_NEAR(fraction, recount, 4 * std::hypot(se, std::sqrt(recount * (1 - recount) / n)));
  EXPECT_GT(fraction, 0.05);
  EXPECT_LT(fraction, 0.95);
}

// The smooth output is a mean of products of sigmoids: it lies in (0, 1) and tends to the
// share as the widths shrink.
TEST(Compatibility, SmoothTendsToTheShareAsTheWidthsShrink) {
  Settings s = ShoulderDefaults();
  s["samples"] = {8192};
  const std::vector<double> p = StudyArm();
  const std::vector<double> wide = Eval(s, p);
  s["smooth_angle"] = {1e-6};
  s["smooth_length"] = {1e-6};
  s["smooth_determinant"] = {1e-6};
  const std::vector<double> sharp = Eval(s, p);
  EXPECT_GT(wide[Output("smooth")], 0.0);
  EXPECT_LT(wide[Output("smooth")], 1.0);
  EXPECT_EQ(sharp[Output("fraction")], wide[Output("fraction")]);
  EXPECT_NEAR(sharp[Output("smooth")], sharp[Output("fraction")], 2.0 / 8192);
}

// Issue 2's analysis: the orthogonal GH joint is singular with the arm forward and
// horizontal (axis 1 along the humerus), the paper's offset moves that singularity past
// 139 deg of flexion and brings one to 40.9 deg of extension. With the stops and strokes
// out of the way and the girdle still (so that P2 is not asked to take up a rise with the
// arm horizontal), targets around each place show it the same way.
TEST(Compatibility, TheOffsetMovesTheSingularPosturesAsTheAnalysisSays) {
  Settings s = ShoulderDefaults();
  s["samples"] = {8192};
  s["axial_rotation"] = {-10 * kDeg, 10 * kDeg};
  s["elbow_flexion"] = {0, 10 * kDeg};
  s["girdle_elevation_slope"] = {0.0};
  s["protraction_slope"] = {0.0};
  std::vector<double> orthogonal = Unlimited(StudyArm()), paper = Unlimited(StudyArm());
  orthogonal[Index("alpha")] = 0, orthogonal[Index("beta")] = 0;
  // Forward flexion around 90 deg.
  s["plane_of_elevation"] = {85 * kDeg, 95 * kDeg};
  s["elevation"] = {80 * kDeg, 100 * kDeg};
  const std::vector<double> o_forward = Eval(s, orthogonal), p_forward = Eval(s, paper);
  EXPECT_GT(o_forward[Output("singular")], 0.3);
  EXPECT_LT(o_forward[Output("singularity_distance")], 0.5 * kDeg);
  EXPECT_EQ(p_forward[Output("singular")], 0.0);
  EXPECT_GT(p_forward[Output("singularity_distance")], 10 * kDeg);
  // Extension around 40.9 deg.
  s["plane_of_elevation"] = {-90 * kDeg, -80 * kDeg};
  s["elevation"] = {35 * kDeg, 47 * kDeg};
  const std::vector<double> o_back = Eval(s, orthogonal), p_back = Eval(s, paper);
  EXPECT_EQ(o_back[Output("singular")], 0.0);
  EXPECT_GT(p_back[Output("singular")], 0.02);  // 4.6 % of this box lies within |det J| < 0.1 of it
  EXPECT_LT(p_back[Output("singularity_distance")], 0.5 * kDeg);
  EXPECT_GT(o_back[Output("fraction")], p_back[Output("fraction")]);
}

// Rows of targets_file: path, plane of elevation, elevation, axial rotation, elbow (rad).
// targets_file's rows: path and the four shoulder and elbow angles, the forearm and wrist
// neutral (as a file without their columns gives).
std::vector<double> Rows(std::initializer_list<std::array<double, 5>> rows) {
  std::vector<double> v;
  for (const auto& r : rows) {
    v.insert(v.end(), r.begin(), r.end());
    v.insert(v.end(), 3, 0.0);
  }
  return v;
}

// Given targets: the share of them followed, against a recount of lone postures with the
// follower's raw output, exact (no standard error), the same on 1 and 2 threads.
TEST(Compatibility, GivenPosturesAreCountedExactly) {
  Settings s = ShoulderDefaults();
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> plane(0, 90 * kDeg), elevation(0, 120 * kDeg), rotation(-90 * kDeg, 80 * kDeg),
      elbow(-5 * kDeg, 145 * kDeg);
  std::vector<double> rows;
  std::vector<ArmPosture> postures;
  for (int i = 0; i < 3000; ++i) {
    postures.push_back({plane(rng), elevation(rng), rotation(rng), elbow(rng)});
    const ArmPosture& a = postures.back();
    rows.insert(rows.end(), {-1.0, a.plane_of_elevation, a.elevation, a.axial_rotation, a.elbow_flexion, 0, 0, 0});
  }
  s["targets_file"] = rows;
  const std::vector<double> p = StudyArm();
  const std::vector<double> one = EvalOnThreads(s, p, 1), two = EvalOnThreads(s, p, 2);
  EXPECT_EQ(one, two);
  const ArmDimensions d = ArmFrom(p);
  const ArmFollower follower(d, GirdleRhythm{});
  int followed = 0;
  for (const ArmPosture& a : postures) {
    const PostureFollow f = follower.Follow(a);
    bool ok = f.reachable && !f.open && std::abs(f.gh_determinant) >= 0.1;
    for (int j = 0; ok && j < kArmJoints; ++j) ok = f.anatomical[j] >= d.stop_lower[j] && f.anatomical[j] <= d.stop_upper[j];
    followed += ok && f.p1 >= d.p1_lower && f.p1 <= d.p1_upper && f.p2 >= d.p2_lower && f.p2 <= d.p2_upper;
  }
  EXPECT_EQ(one[Output("fraction")], followed / 3000.0);
  EXPECT_EQ(one[Output("standard_error")], 0.0);
  EXPECT_GT(followed, 300);
  EXPECT_LT(followed, 2700);
}

// clearance = "on": the shares, the least clearance and each link's share against a recount
// with the follower and the body's capsules (problems/exoskeleton/body_clearance.hpp) on the
// same given postures, exactly, measured at the postures within every other limit; off, nothing is measured; a larger min_clearance touches
// more; a person of the population file is sized by their own upper arm and forearm.
TEST(Compatibility, TheWearersClearanceIsCountedAgainstARecount) {
  Settings s = ShoulderDefaults();
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> plane(0, 90 * kDeg), elevation(0, 150 * kDeg), rotation(-90 * kDeg, 80 * kDeg),
      elbow(-5 * kDeg, 145 * kDeg), low(0, 30 * kDeg), inward(30 * kDeg, 75 * kDeg), bent(60 * kDeg, 130 * kDeg);
  std::vector<double> rows;
  std::vector<ArmPosture> postures;
  for (int i = 0; i < 3000; ++i) {
    // Every other posture the hand towards the belly, where the forearm link meets the torso.
    postures.push_back(i % 2 ? ArmPosture{plane(rng), low(rng), inward(rng), bent(rng)}
                             : ArmPosture{plane(rng), elevation(rng), rotation(rng), elbow(rng)});
    const ArmPosture& a = postures.back();
    rows.insert(rows.end(), {-1.0, a.plane_of_elevation, a.elevation, a.axial_rotation, a.elbow_flexion, 0, 0, 0});
  }
  s["targets_file"] = rows;
  const std::vector<double> p = StudyArm();
  const std::vector<double> off = Eval(s, p);
  EXPECT_EQ(off[Output("touching_body")], 0.0);
  EXPECT_EQ(off[Output("min_clearance")], 0.0);
  EXPECT_EQ(off[Output("clearance_smooth")], 1.0);
  s["clearance"] = {1};
  const std::vector<double> on = EvalOnThreads(s, p, 1);
  EXPECT_EQ(EvalOnThreads(s, p, 2), on);

  const ArmDimensions d = ArmFrom(p);
  const ArmFollower follower(d, GirdleRhythm{});
  const BodyClearance body(follower, ClearanceModel{}, d.upper_arm, d.forearm);
  int followed = 0, touching = 0;
  std::array<int, BodyClearance::kLinks> by_link{};
  double least = INFINITY;
  for (const ArmPosture& a : postures) {
    const PostureFollow f = follower.Follow(a);
    bool ok = f.reachable && !f.open && std::abs(f.gh_determinant) >= 0.1;
    for (int j = 0; ok && j < kArmJoints; ++j) ok = f.anatomical[j] >= d.stop_lower[j] && f.anatomical[j] <= d.stop_upper[j];
    ok = ok && f.p1 >= d.p1_lower && f.p1 <= d.p1_upper && f.p2 >= d.p2_lower && f.p2 <= d.p2_upper;
    if (!ok) continue;  // measured only within every other limit
    const BodyClearance::Nearest n = body.Clearance(a, f);
    touching += n.clearance < 0;
    for (int k = 0; k < BodyClearance::kLinks; ++k) by_link[k] += n.link_within[k];
    least = std::min(least, n.clearance);
    followed += n.clearance >= 0;
  }
  EXPECT_EQ(on[Output("fraction")], followed / 3000.0);
  EXPECT_EQ(on[Output("touching_body")], touching / 3000.0);
  EXPECT_EQ(on[Output("min_clearance")], least);
  for (int k = 0; k < BodyClearance::kLinks; ++k) {
    EXPECT_EQ(on[Output(std::string("touching_") + BodyClearance::LinkName(k))], by_link[k] / 3000.0) << k;
  }
  EXPECT_GT(touching, 30);  // the test sees both outcomes
  EXPECT_LT(on[Output("fraction")], off[Output("fraction")]);
  EXPECT_LT(on[Output("clearance_smooth")], 1.0);
  EXPECT_LT(on[Output("smooth")], off[Output("smooth")]);

  s["min_clearance"] = {0.02};
  const std::vector<double> wider = Eval(s, p);
  EXPECT_GT(wider[Output("touching_body")], on[Output("touching_body")]);
  EXPECT_LT(wider[Output("fraction")], on[Output("fraction")]);

  // Two people of other sizes: each sized alone, the pair their mean and their least.
  s["min_clearance"] = {0.0};
  std::vector<std::vector<double>> single;
  for (const double upper_arm : {0.30, 0.34}) {
    s["population_file"] = {upper_arm, d.forearm, 0.0};
    single.push_back(Eval(s, p));
  }
  EXPECT_NE(single[0][Output("touching_body")], single[1][Output("touching_body")]);
  s["population_file"] = {0.30, d.forearm, 0.0, 0.34, d.forearm, 0.0};
  const std::vector<double> pair = Eval(s, p);
  EXPECT_NEAR(pair[Output("touching_body")], 0.5 * (single[0][Output("touching_body")] + single[1][Output("touching_body")]), 1e-15);
  EXPECT_EQ(pair[Output("min_clearance")], std::min(single[0][Output("min_clearance")], single[1][Output("min_clearance")]));

  // A person too small for the torso's radius is refused when the evaluator is made, by name.
  s["population_file"] = {0.30, d.forearm, 0.0, 0.16, 0.2, 0.0};
  try {
    FindEvaluator("compatibility")->Make(s);
    ADD_FAILURE() << "a torso wider than the person was accepted";
  } catch (const SettingError& e) {
    EXPECT_EQ(e.setting(), "torso_radius");
    EXPECT_NE(std::string(e.what()).find("population_file, row 2"), std::string::npos) << e.what();
  }
}

// The hand connection decides what the wrist follows, at one shoulder posture (30 deg of
// abduction, elbow at 90 deg) and four hands: deviation alone (theta9) and forearm rotation
// alone (theta10) need no handle turn; flexion needs a third rotation, which only the handle
// gives, within its range; 60 deg of pronation takes theta10 beyond Table 3's 20 deg.
TEST(Compatibility, TheHandConnectionDecidesWhatTheWristFollows) {
  Settings s = ShoulderDefaults();
  auto hand = [](double forearm, double flexion, double deviation) {
    return std::vector<double>{-1, 0, 30 * kDeg, 0, 90 * kDeg, forearm * kDeg, flexion * kDeg, deviation * kDeg};
  };
  std::vector<double> rows;
  for (const auto& r : {hand(0, 0, -30), hand(-30, 0, 0), hand(0, 30, 0), hand(60, 0, 0)}) rows.insert(rows.end(), r.begin(), r.end());
  s["targets_file"] = rows;
  std::vector<double> p = StudyArm();
  const std::vector<double> handle = Eval(s, p);
  EXPECT_EQ(handle[Output("fraction")], 0.75);
  EXPECT_EQ(handle[Output("beyond_wrist_abduction")], 0.25);
  EXPECT_EQ(handle[Output("needs_third_rotation")], 0.0);
  EXPECT_EQ(handle[Output("beyond_handle_joint")], 0.0);
  s["hand_connection"] = {0};  // rigid
  const std::vector<double> rigid = Eval(s, p);
  EXPECT_EQ(rigid[Output("fraction")], 0.5);
  EXPECT_EQ(rigid[Output("needs_third_rotation")], 0.25);
  EXPECT_EQ(rigid[Output("beyond_wrist_abduction")], 0.25);
  // A handle joint of +-20 deg stops the 30 deg of flexion.
  s["hand_connection"] = {1};
  const auto& names = ArmParameters();
  for (std::size_t i = 0; i < names.size(); ++i) {
    if (names[i].name == "handle_joint_lower") p[i] = -20 * kDeg;
    if (names[i].name == "handle_joint_upper") p[i] = 20 * kDeg;
  }
  const std::vector<double> narrow = Eval(s, p);
  EXPECT_EQ(narrow[Output("fraction")], 0.5);
  EXPECT_EQ(narrow[Output("beyond_handle_joint")], 0.25);
  // Over Table 3's human ranges a rigid hand follows nothing: every drawn hand has some
  // flexion, which needs the third rotation.
  Settings ranges = FindEvaluator("compatibility")->Defaults();
  ranges["samples"] = {2000};
  ranges["hand_connection"] = {0};
  const std::vector<double> none = Eval(ranges, StudyArm());
  EXPECT_EQ(none[Output("fraction")], 0.0);
  EXPECT_EQ(none[Output("needs_third_rotation")], 1.0);
  // With the forearm and the wrist neutral nothing of the wrist is checked: the shoulder
  // posture alone is followed.
  s["targets_file"] = Rows({{-1, 0, 30 * kDeg, 0, 90 * kDeg}});
  EXPECT_EQ(Eval(s, p)[Output("fraction")], 1.0);
}

// With a whole-arm manipulability threshold, a posture otherwise followed counts only if
// sqrt(det(J J^T)) (linear rows over l6 + l7) reaches it: against a recount with the
// determinant itself (the evaluator takes singular values), at the recount's median.
TEST(Compatibility, AWholeArmManipulabilityThresholdIsApplied) {
  Settings s = ShoulderDefaults();
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> plane(0, 90 * kDeg), elevation(0, 60 * kDeg), rotation(-60 * kDeg, 60 * kDeg),
      elbow(0, 130 * kDeg);
  std::vector<double> rows;
  const std::vector<double> p = StudyArm();
  const ArmDimensions d = ArmFrom(p);
  const ArmFollower follower(d, GirdleRhythm{});
  std::vector<double> followed_manipulability;
  std::vector<std::pair<bool, double>> postures;  // followed without the threshold, manipulability
  for (int i = 0; i < 2000; ++i) {
    const ArmPosture a{plane(rng), elevation(rng), rotation(rng), elbow(rng)};
    rows.insert(rows.end(), {-1.0, a.plane_of_elevation, a.elevation, a.axial_rotation, a.elbow_flexion, 0, 0, 0});
    const PostureFollow f = follower.Follow(a);
    bool ok = f.reachable && !f.open && std::abs(f.gh_determinant) >= 0.1;
    for (int j = 0; ok && j < kArmJoints; ++j) ok = f.anatomical[j] >= d.stop_lower[j] && f.anatomical[j] <= d.stop_upper[j];
    ok = ok && f.p1 >= d.p1_lower && f.p1 <= d.p1_upper && f.p2 >= d.p2_lower && f.p2 <= d.p2_upper;
    ArmPose pose;
    ArmForwardKinematics(d, f.q, pose);
    Eigen::Matrix<double, 6, kArmJoints> jac = ArmJacobian(pose);
    jac.topRows<3>() /= d.upper_arm + d.forearm;
    const double m = std::sqrt(std::max(0.0, (jac * jac.transpose()).determinant()));
    postures.push_back({ok, m});
    if (ok) followed_manipulability.push_back(m);
  }
  ASSERT_GT(followed_manipulability.size(), 200u);
  std::nth_element(followed_manipulability.begin(), followed_manipulability.begin() + followed_manipulability.size() / 2,
                   followed_manipulability.end());
  const double threshold = followed_manipulability[followed_manipulability.size() / 2];
  int followed = 0;
  for (const auto& [ok, m] : postures) followed += ok && m >= threshold * (1 + 1e-9);
  s["targets_file"] = rows;
  s["min_manipulability"] = {threshold};
  const std::vector<double> out = Eval(s, p);
  EXPECT_NEAR(out[Output("fraction")] * 2000, followed, 1.0);  // the posture at the median itself may go either way
  EXPECT_GT(out[Output("low_manipulability")], 0.0);
  s["min_manipulability"] = {0.0};
  EXPECT_EQ(Eval(s, p)[Output("low_manipulability")], 0.0);
}

// A path counts only if every posture along it is. Forward flexion from 100 to 170 deg
// passes the paper's singularity at 139.1 deg: both ends are followed as lone postures, the
// path between them is not, and what stops it is the singularity; the orthogonal joint
// (singular at 90 deg, not on this path) follows it. Stops and strokes out of the way, the
// girdle still.
TEST(Compatibility, APathCountsOnlyIfEveryPostureAlongItIsFollowed) {
  Settings s = ShoulderDefaults();
  s["girdle_elevation_slope"] = {0.0};
  s["protraction_slope"] = {0.0};
  std::vector<double> paper = Unlimited(StudyArm()), orthogonal = paper;
  orthogonal[Index("alpha")] = 0, orthogonal[Index("beta")] = 0;
  s["targets_file"] = Rows({{-1, 90 * kDeg, 100 * kDeg, 0, 0}, {-1, 90 * kDeg, 170 * kDeg, 0, 0}});
  const std::vector<double> ends = Eval(s, paper);
  EXPECT_EQ(ends[Output("fraction")], 1.0);
  s["targets_file"] = Rows({{7, 90 * kDeg, 100 * kDeg, 0, 0}, {7, 90 * kDeg, 170 * kDeg, 0, 0}});
  const std::vector<double> path = Eval(s, paper);
  EXPECT_EQ(path[Output("fraction")], 0.0);
  EXPECT_EQ(path[Output("singular")], 1.0);
  EXPECT_EQ(path[Output("unreachable")], 0.0);
  EXPECT_LT(path[Output("smooth")], ends[Output("smooth")]);
  EXPECT_EQ(Eval(s, orthogonal)[Output("fraction")], 1.0);
  // Checked at most every 30 deg (100, 123, 147, 170), the path misses the singular band: path_step matters.
  s["path_step"] = {30 * kDeg};
  EXPECT_EQ(Eval(s, paper)[Output("fraction")], 1.0);
}

// Issue 31: a posture counts only if the mechanism can move to it from the hanging arm
// through followed postures. On one arc from the hanging arm (one plane of elevation, the
// rotation and the elbow fixed, the girdle still), whatever lies past the first posture the
// design does not follow -- the singular band that begins at 133.0 deg on the way to the
// paper's singularity at 139.1 deg of flexion, at 34.8 deg before its 40.9 deg of
// extension, at 84.3 deg before the orthogonal joint's 90 deg of flexion -- is cut off,
// though it is followed on its own. The oracle walks the arc at 0.01 deg with the follower;
// the grid (0.5 deg) may blur the cut by a cell.
TEST(Compatibility, BeyondTheFirstUnfollowedPostureFromHomeNothingIsFollowed) {
  struct Arc {
    double alpha, beta, plane, top, cut;  // deg
  };
  double cut_off = 0;
  for (const Arc& arc : {Arc{30, 45, 90, 180, 132.97}, Arc{30, 45, -90, 90, 34.76}, Arc{0, 0, 90, 180, 84.27}}) {
    SCOPED_TRACE(testing::Message() << "(" << arc.alpha << ", " << arc.beta << ") in the plane " << arc.plane);
    Settings s = ShoulderDefaults();
    s["samples"] = {100000};
    s["girdle_elevation_slope"] = {0.0};
    s["protraction_slope"] = {0.0};
    s["plane_of_elevation"] = {arc.plane * kDeg, arc.plane * kDeg};
    s["elevation"] = {0, arc.top * kDeg};
    s["axial_rotation"] = {0, 0};
    s["elbow_flexion"] = {0, 0};
    std::vector<double> p = Unlimited(StudyArm());
    p[Index("alpha")] = arc.alpha * kDeg, p[Index("beta")] = arc.beta * kDeg;
    const ArmFollower follower(ArmFrom(p), GirdleRhythm{0, 0, 0, 0});
    double first_cut = INFINITY, followed = 0;
    const int steps = static_cast<int>(arc.top * 100);
    for (int i = 0; i <= steps; ++i) {
      const double e = arc.top * kDeg * i / steps;
      const PostureFollow f = follower.Follow({arc.plane * kDeg, e, 0, 0});
      const bool ok = f.reachable && !f.open && std::abs(f.gh_determinant) >= 0.1;
      if (!ok) first_cut = std::min(first_cut, e);
      followed += ok;
    }
    ASSERT_TRUE(std::isfinite(first_cut));
    EXPECT_NEAR(first_cut / kDeg, arc.cut, 0.01);  // the |det J_GH| < 0.1 band begins
    const double along = first_cut / (arc.top * kDeg), on_their_own = followed / (steps + 1);
    const std::vector<double> alone = Eval(s, p);
    s["reach_step"] = {0.5 * kDeg};
    const std::vector<double> reached = Eval(s, p);
    const double se = 4 * std::sqrt(0.25 / 100000), cell = 0.5 / arc.top;
    EXPECT_NEAR(alone[Output("fraction")], on_their_own, se);
    EXPECT_EQ(alone[Output("disconnected")], 0.0);
    EXPECT_NEAR(reached[Output("fraction")], along, se + cell);
    EXPECT_NEAR(reached[Output("disconnected")], alone[Output("fraction")] - reached[Output("fraction")], 1e-12);
    cut_off = std::max(cut_off, reached[Output("disconnected")]);
  }
  EXPECT_GT(cut_off, 0.1);  // some arc goes on past its cut
}

// near_singular and singular_set_distance against an independent look at the singular
// set: the two circles of humerus directions at 90 deg -+ t from GH axis 1 (t: row 3's
// twist), sampled every 0.05 deg, and each direction's least angle to them.
TEST(Compatibility, NearSingularIsTheShareWithinTheMarginOfTheSingularSet) {
  Settings s = ShoulderDefaults();
  s["samples"] = {4096};
  s["singular_margin"] = {10 * kDeg};
  s["plane_of_elevation"] = {-90 * kDeg, 180 * kDeg};
  const std::vector<double> p = StudyArm();
  const std::vector<double> out = Eval(s, p);
  const ArmDimensions d = ArmFrom(p);
  const GhJointSolver gh(GhRowsFor(d.gh_alpha, d.gh_beta));
  const Eigen::Vector3d a1 = gh.axis1(), u = a1.unitOrthogonal(), v = a1.cross(u);
  std::vector<Eigen::Vector3d> circle;
  for (const double polar : {std::numbers::pi / 2 - gh.twist(), std::numbers::pi / 2 + gh.twist()}) {
    for (int k = 0; k < 7200; ++k) {
      const double psi = 2 * std::numbers::pi * k / 7200;
      circle.push_back(std::cos(polar) * a1 + std::sin(polar) * (std::cos(psi) * u + std::sin(psi) * v));
    }
  }
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> plane(-90 * kDeg, 180 * kDeg), elevation(0, 180 * kDeg);
  auto distance = [&](const ArmPosture& a) {
    Eigen::Vector3d up, axis;
    HumerusAxes(a, up, axis);
    const Eigen::Vector3d h(up.x(), -up.z(), up.y());  // frame 1: (x, y, z)_1 = (x, -z, y)_base
    double least = INFINITY;
    for (const Eigen::Vector3d& c : circle) least = std::min(least, std::acos(std::clamp(c.dot(h), -1.0, 1.0)));
    return least;
  };
  const int n = 4000;
  int near = 0;
  for (int i = 0; i < n; ++i) near += distance({plane(rng), elevation(rng), 0, 0}) < 10 * kDeg;
  const double expected = static_cast<double>(near) / n;
  EXPECT_GT(expected, 0.05);
  EXPECT_NEAR(out[Output("near_singular")], expected, 4 * std::sqrt(expected * (1 - expected) * (1.0 / n + 1.0 / 4096)));
  s["singular_margin"] = {0.0};
  EXPECT_EQ(Eval(s, p)[Output("near_singular")], 0.0);
  // Over given targets the least angle is exact, and so is where it is: 40 lone postures.
  std::vector<double> rows;
  double least = INFINITY;
  std::array<double, 2> at{};
  for (int i = 0; i < 40; ++i) {
    const ArmPosture a{plane(rng), elevation(rng), 0, 0};
    rows.insert(rows.end(), {-1, a.plane_of_elevation, a.elevation, 0, 0, 0, 0, 0});
    const double d = distance(a);
    if (d < least) least = d, at = {a.plane_of_elevation, a.elevation};
  }
  s["targets_file"] = rows;
  const std::vector<double> targets = Eval(s, p);
  EXPECT_NEAR(targets[Output("singular_set_distance")], least, 1e-3 * kDeg);
  EXPECT_EQ(targets[Output("singular_set_plane_of_elevation")], at[0]);
  EXPECT_EQ(targets[Output("singular_set_elevation")], at[1]);
}

TEST(Compatibility, BadTargetSetsAreRefusedNamingTheSetting) {
  const EvaluatorSpec* spec = FindEvaluator("compatibility");
  Settings s = spec->Defaults();
  s["targets_file"] = Rows({{1, 0, 0, 0, 0}, {2, 0, 10 * kDeg, 0, 0}, {1, 0, 20 * kDeg, 0, 0}});
  try {
    spec->Make(s);
    FAIL();
  } catch (const SettingError& e) {
    EXPECT_EQ(e.setting(), "targets_file");
    EXPECT_NE(std::string(e.what()).find("path 1 continues at row 3"), std::string::npos) << e.what();
  }
  s["targets_file"] = Rows({{1, 0, 0, 0, 0}, {1, 0, 180 * kDeg, 0, 145 * kDeg}});
  s["path_step"] = {0.01 * kDeg};
  EXPECT_NO_THROW(spec->Make(s));  // 18,001 postures
  s["targets_file"] = Rows({{-1, 0, 0, 0, 0}, {1, 0, 200 * kDeg, 0, 0}});
  EXPECT_THROW(spec->Make(s), SettingError);  // beyond the anatomical limit
  s = spec->Defaults();
  s["trajectory_samples"] = {1};
  EXPECT_THROW(spec->Make(s), SettingError);
  // A reach grid finer than 0.5 deg, or of more nodes than a design's evaluation can afford
  // (the elbow gridded too once the manipulability couples it), is refused at reach_step.
  auto reach_error = [&](double step, double min_manipulability) {
    Settings r = spec->Defaults();
    r["reach_step"] = {step * kDeg};
    r["min_manipulability"] = {min_manipulability};
    try {
      spec->Make(r);
    } catch (const SettingError& e) {
      EXPECT_EQ(e.setting(), "reach_step");
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(reach_error(0.1, 0).find("reach_step must be 0 (no check) or at least 0.5 deg"), std::string::npos);
  EXPECT_EQ(reach_error(1, 0), "no error");  // 91 x 181 x 171 nodes
  EXPECT_NE(reach_error(1, 0.01).find("the reach grid has 4.253e+08 nodes at reach_step 1 deg, more than 5000000"),
            std::string::npos)
      << reach_error(1, 0.01);
  EXPECT_EQ(reach_error(10, 0.01), "no error");
}

// A population: a person the links cannot fit scores 0, the mean and the worst say so and
// name the person; the shares of those who fit are the design's own (segment lengths do not
// enter the follower, only the fit); the adjustment every person would need is the largest
// length difference.
TEST(Compatibility, APopulationIsFittedByTheAdjustableLinks) {
  Settings s = ShoulderDefaults();
  s["samples"] = {8192};
  const std::vector<double> p = StudyArm();
  const ArmDimensions d = ArmFrom(p);
  const std::vector<double> alone = Eval(s, p);
  s["population_file"] = {d.upper_arm + 0.01, d.forearm - 0.02, 0.0, d.upper_arm + 0.05, d.forearm, 0.0};
  const std::vector<double> two = Eval(s, p);
  EXPECT_EQ(two[Output("fraction")], alone[Output("fraction")] / 2);
  EXPECT_EQ(two[Output("standard_error")], alone[Output("standard_error")] / 2);
  EXPECT_EQ(two[Output("worst_fraction")], 0.0);
  EXPECT_EQ(two[Output("worst_person")], 2.0);
  EXPECT_EQ(two[Output("fitting")], 0.5);
  EXPECT_NEAR(two[Output("needed_upper_arm_adjustment")], 0.05, 1e-15);
  EXPECT_NEAR(two[Output("needed_forearm_adjustment")], 0.02, 1e-15);
  EXPECT_EQ(two[Output("beyond_p2")], alone[Output("beyond_p2")]);  // the breakdown of those who fit
  for (const char* where : {"singular_set_distance", "singular_set_plane_of_elevation", "singular_set_elevation"}) {
    EXPECT_EQ(two[Output(where)], alone[Output(where)]) << where;  // the GH axes are everyone's
  }
  // 20 mm beyond the upper arm's adjustment, 30 mm within the forearm's: sigmoid(-4) sigmoid(6) of the smooth.
  EXPECT_NEAR(two[Output("worst_smooth")], alone[Output("smooth")] / (1 + std::exp(4.0)) / (1 + std::exp(-6.0)), 1e-12);
  EXPECT_LT(two[Output("smooth")], alone[Output("smooth")]);
  EXPECT_EQ(alone[Output("worst_fraction")], alone[Output("fraction")]);
  EXPECT_EQ(alone[Output("fitting")], 1.0);
  // A longer clavicle moves the GH centre further: the girdle chain opens for more postures
  // and fewer are followed.
  s["population_file"] = {d.upper_arm, d.forearm, 0.2};
  const std::vector<double> wide = Eval(s, p);
  EXPECT_GT(wide[Output("chain_open")], alone[Output("chain_open")] + 0.01);
  EXPECT_LT(wide[Output("fraction")], alone[Output("fraction")] - 0.01);
  s["population_file"] = {d.upper_arm, d.forearm, d.clavicle};
  EXPECT_EQ(Eval(s, p)[Output("beyond_p2")], alone[Output("beyond_p2")]);
  // The worst case is no better than any member, each member scored as a population of one;
  // the mean is theirs; 1 and 2 threads give the same numbers.
  s["population_file"] = {d.upper_arm, d.forearm, 0.13, d.upper_arm, d.forearm, 0.15, d.upper_arm, d.forearm, 0.17};
  const std::vector<double> three = EvalOnThreads(s, p, 1);
  EXPECT_EQ(EvalOnThreads(s, p, 2), three);
  double sum = 0, least = 1;
  for (const double clavicle : {0.13, 0.15, 0.17}) {
    s["population_file"] = {d.upper_arm, d.forearm, clavicle};
    const double member = Eval(s, p)[Output("fraction")];
    EXPECT_LE(three[Output("worst_fraction")], member) << clavicle;
    sum += member, least = std::min(least, member);
  }
  EXPECT_EQ(three[Output("worst_fraction")], least);
  EXPECT_NEAR(three[Output("fraction")], sum / 3, 1e-15);
  EXPECT_EQ(three[Output("worst_person")], 3.0);  // the longest clavicle: the most girdle motion
}

// A person's shares depend on the design's link lengths and adjustments only through the
// fit (smooth also through the fit's margins), so the evaluator keeps them per mechanism and
// body (KeptShares). Checked against fresh evaluators: two designs that differ only in their
// links, both fitting everyone, give the same shares with the clearance on; one evaluator
// asked about designs in turn, one of another GH offset among them, answers each as a fresh
// one does, bit for bit.
TEST(Compatibility, APersonsSharesAreKeptPerMechanismAndBody) {
  Settings s = ShoulderDefaults();
  s["samples"] = {4096};
  s["clearance"] = {1};
  s["population_file"] = {0.30, 0.22, 0.0, 0.34, 0.25, 0.0};
  const std::vector<double> p = StudyArm();
  std::vector<double> links = p, offset = p;
  links[Index("upper_arm")] = 0.31, links[Index("forearm")] = 0.235;
  links[Index("upper_arm_adjustment")] = 0.05, links[Index("forearm_adjustment")] = 0.04;
  offset[Index("alpha")] = 10 * kDeg;
  const std::vector<double> a = Eval(s, p), b = Eval(s, links), c = Eval(s, offset);
  ASSERT_EQ(a[Output("fitting")], 1.0);
  ASSERT_EQ(b[Output("fitting")], 1.0);
  for (const char* name : {"fraction", "min_clearance", "touching_body", "touching_forearm_link", "beyond_p2",
                           "worst_fraction", "worst_person"}) {
    EXPECT_EQ(a[Output(name)], b[Output(name)]) << name;
  }
  EXPECT_GT(a[Output("touching_body")], 0.0);  // the clearance is counted, for each person
  EXPECT_NE(a[Output("fraction")], c[Output("fraction")]);

  const auto e = FindEvaluator("compatibility")->Make(s);
  const std::vector<std::pair<const std::vector<double>*, const std::vector<double>*>> asked{
      {&p, &a}, {&offset, &c}, {&p, &a}, {&links, &b}};
  for (const auto& [design, fresh] : asked) {
    std::vector<double> out(e->outputs().size());
    ASSERT_TRUE(e->Eval(*design, out).ok());
    EXPECT_EQ(out, *fresh);
  }
}

// exoskeleton.follow_targets: target by target, what the evaluator counts, and the first
// posture along each path that is not followed, found again here with the follower's raw
// output checked against the limits.
// exoskeleton.compatibility_gain: each gain is the difference of two compatibility
// evaluations on the same postures, the paper's design and a variant made here by the
// parameters' names (exact: common random numbers); its standard error is the spread of the
// gain over independent seeds; at the paper's design every gain is 0.
TEST(CompatibilityGain, EachGainIsAPairedDifferenceOfTwoEvaluations) {
  const AnalysisSpec* spec = FindAnalysis("exoskeleton.compatibility_gain");
  ASSERT_NE(spec, nullptr);
  Settings s = spec->Defaults();
  for (const char* k : {"forearm_rotation", "wrist_flexion", "wrist_deviation"}) s[k] = {0.0, 0.0};
  s["elevation"] = {0.0, 120 * kDeg};
  const std::vector<ParameterSpec>& names = ArmParameters();
  auto set = [&](std::vector<double>& p, const std::string& name, double value) {
    for (std::size_t i = 0; i < names.size(); ++i) {
      if (names[i].name == name) p[i] = value;
    }
  };
  const std::vector<double> paper = StudyArm();
  std::vector<double> design = paper;
  set(design, "alpha", 0.0), set(design, "beta", 36 * kDeg);
  set(design, "shoulder_flexion_lower", -30 * kDeg), set(design, "shoulder_flexion_upper", 135 * kDeg);
  set(design, "p2_lower", -0.01), set(design, "p2_upper", 0.09);
  const AnalysisOutput out = spec->Make(s)->Run(design);
  auto value = [&](const AnalysisOutput& o, const std::string& name) {
    for (const auto& [k, v] : o.values) {
      if (k == name) return v;
    }
    throw std::invalid_argument(name);
  };
  Settings e = ShoulderDefaults();
  e["elevation"] = s["elevation"];
  e["samples"] = s["samples"];
  const double base = Eval(e, paper)[Output("fraction")];
  EXPECT_EQ(value(out, "paper_fraction"), base);
  std::vector<double> offset = paper, stops = paper, strokes = paper;
  set(offset, "alpha", 0.0), set(offset, "beta", 36 * kDeg);
  set(stops, "shoulder_flexion_lower", -30 * kDeg), set(stops, "shoulder_flexion_upper", 135 * kDeg);
  set(strokes, "p2_lower", -0.01), set(strokes, "p2_upper", 0.09);
  for (const auto& [name, variant] : {std::pair{"gain_gh_offset", offset}, std::pair{"gain_stops", stops},
                                      std::pair{"gain_strokes", strokes}, std::pair{"gain", design}}) {
    EXPECT_NEAR(value(out, name), Eval(e, variant)[Output("fraction")] - base, 1e-15) << name;
  }
  EXPECT_NEAR(value(out, "design_fraction"), Eval(e, design)[Output("fraction")], 1e-15);
  EXPECT_NEAR(value(out, "interaction"),
              value(out, "gain") - value(out, "gain_gh_offset") - value(out, "gain_stops") - value(out, "gain_strokes"), 1e-15);
  EXPECT_GT(std::abs(value(out, "gain")), 0.01);  // the test's design does differ
  // The standard error: against the gain's spread over 12 seeds of 2000 postures each.
  s["samples"] = {2000};
  double sum = 0, sum2 = 0, se = 0;
  for (int seed = 1; seed <= 12; ++seed) {
    s["seed"] = {static_cast<double>(seed)};
    const AnalysisOutput o = spec->Make(s)->Run(design);
    sum += value(o, "gain"), sum2 += value(o, "gain") * value(o, "gain"), se += value(o, "gain_se") / 12;
  }
  const double spread = std::sqrt((sum2 - sum * sum / 12) / 11);
  EXPECT_GT(spread, 0.6 * se);
  EXPECT_LT(spread, 1.4 * se);
  // At the paper's design there is nothing to gain.
  const AnalysisOutput none = spec->Make(s)->Run(paper);
  for (const char* name : {"gain", "gain_se", "gain_gh_offset", "gain_stops", "gain_strokes", "interaction"}) {
    EXPECT_EQ(value(none, name), 0.0) << name;
  }
}

TEST(FollowTargets, EachTargetsFirstStopIsTheFirstPostureOutsideTheLimits) {
  const AnalysisSpec* spec = FindAnalysis("exoskeleton.follow_targets");
  ASSERT_NE(spec, nullptr);
  Settings s = spec->Defaults();
  s["targets_file"] = Rows({{1, 90 * kDeg, 0, 0, 0}, {1, 90 * kDeg, 121 * kDeg, 0, 0},  // forward reach
                            {2, 0, 0, 0, 30 * kDeg}, {2, 0, 0, 0, 130 * kDeg},        // the elbow's arc
                            {-1, 0, 100 * kDeg, 0, 0}});                             // one posture
  const std::vector<double> p = StudyArm();
  const AnalysisOutput out = spec->Make(s)->Run(p);
  ASSERT_EQ(out.tables.size(), 1u);
  const AnalysisTable& t = out.tables[0];
  ASSERT_EQ(t.rows.size(), 3u);
  auto column = [&](const std::string& name) {
    for (std::size_t c = 0; c < t.columns.size(); ++c) {
      if (t.columns[c] == name) return c;
    }
    throw std::invalid_argument(name);
  };
  // The evaluator's count of the same targets.
  Settings e = ShoulderDefaults();
  e["targets_file"] = s["targets_file"];
  const double followed = Eval(e, p)[Output("fraction")] * 3;
  EXPECT_EQ(out.values[1].first, "followed");
  EXPECT_EQ(out.values[1].second, followed);
  EXPECT_EQ(t.rows[1][column("followed")], 1.0);  // the elbow's arc
  // The forward reach, posture by posture every 1 deg, as the set makes it dense.
  const ArmDimensions d = ArmFrom(p);
  const ArmFollower follower(d, GirdleRhythm{});
  int first = -1;
  bool girdle = false;
  for (int i = 0; i <= 121 && first < 0; ++i) {
    const PostureFollow f = follower.Follow({90 * kDeg, i * kDeg, 0, 0});
    bool ok = f.reachable && !f.open && std::abs(f.gh_determinant) >= 0.1;
    for (int j = 0; ok && j < kArmJoints; ++j) ok = f.anatomical[j] >= d.stop_lower[j] && f.anatomical[j] <= d.stop_upper[j];
    ok = ok && f.p1 >= d.p1_lower && f.p1 <= d.p1_upper && f.p2 >= d.p2_lower && f.p2 <= d.p2_upper;
    if (!ok) first = i, girdle = f.anatomical[0] < d.stop_lower[0] || f.anatomical[0] > d.stop_upper[0];
  }
  ASSERT_GT(first, 0);
  EXPECT_EQ(t.rows[0][column("followed")], 0.0);
  EXPECT_EQ(t.rows[0][column("first_stop_posture")], first);
  EXPECT_NEAR(t.rows[0][column("first_stop_elevation_deg")], first, 1e-9);
  EXPECT_EQ(t.rows[0][column("beyond_girdle_protraction")], girdle ? 1.0 : 0.0);
  EXPECT_TRUE(std::isnan(t.rows[1][column("first_stop_elevation_deg")]));
  // A wrist path, 0 to 30 deg of flexion at the elbow's 90 deg, strapped rigidly: stopped at
  // its first degree, needing the third rotation; on the handle, followed.
  std::vector<double> flexion = Rows({{3, 0, 30 * kDeg, 0, 90 * kDeg}, {3, 0, 30 * kDeg, 0, 90 * kDeg}});
  flexion[14] = 30 * kDeg;  // the second row's wrist_flexion
  s["targets_file"] = flexion;
  s["hand_connection"] = {0};
  const AnalysisTable rigid = spec->Make(s)->Run(p).tables[0];
  EXPECT_EQ(rigid.rows[0][column("followed")], 0.0);
  EXPECT_EQ(rigid.rows[0][column("first_stop_posture")], 1.0);
  EXPECT_NEAR(rigid.rows[0][column("first_stop_wrist_flexion_deg")], 1.0, 1e-9);
  EXPECT_EQ(rigid.rows[0][column("needs_third_rotation")], 1.0);
  s["hand_connection"] = {1};
  EXPECT_EQ(spec->Make(s)->Run(p).tables[0].rows[0][column("followed")], 1.0);
  // The arm turned in with the elbow at 90 deg, the wearer's clearance checked: stopped where
  // the forearm link first reaches the torso, the least clearance on the way that of the
  // postures up to there (recounted with the body's capsules).
  s["targets_file"] = Rows({{4, 0, 0, 0, 90 * kDeg}, {4, 0, 0, 70 * kDeg, 90 * kDeg}});
  s["clearance"] = {1};
  const AnalysisTable turned = spec->Make(s)->Run(p).tables[0];
  const BodyClearance body(follower, ClearanceModel{}, d.upper_arm, d.forearm);
  int stop = -1;
  double least = INFINITY;
  for (int i = 0; i <= 70 && stop < 0; ++i) {
    const ArmPosture a{0, 0, i * kDeg, 90 * kDeg};
    const PostureFollow f = follower.Follow(a);
    ASSERT_TRUE(f.reachable && !f.open);
    const double c = body.Clearance(a, f).clearance;
    least = std::min(least, c);
    if (c < 0) stop = i;
  }
  ASSERT_GT(stop, 0);
  EXPECT_EQ(turned.rows[0][column("first_stop_posture")], stop);
  EXPECT_EQ(turned.rows[0][column("touching_body")], 1.0);
  EXPECT_NEAR(turned.rows[0][column("min_clearance_mm")], least * 1e3, 1e-9);
  // Without targets the analysis has nothing to do: said at its settings.
  EXPECT_THROW(spec->Make(spec->Defaults()), SettingError);
}

// With reach_step, the analysis cuts off what the evaluator cuts off: lone postures along
// the flexion arc (so the reach grid is that arc) past the paper's singular band, which
// begins at 133.0 deg, are followed on their own but not reached from the hanging arm.
TEST(FollowTargets, PosturesPastTheFirstStopFromHomeAreDisconnected) {
  const AnalysisSpec* spec = FindAnalysis("exoskeleton.follow_targets");
  Settings s = spec->Defaults();
  s["girdle_elevation_slope"] = {0.0};
  s["protraction_slope"] = {0.0};
  std::vector<double> rows;
  for (int e = 0; e <= 180; e += 2) rows.insert(rows.end(), {-1, 90 * kDeg, e * kDeg, 0, 0, 0, 0, 0});
  s["targets_file"] = rows;
  s["reach_step"] = {0.5 * kDeg};
  const std::vector<double> p = Unlimited(StudyArm());
  const AnalysisTable t = spec->Make(s)->Run(p).tables.at(0);
  std::size_t followed = 0, disconnected = 0, first_disconnected = 0;
  for (std::size_t c = 0; c < t.columns.size(); ++c) {
    if (t.columns[c] == "followed") followed = c;
    if (t.columns[c] == "disconnected") disconnected = c;
  }
  ASSERT_GT(disconnected, 0u);
  double n_followed = 0, n_disconnected = 0;
  for (std::size_t k = 0; k < t.rows.size(); ++k) {
    n_followed += t.rows[k][followed], n_disconnected += t.rows[k][disconnected];
    if (t.rows[k][disconnected] == 1 && first_disconnected == 0) first_disconnected = k;
  }
  EXPECT_GT(n_disconnected, 10);
  EXPECT_GT(first_disconnected * 2, 133u);  // past the band, not before it
  Settings e = ShoulderDefaults();
  for (const char* key : {"girdle_elevation_slope", "protraction_slope", "targets_file", "reach_step"}) e[key] = s[key];
  const std::vector<double> out = Eval(e, p);
  EXPECT_DOUBLE_EQ(out[Output("fraction")] * 91, n_followed);
  EXPECT_DOUBLE_EQ(out[Output("disconnected")] * 91, n_disconnected);
}

// mechanism_size: the sliders' travel and the joints' strokes, summed (Table 3's mechanism
// column: 45 + 150 + 165 + 135 + 130 + 80 + 60 = 765 deg).
TEST(MechanismSize, SumsTheTravelAndTheStrokes) {
  const EvaluatorSpec* spec = FindEvaluator("mechanism_size");
  ASSERT_NE(spec, nullptr);
  std::vector<double> p = StudyArm();
  p[Index("p1_lower")] = -0.02, p[Index("p1_upper")] = 0.07, p[Index("p2_lower")] = -0.01, p[Index("p2_upper")] = 0.1;
  const auto e = spec->Make(spec->Defaults());
  std::vector<double> out(e->num_outputs());
  ASSERT_TRUE(e->Eval(p, out).ok());
  EXPECT_NEAR(out[0], 0.09 + 0.11, 1e-15);
  EXPECT_NEAR(out[1] / kDeg, 765.0, 1e-9);
}

}  // namespace
}  // namespace rehabopt::exoskeleton
