// The GH evaluators: values against the model, analytic gradients against central
// differences, settings validation, size checks and the degenerate axis layout.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "evaluators/registry.hpp"
#include "problems/exoskeleton/gh_joint.hpp"

namespace rehabopt {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

std::unique_ptr<Evaluator> Make(const std::string& name, Settings overrides = {}) {
  const EvaluatorSpec* spec = FindEvaluator(name);
  EXPECT_NE(spec, nullptr);
  Settings s = spec->Defaults();
  for (auto& [k, v] : overrides) s[k] = v;
  return spec->Make(s);
}

std::vector<double> Eval(const Evaluator& e, double a, double b) {
  std::vector<double> out(e.num_outputs());
  const std::vector<double> p{a, b};
  EXPECT_TRUE(e.Eval(p, out).ok());
  return out;
}

void ExpectGradientMatchesFiniteDifferences(const Evaluator& e, double a, double b) {
  const std::vector<double> p{a, b};
  std::vector<double> out(e.num_outputs());
  Eigen::MatrixXd jac(e.num_outputs(), 2);
  ASSERT_TRUE(e.EvalWithGradient(p, out, jac).ok());
  const double h = 1e-6;
  for (int i = 0; i < 2; ++i) {
    std::vector<double> pp = p, pm = p;
    pp[i] += h;
    pm[i] -= h;
    const auto fp = Eval(e, pp[0], pp[1]), fm = Eval(e, pm[0], pm[1]);
    for (int k = 0; k < e.num_outputs(); ++k) {
      EXPECT_NEAR(jac(k, i), (fp[k] - fm[k]) / (2 * h), 1e-6)
          << e.name() << "." << e.outputs()[k].name << " d/dparam" << i << " at (" << a / kDeg << ", "
          << b / kDeg << ") deg";
    }
  }
}

TEST(GhEvaluators, ValuesAgreeWithTheModel) {
  const auto m = Make("manipulability");
  const auto s = Make("singular_flexion_angle");
  const auto mv = Eval(*m, 30 * kDeg, 45 * kDeg);
  const auto sv = Eval(*s, 30 * kDeg, 45 * kDeg);
  const auto det = exoskeleton::GhFlexionDeterminant(exoskeleton::GhJointModel::WithOffsetAxis1(30 * kDeg, 45 * kDeg));
  const auto stats = exoskeleton::AbsDeterminantStats(det, 0, 135 * kDeg);
  EXPECT_DOUBLE_EQ(mv[0], det.Amplitude());
  EXPECT_DOUBLE_EQ(mv[1], stats.min_abs);
  EXPECT_DOUBLE_EQ(mv[2], stats.mean_abs);
  // det is a sinusoid that vanishes at 139.1 deg, so the worst case over 0..135 is at 135.
  EXPECT_NEAR(mv[1], std::abs(det.At(135 * kDeg)), 1e-15);
  EXPECT_NEAR(sv[0] / kDeg, 139.1066, 1e-3);
  EXPECT_NEAR(sv[1] / kDeg, 139.1066 - 135.0, 1e-3);  // margin beyond the motion range
  EXPECT_EQ(sv[2], 0.0);
}

TEST(GhEvaluators, MarginIsNegativeWhenASingularityLiesInsideTheMotionRange) {
  const auto s = Make("singular_flexion_angle", {{"motion_range", {0.0, 145 * kDeg}}});
  const auto v = Eval(*s, 30 * kDeg, 45 * kDeg);
  EXPECT_NEAR(v[1] / kDeg, -(145.0 - 139.1066), 1e-3);
  EXPECT_EQ(v[2], 1.0);
}

TEST(GhEvaluators, AnalyticGradientsMatchFiniteDifferences) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<double> a(1 * kDeg, 89 * kDeg);
  const auto m = Make("manipulability");
  const auto s = Make("singular_flexion_angle");
  const auto m_point = Make("manipulability", {{"flexion", {40 * kDeg, 40 * kDeg}}});
  for (int trial = 0; trial < 100; ++trial) {
    const double alpha = a(rng), beta = a(rng);
    ExpectGradientMatchesFiniteDifferences(*m, alpha, beta);
    ExpectGradientMatchesFiniteDifferences(*s, alpha, beta);
    ExpectGradientMatchesFiniteDifferences(*m_point, alpha, beta);
  }
}

TEST(GhEvaluators, NoSingularAngleInTheSearchIntervalIsAFailureStatus) {
  const auto s = Make("singular_flexion_angle", {{"search", {0.0, 60 * kDeg}}});
  std::vector<double> out(3);
  const std::vector<double> p{30 * kDeg, 45 * kDeg};
  const EvalStatus st = s->Eval(p, out);
  EXPECT_FALSE(st.ok());
  EXPECT_EQ(st.message, "singular_flexion_angle: no singular flexion angle in [0, 60] deg");
}

TEST(GhEvaluators, ReversedIntervalIsASettingError) {
  const EvaluatorSpec* spec = FindEvaluator("manipulability");
  Settings s = spec->Defaults();
  s["flexion"] = {1.0, 0.5};
  try {
    spec->Make(s);
    FAIL() << "expected SettingError";
  } catch (const SettingError& e) {
    EXPECT_EQ(e.setting(), "flexion");
    EXPECT_NE(std::string(e.what()).find("lower <= upper"), std::string::npos);
  }
}

TEST(GhEvaluators, WrongSizesAreProgrammerErrors) {
  const auto m = Make("manipulability");
  std::vector<double> out(3), p{0.1};
  EXPECT_THROW(m->Eval(p, out), std::invalid_argument);
  std::vector<double> p2{0.1, 0.2}, out2(2);
  EXPECT_THROW(m->Eval(p2, out2), std::invalid_argument);
}

TEST(GhEvaluators, DegenerateAxesAreZeroManipulabilityAndNoSingularAngle) {
  const std::vector<double> p{90 * kDeg, 0.0};
  std::vector<double> out(3);
  const auto m = Make("manipulability");
  ASSERT_TRUE(m->Eval(p, out).ok());
  EXPECT_NEAR(out[0], 0.0, 1e-15);
  const auto s = Make("singular_flexion_angle");
  const EvalStatus st = s->Eval(p, out);
  EXPECT_FALSE(st.ok());
  EXPECT_NE(st.message.find("every flexion angle"), std::string::npos);
}

}  // namespace
}  // namespace rehabopt
