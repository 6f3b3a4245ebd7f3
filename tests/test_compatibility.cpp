// The `compatibility` evaluator (evaluators/exoskeleton/compatibility.cpp): deterministic
// for any thread count, its share against an independent recount, its smooth companion's
// limit, and the GH offset moving the singular postures as the singularity analysis says.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include "evaluators/registry.hpp"
#include "problems/registry.hpp"
#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/arm_follower.hpp"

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

std::size_t Output(const std::string& name) {
  const auto e = FindEvaluator("compatibility")->Make(FindEvaluator("compatibility")->Defaults());
  for (std::size_t i = 0; i < e->outputs().size(); ++i) {
    if (e->outputs()[i].name == name) return i;
  }
  throw std::invalid_argument(name);
}

TEST(Compatibility, SameNumbersForAnyThreadCountAndAgainstAnIndependentRecount) {
  Settings s = FindEvaluator("compatibility")->Defaults();
  s["samples"] = {20000};
  const std::vector<double> p = StudyArm();
  std::vector<double> one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = Eval(s, p);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = Eval(s, p);
  }
  EXPECT_EQ(one, two);  // bit for bit, the smooth mean included
  EXPECT_EQ(Eval(s, p), one);  // common random numbers
  // An independent recount: other random numbers, the follower's raw output checked against
  // the design's limits here.
  const ArmDimensions d = ArmFrom(p);
  const ArmFollower follower(d, GirdleRhythm{});
  std::mt19937 rng(77);
  std::uniform_real_distribution<double> plane(0, 90 * kDeg), elevation(0, 180 * kDeg), rotation(-90 * kDeg, 80 * kDeg),
      elbow(-5 * kDeg, 145 * kDeg);
  const int n = 40000;
  int followed = 0;
  for (int i = 0; i < n; ++i) {
    const PostureFollow f = follower.Follow({plane(rng), elevation(rng), rotation(rng), elbow(rng)});
    bool ok = f.reachable && !f.open && std::abs(f.gh_determinant) >= 0.1;
    for (int j = 0; ok && j < kFollowedJoints; ++j) ok = f.anatomical[j] >= d.stop_lower[j] && f.anatomical[j] <= d.stop_upper[j];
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
  Settings s = FindEvaluator("compatibility")->Defaults();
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
  Settings s = FindEvaluator("compatibility")->Defaults();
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
