// Derived parameters ([problem] key = "expression"): the same values as the numbers they
// stand for, gradients through them equal to finite differences, recorded in the record and
// the summary, safe under threads; every bad expression an error at its file:line:column.
#include <gtest/gtest.h>

#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <regex>

#include "engine/record.hpp"
#include "engine/run.hpp"
#include "engine/study.hpp"
#include "engine/study_problem.hpp"
#include "study_text.hpp"

namespace rehabopt {
namespace {

// The GH model with alpha a design variable and beta fixed (BETA) or derived from alpha.
std::string GhStudy(const std::string& beta) {
  return R"([study]
name = "derived"

[problem]
kind = "exoskeleton.gh_joint"
beta_deg = )" + beta + R"(

[[design]]
name = "alpha_deg"
lower = 0.0
upper = 90.0
initial = 30.0

[objective]
evaluator = "manipulability"
output = "min_abs_det"
sense = "maximize"

[solver]
backend = "grid"
grid_points = 7
)";
}

// The planar cable robot with a square frame (b = a) and a tension range tied to t_min.
const std::string kCable = R"([study]
name = "square_frame"

[problem]
kind = "cable_robot.planar_rectangle"
t_min_N = 10.0
t_max_N = "50 * t_min_N"
b_mm = "a_m * 1000"
f_mm = "2.5 * e_mm"

[[design]]
name = "a_mm"
lower = 800.0
upper = 1200.0

[[design]]
name = "e_mm"
lower = 80.0
upper = 120.0

[objective]
evaluator = "cable_geometry"
output = "footprint_m2"
sense = "minimize"

[solver]
backend = "grid"
grid_points = 3
)";

using study_text::Errors;
using study_text::ExpectError;
using study_text::Replace;

TEST(DerivedParameters, GiveTheValuesOfTheNumbersTheyStandFor) {
  const Study derived = ParseStudy(GhStudy("\"alpha_deg / 2 + 10\""), "s.toml");
  ASSERT_TRUE(derived.derived);
  ASSERT_EQ(derived.derived->derived().size(), 1u);
  for (double alpha_deg : {0.0, 17.0, 30.0, 61.5, 90.0}) {
    // The same design with beta written as the number the expression gives.
    const Study fixed = ParseStudy(GhStudy(std::to_string(alpha_deg / 2 + 10)), "s.toml");
    const double x = alpha_deg * std::numbers::pi / 180;
    PointValue a, b;
    StudyProblem(derived).Evaluate(std::span(&x, 1), a);
    StudyProblem(fixed).Evaluate(std::span(&x, 1), b);
    ASSERT_TRUE(a.status.ok()) << a.status.message;
    ASSERT_TRUE(b.status.ok()) << b.status.message;
    EXPECT_NEAR(a.objective, b.objective, 1e-12 * std::abs(b.objective)) << alpha_deg;
  }
}

TEST(DerivedParameters, GradientsThroughThemMatchFiniteDifferences) {
  // beta depends nonlinearly on alpha, so the chain rule through the expression matters.
  const Study s = ParseStudy(GhStudy("\"40 * sin(alpha_rad) + 5\""), "s.toml");
  const StudyProblem problem(s);
  ASSERT_TRUE(problem.has_gradient());
  for (double alpha_deg : {10.0, 30.0, 55.0, 80.0}) {
    const double x = alpha_deg * std::numbers::pi / 180;
    PointValue v;
    PointDerivatives d;
    d.Resize(1, 0, 0);
    problem.EvaluateWithGradient(std::span(&x, 1), v, d);
    ASSERT_TRUE(v.status.ok()) << v.status.message;
    const double h = 1e-6;
    PointValue up, down;
    const double xu = x + h, xd = x - h;
    problem.Evaluate(std::span(&xu, 1), up);
    problem.Evaluate(std::span(&xd, 1), down);
    const double fd = (up.objective - down.objective) / (2 * h);
    // Both are O(h^2) differences of smooth functions: agreement to ~1e-6 relative.
    EXPECT_NEAR(d.objective[0], fd, 1e-6 * std::max(1.0, std::abs(fd))) << alpha_deg;
  }
}

TEST(DerivedParameters, AreOrderedByWhatTheyUseAndAcceptAnySpellingOfAUnit) {
  // t_max uses b, which uses a (a design variable, written in metres here).
  const std::string text = Replace(Replace(kCable, "t_max_N = \"50 * t_min_N\"", "t_max_N = \"b_mm / 2\""),
                                   "b_mm = \"a_m * 1000\"", "b_mm = \"a_m * 1000 - 100\"");
  const Study s = ParseStudy(text, "s.toml");
  ASSERT_TRUE(s.derived);
  std::vector<double> p;
  const std::vector<double> x{1.0, 0.1};  // a = 1 m, e = 0.1 m (SI)
  ASSERT_EQ(ParametersAt(s, x, p), "");
  const ProblemSpec& spec = *s.problem;
  EXPECT_NEAR(p[spec.IndexOf("b")], 0.9, 1e-15);
  EXPECT_NEAR(p[spec.IndexOf("t_max")], 450.0, 1e-12);
  EXPECT_NEAR(p[spec.IndexOf("f")], 0.25, 1e-15);
}

TEST(DerivedParameters, AreRecordedAndSummarised) {
  const auto dir = std::filesystem::temp_directory_path() / ("rehabopt_derived_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  RunOptions options;
  options.results_dir = dir;
  options.threads = 2;
  const StudyOutcome outcome = RunStudy(ParseStudy(kCable, "s.toml"), options);
  ASSERT_EQ(outcome.exit_code, kExitOk);
  // The record: a column per derived parameter, in its own unit, on every row.
  const RecordTable history = ReadRecord(dir, "history");
  auto col = [&](const std::string& name) {
    const auto it = std::find(history.columns.begin(), history.columns.end(), name);
    EXPECT_NE(it, history.columns.end()) << name;
    return static_cast<std::size_t>(it - history.columns.begin());
  };
  ASSERT_EQ(history.rows.size(), 9u);  // 3 x 3 grid
  for (const auto& row : history.rows) {
    EXPECT_DOUBLE_EQ(row[col("b_mm")].get<double>(), row[col("a_mm")].get<double>());
    EXPECT_DOUBLE_EQ(row[col("f_mm")].get<double>(), 2.5 * row[col("e_mm")].get<double>());
    EXPECT_DOUBLE_EQ(row[col("t_max_N")].get<double>(), 500.0);
    // The footprint of the square frame, 4 a b, from the derived b.
    const double a = row[col("a_mm")].get<double>() / 1000;
    EXPECT_NEAR(row[col("cable_geometry.footprint_m2")].get<double>(), 4 * a * a, 1e-12);
  }
  // The summary: the expressions, and each reported design's derived values.
  const RunSummary& s = outcome.summary;
  ASSERT_EQ(s.derived_parameters.size(), 3u);
  EXPECT_TRUE(std::any_of(s.derived_parameters.begin(), s.derived_parameters.end(), [](const SummaryDerived& d) {
    return d.name == "b_mm" && d.expression == "a_m * 1000";
  }));
  ASSERT_FALSE(s.points.empty());
  for (const SummaryPoint& point : s.points) EXPECT_DOUBLE_EQ(point.derived.at("b_mm"), point.design.at("a_mm"));
  EXPECT_NE(SummaryText(s).find("b_mm = a_m * 1000"), std::string::npos) << SummaryText(s);
  std::filesystem::remove_all(dir);
}

TEST(DerivedParameters, AValueThatTurnsNonFiniteDuringARunIsAFailedEvaluation) {
  // At a = 1000 mm the tension limit divides by zero: that grid node fails, with the
  // expression and its inputs in the message; the other nodes are evaluated.
  const Study s = ParseStudy(
      Replace(Replace(kCable, "t_max_N = \"50 * t_min_N\"", "t_max_N = \"500 + 1 / (a_mm - 1000)\""),
              "upper = 1200.0\n", "upper = 1200.0\ninitial = 900.0\n"),
      "s.toml");
  const StudyProblem problem(s);
  PointValue v;
  const std::vector<double> at_pole{1.0, 0.1};
  problem.Evaluate(at_pole, v);
  ASSERT_FALSE(v.status.ok());
  EXPECT_NE(v.status.message.find("t_max_N = \"500 + 1 / (a_mm - 1000)\" = inf at a_mm = 1000"), std::string::npos)
      << v.status.message;
  EXPECT_NE(v.status.message.find("not a finite number"), std::string::npos) << v.status.message;
  const std::vector<double> beside{1.1, 0.1};
  problem.Evaluate(beside, v);
  EXPECT_TRUE(v.status.ok()) << v.status.message;
}

TEST(DerivedParameters, GiveTheSameValuesFromManyThreadsAtOnce) {
  const Study s = ParseStudy(Replace(kCable, "f_mm = \"2.5 * e_mm\"", "f_mm = \"e_mm * (1 + sin(a_mm)^2)\""), "s.toml");
  constexpr int kN = 4000;
  std::vector<double> serial(kN), parallel(kN);
  auto f_at = [&](int i) {
    const std::vector<double> x{0.8 + 0.4 * i / kN, 0.08 + 0.04 * ((i * 7919) % kN) / kN};
    std::vector<double> p;
    EXPECT_EQ(ParametersAt(s, x, p), "");
    return p[s.problem->IndexOf("f")];
  };
  for (int i = 0; i < kN; ++i) serial[i] = f_at(i);
  tbb::parallel_for(0, kN, [&](int i) { parallel[i] = f_at(i); });
  EXPECT_EQ(serial, parallel);
}

TEST(DerivedParameters, BadExpressionsAreErrorsAtTheirLineAndColumn) {
  // Line 8 of kCable is `b_mm = "a_m * 1000"`; its expression starts at column 9.
  const std::string line8 = "b_mm = \"a_m * 1000\"";
  ExpectError(Replace(kCable, line8, "b_mm = \"a_m * * 1000\""), "8:15",
              {"b_mm = \"a_m * * 1000\"", "Unexpected operator \"*\""});
  ExpectError(Replace(kCable, line8, "b_mm = \"c_mm + 1\""), "8:9",
              {"unknown name 'c_mm'", "a_mm or a_m", "t_min_N"});
  ExpectError(Replace(kCable, line8, "b_mm = \"a_mm + e_deg\""), "8:16", {"'e_deg': parameter 'e' is length"});
  ExpectError(Replace(kCable, line8, "b_mm = \"b_m * 1000\""), "8:8", {"refer to themselves: b_mm -> b_mm"});
  ExpectError(Replace(kCable, line8, "b_mm = \"a_mm = 3\""), "8:14", {"'=' assigns"});
  ExpectError(Replace(kCable, line8, "b_mm = \"a_mm, 3\""), "8:8", {"gives 2 values"});
  ExpectError(Replace(kCable, line8, "b_mm = \"(a_mm\""), "8:14", {"Missing parenthesis"});
  ExpectError(Replace(kCable, line8, "b_mm = true"), "8:8", {"must be a number, or an expression"});
  ExpectError(Replace(kCable, line8, "b_mm = \"" + std::string(1001, '1') + "\""), "8:8", {"longer than 1000"});
  ExpectError(Replace(kCable, line8, "b_mm = \"a_mm\\u0000 + 1\""), "8:13", {"a control character (code 0)"});
  ExpectError(Replace(kCable, line8, "b_mm = \"" + std::string(400, '9') + "\""), "8:9", {"is not a number it can read"});
  // Division by zero and a value out of the parameter's range, at the initial design.
  ExpectError(Replace(kCable, line8, "b_mm = \"1 / (a_mm - 1000)\""), "8:8",
              {"= inf at a_mm = 1000", "not a finite number", "initial point"});
  ExpectError(Replace(kCable, line8, "b_mm = \"-a_mm\""), "8:8", {"= -1000", "outside the parameter's range"});
  // A parameter given twice, in two spellings.
  ExpectError(Replace(kCable, line8, line8 + "\nb_m = 1.0"), "9:1", {"'b_m': parameter 'b' is already given as 'b_mm'"});
}

TEST(DerivedParameters, EveryCycleIsReportedWithTheOtherErrors) {
  std::string text = Replace(kCable, "b_mm = \"a_m * 1000\"", "b_mm = \"b_m * 1000\"");
  text = Replace(text, "t_max_N = \"50 * t_min_N\"", "t_max_N = \"f_mm * 10\"");
  text = Replace(text, "f_mm = \"2.5 * e_mm\"", "f_mm = \"t_max_N / 10\"");
  text = Replace(text, "t_min_N = 10.0", "t_min_N = \"1 +\"");
  const auto errors = Errors(text);
  std::string all;
  for (const auto& e : errors) all += e + "\n";
  EXPECT_EQ(errors.size(), 3u) << all;
  EXPECT_NE(all.find("b_mm -> b_mm"), std::string::npos) << all;
  EXPECT_TRUE(all.find("f_mm -> t_max_N -> f_mm") != std::string::npos ||
              all.find("t_max_N -> f_mm -> t_max_N") != std::string::npos)
      << all;
  EXPECT_NE(all.find("t_min_N = \"1 +\": Unexpected end of expression"), std::string::npos) << all;
}

}  // namespace
}  // namespace rehabopt
