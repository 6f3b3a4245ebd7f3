// Planar cable robots of any layout (cable_robot.planar): the rectangle written coordinate
// by coordinate gives every evaluator's and analysis's numbers bit for bit; a 5-cable
// robot's tension margin against Ipopt's LP at each pose; the study file's shape key.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>

#include <Eigen/Geometry>

#include "engine/study.hpp"
#include "evaluators/analysis.hpp"
#include "evaluators/registry.hpp"
#include "ipopt_small_qp.hpp"
#include "problems/cable_robot/gait.hpp"
#include "problems/cable_robot/tension.hpp"
#include "planar_parameters.hpp"
#include "study_text.hpp"

namespace rehabopt {
namespace {
using cable_robot::CableRobotModel;
using study_text::Errors;
using study_text::ExpectError;
using study_text::Replace;
constexpr double kDeg = std::numbers::pi / 180.0;

std::shared_ptr<const ProblemSpec> Planar(int cables) {
  return FindProblem("cable_robot.planar")->MakeProblem({{"cables", cables}});
}

using rehabopt_test::GeneralParameters;

// The paper's robot (b = 1000 mm; cable_paper.toml) and a smaller, shifted one.
const std::vector<std::vector<double>> kRectangles{{1.0, 1.0, 0.1, 0.25, 10.0, 500.0}, {0.6, 0.45, 0.05, 0.2, 10.0, 500.0}};

TEST(CableLayouts, TheRectangleAsAGeneralLayoutGivesEveryEvaluatorsNumbers) {
  const auto rectangle = SmallestProblem("cable_robot.planar_rectangle");
  const auto general = Planar(4);
  int compared = 0;
  for (const EvaluatorSpec& spec : EvaluatorRegistry()) {
    if (!spec.Evaluates("cable_robot.planar_rectangle")) continue;
    ASSERT_TRUE(spec.Evaluates("cable_robot.planar")) << spec.name;
    Settings s = spec.Defaults();
    if (s.count("samples")) s["samples"] = {2000};
    if (s.count("paper_outputs")) s["paper_outputs"] = {1};  // "auto" leaves them out of the general layout
    const auto a = spec.Make(s, *rectangle), b = spec.Make(s, *general);
    EXPECT_EQ(b->num_parameters(), 26);  // 4 x 4 coordinates, 2 common limits, 4 x 2 per-cable ones
    for (const auto& p : kRectangles) {
      const std::vector<double> q = GeneralParameters(cable_robot::PlanarLayout::Rectangle().RobotFrom(p));
      std::vector<double> out_a(a->num_outputs()), out_b(b->num_outputs());
      ASSERT_TRUE(a->Eval(p, out_a).ok()) << spec.name;
      ASSERT_TRUE(b->Eval(q, out_b).ok()) << spec.name;
      EXPECT_EQ(out_a, out_b) << spec.name;
      ++compared;
    }
  }
  EXPECT_EQ(compared, 14);  // 7 evaluators, 2 robots
}

// Equal rows, a NaN (a point outside a workspace) equal to a NaN.
bool SameRows(const std::vector<std::vector<double>>& a, const std::vector<std::vector<double>>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    if (a[i].size() != b[i].size()) return false;
    for (std::size_t j = 0; j < a[i].size(); ++j) {
      if (!(a[i][j] == b[i][j] || (std::isnan(a[i][j]) && std::isnan(b[i][j])))) return false;
    }
  }
  return true;
}

// workspace_area reports the paper's test and its areas for the paper's robot (and when
// asked), not for a layout of one's own, whose other areas are the same numbers.
TEST(CableLayouts, ThePapersAreasAreReportedForThePapersRobotOnly) {
  const auto rectangle = SmallestProblem("cable_robot.planar_rectangle");
  const auto general = Planar(4);
  const EvaluatorSpec& spec = *FindEvaluator("workspace_area");
  Settings s = spec.Defaults();
  s["samples"] = {2000};
  auto names = [](const Evaluator& e) {
    std::vector<std::string> out;
    for (const OutputSpec& o : e.outputs()) out.push_back(o.name);
    return out;
  };
  const auto paper = spec.Make(s, *rectangle), own = spec.Make(s, *general);
  EXPECT_EQ(names(*paper), (std::vector<std::string>{"paper_area", "closure_area", "feasible_area", "disagreement_area",
                                                     "paper_area_se", "closure_area_se", "feasible_area_se",
                                                     "disagreement_area_se"}));
  EXPECT_EQ(names(*own), (std::vector<std::string>{"closure_area", "feasible_area", "closure_area_se", "feasible_area_se"}));
  s["paper_outputs"] = {2};
  EXPECT_EQ(names(*spec.Make(s, *rectangle)), names(*own));
  const auto& p = kRectangles[0];
  std::vector<double> a(paper->num_outputs()), b(own->num_outputs());
  ASSERT_TRUE(paper->Eval(p, a).ok());
  ASSERT_TRUE(own->Eval(GeneralParameters(cable_robot::PlanarLayout::Rectangle().RobotFrom(p)), b).ok());
  EXPECT_EQ(b, (std::vector<double>{a[1], a[2], a[5], a[6]}));
}

TEST(CableLayouts, TheRectangleAsAGeneralLayoutGivesEveryAnalysissNumbers) {
  const auto rectangle = SmallestProblem("cable_robot.planar_rectangle");
  const auto general = Planar(4);
  int compared = 0;
  for (const AnalysisSpec& spec : AnalysisRegistry()) {
    if (!spec.Analyses("cable_robot.planar_rectangle")) continue;
    Settings s = spec.Defaults();
    if (s.count("samples") && spec.name == "cable_robot.workspace") s["samples"] = {1000};
    if (s.count("nodes")) s["nodes"] = {9};
    if (s.count("paper_outputs")) s["paper_outputs"] = {1};  // "auto" leaves them out of the general layout
    const auto p = kRectangles[0];
    const AnalysisOutput a = spec.Make(s, *rectangle)->Run(p);
    const AnalysisOutput b =
        spec.Make(s, *general)->Run(GeneralParameters(cable_robot::PlanarLayout::Rectangle().RobotFrom(p)));
    EXPECT_EQ(a.values, b.values) << spec.name;
    ASSERT_EQ(a.tables.size(), b.tables.size()) << spec.name;
    for (std::size_t t = 0; t < a.tables.size(); ++t) {
      EXPECT_EQ(a.tables[t].columns, b.tables[t].columns) << spec.name;
      EXPECT_TRUE(SameRows(a.tables[t].rows, b.tables[t].rows)) << spec.name << " table " << a.tables[t].name;
    }
    ++compared;
  }
  EXPECT_EQ(compared, 4);
}

// A pentagon frame (radius 1 m) and harness (radius 0.15 m, each point turned by 25 deg,
// in turn either way, so that the cables' moments about the centre have both signs).
CableRobotModel Pentagon() {
  Eigen::Matrix2Xd a(2, 5), p(2, 5);
  for (int i = 0; i < 5; ++i) {
    const double phi = 2 * std::numbers::pi * i / 5 + std::numbers::pi / 2;
    a.col(i) << std::cos(phi), std::sin(phi);
    const double turn = (i % 2 == 0 ? 25 : -25) * kDeg;
    p.col(i) << 0.15 * std::cos(phi + turn), 0.15 * std::sin(phi + turn);
  }
  return CableRobotModel::Make(a, p, 10.0, 500.0);
}

// Each cable's own limits, for 4 cables (the closed forms along the null vector) and 5 (the
// capacity hyperplanes, GLPK's LP and the active-set QP), against Ipopt's LP and QP with
// those bounds at random poses and wrenches: the margin, the feasibility verdict, the
// minimum-norm tensions, and the capacity hyperplanes' closed-form margin.
TEST(CableLayouts, PerCableLimitsAreIpoptsLpAndQp) {
  const CableRobotModel pentagon = Pentagon();
  const CableRobotModel robots[] = {
      CableRobotModel::Make(pentagon.anchors.leftCols(4), pentagon.attachments.leftCols(4), 10, 500,
                            Eigen::Vector4d(10, 40, 5, 20), Eigen::Vector4d(500, 250, 400, 300)),
      CableRobotModel::Make(pentagon.anchors, pentagon.attachments, 10, 500,
                            (Eigen::VectorXd(5) << 10, 40, 5, 20, 60).finished(),
                            (Eigen::VectorXd(5) << 500, 250, 400, 300, 450).finished())};
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> u(-1, 1);
  for (const CableRobotModel& m : robots) {
    const int n = m.num_cables();
    cable_robot::CableRobotData d(m);
    int feasible = 0, compared = 0, at_own_limit = 0;
    for (int trial = 0; trial < 120; ++trial) {
      ASSERT_TRUE(cable_robot::InverseKinematics(m, d, {0.2 * u(rng), 0.2 * u(rng), 10 * kDeg * u(rng)}));
      const Eigen::Vector3d w(300 * u(rng), 300 * u(rng), 30 * u(rng));
      const Eigen::MatrixXd s = d.structure;
      const cable_robot::SmallQpResult lp =
          cable_robot::SolveSmallQp(cable_robot::TensionMarginLp(s, w, m.t_lower, m.t_upper));
      ASSERT_TRUE(lp.solved) << lp.message;
      const double margin = lp.x[n];
      const cable_robot::TensionResult r = cable_robot::DistributeTensions(m, d, w);
      EXPECT_NEAR(r.margin, margin, 1e-6 * m.t_max) << n << ", " << trial;
      if (n > 4) {
        EXPECT_NEAR(*cable_robot::SmallestTensionMargin(m, d, {w}), margin, 1e-6 * m.t_max) << trial;
      }
      if (std::abs(margin) < 1e-6 * m.t_max) continue;
      ++compared;
      EXPECT_EQ(cable_robot::TensionsFeasible(m, d, w), margin > 0) << n << ", " << trial;
      EXPECT_EQ(r.feasible(), margin > 0) << n << ", " << trial;
      if (!r.feasible()) continue;
      ++feasible;
      const cable_robot::SmallQpResult qp =
          cable_robot::SolveSmallQp(cable_robot::MinimumNormQp(s, w, m.t_lower, m.t_upper, lp.x.head(n)));
      ASSERT_TRUE(qp.solved) << qp.message;
      EXPECT_LT((r.tensions - qp.x).cwiseAbs().maxCoeff(), 1e-6 * m.t_max) << n << ", " << trial;
      EXPECT_LT((s * r.tensions - w).cwiseAbs().maxCoeff(), 1e-9);
      EXPECT_TRUE(((r.tensions - m.t_lower).array() >= -1e-9).all() && ((m.t_upper - r.tensions).array() >= -1e-9).all());
      // A cable at a limit of its own, not the common one: the per-cable limits at work.
      for (int i = 0; i < n; ++i) {
        at_own_limit += (m.t_lower[i] != m.t_min && std::abs(r.tensions[i] - m.t_lower[i]) < 1e-6) ||
                        (m.t_upper[i] != m.t_max && std::abs(r.tensions[i] - m.t_upper[i]) < 1e-6);
      }
    }
    EXPECT_GT(feasible, 20) << n;
    EXPECT_LT(feasible, compared - 20) << n;
    EXPECT_GT(at_own_limit, 5) << n;
  }
}

// tension_feasibility of 5 cables (GLPK's LP inside) against the margin LP solved by Ipopt,
// pose by pose: the region grid under the load box's corners, and the gait's wrenches.
TEST(CableLayouts, FiveCableTensionMarginIsIpoptsLpAtEveryPose) {
  const CableRobotModel robot = Pentagon();
  const EvaluatorSpec* spec = FindEvaluator("tension_feasibility");
  Settings s = spec->Defaults();
  s["region_x"] = {-0.05, 0.05};
  s["region_y"] = {-0.04, 0.06};
  s["region_theta"] = {-5 * kDeg, 5 * kDeg};
  s["region_nodes"] = {3};
  s["load"] = {60.0, 40.0};
  s["load_moment"] = {2.0};
  s["gait_samples"] = {20};
  const auto e = spec->Make(s, *Planar(5));
  std::vector<double> out(3);
  ASSERT_TRUE(e->Eval(GeneralParameters(robot), out).ok());

  cable_robot::CableRobotData d(robot);
  auto margin = [&](const Eigen::Vector3d& pose, const Eigen::Vector3d& w) {
    EXPECT_TRUE(cable_robot::InverseKinematics(robot, d, pose));
    const cable_robot::SmallQpResult r =
        cable_robot::SolveSmallQp(cable_robot::TensionMarginLp(d.structure, w, robot.t_min, robot.t_max));
    EXPECT_TRUE(r.solved) << r.message;
    return r.x[5];
  };
  double region = INFINITY, gait = INFINITY;
  for (double x : {-0.05, 0.0, 0.05}) {
    for (double y : {-0.04, 0.01, 0.06}) {
      for (double t : {-5 * kDeg, 0.0, 5 * kDeg}) {
        for (double fx : {-60.0, 60.0}) {
          for (double fy : {-40.0, 40.0}) {
            for (double mz : {-2.0, 2.0}) region = std::min(region, margin({x, y, t}, {fx, fy, mz}));
          }
        }
      }
    }
  }
  for (int k = 0; k < 20; ++k) {
    const cable_robot::GaitState g = cable_robot::PaperGait(cable_robot::kPaperGaitPeriod * k / 20);
    const Eigen::Vector3d w = 1.5 * Eigen::Vector3d(15.0 * g.acceleration.x(), 15.0 * g.acceleration.y(),
                                                    0.5 * g.acceleration.z());
    gait = std::min(gait, margin(g.pose, w));
  }
  // Ipopt stops at its tolerance (1e-8 relative to the problem's scale): well inside 1e-4 N.
  EXPECT_NEAR(out[1], region, 1e-4);
  EXPECT_NEAR(out[2], gait, 1e-4);
  EXPECT_EQ(out[0], std::min(out[1], out[2]));
  EXPECT_GT(region, 10.0);  // feasible with room to spare: the margins compared are not at a limit
  EXPECT_GT(gait, 10.0);
}

// The robot's numbers do not depend on how its cables are numbered, nor (the frame turned
// with it) on the direction it faces: tension_feasibility of the pentagon with its cables
// in another order, and its smallest margin at poses and wrenches turned with the layout.
TEST(CableLayouts, NumbersDoNotDependOnCableOrderOrTheLayoutsDirection) {
  const CableRobotModel robot = Pentagon();
  const EvaluatorSpec* spec = FindEvaluator("tension_feasibility");
  Settings s = spec->Defaults();
  s["region_nodes"] = {3};
  s["gait_samples"] = {40};
  const auto e = spec->Make(s, *Planar(5));
  std::vector<double> out(3), relabelled(3);
  ASSERT_TRUE(e->Eval(GeneralParameters(robot), out).ok());
  const int order[] = {3, 0, 4, 2, 1};
  Eigen::Matrix2Xd a(2, 5), p(2, 5);
  for (int i = 0; i < 5; ++i) a.col(i) = robot.anchors.col(order[i]), p.col(i) = robot.attachments.col(order[i]);
  ASSERT_TRUE(e->Eval(GeneralParameters(CableRobotModel::Make(a, p, 10, 500)), relabelled).ok());
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(relabelled[k], out[k], 1e-9 * 500) << k;

  const double phi = 0.7;
  const Eigen::Matrix2d turn = Eigen::Rotation2Dd(phi).toRotationMatrix();
  const CableRobotModel turned = CableRobotModel::Make(turn * robot.anchors, turn * robot.attachments, 10, 500);
  cable_robot::CableRobotData d(robot), dt(turned);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1, 1);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector2d xy(0.1 * u(rng), 0.1 * u(rng)), f(60 * u(rng), 60 * u(rng));
    const double theta = 0.2 * u(rng), moment = 5 * u(rng);
    ASSERT_TRUE(cable_robot::InverseKinematics(robot, d, {xy.x(), xy.y(), theta}));
    const Eigen::Vector2d txy = turn * xy, tf = turn * f;
    ASSERT_TRUE(cable_robot::InverseKinematics(turned, dt, {txy.x(), txy.y(), theta}));
    const auto m = cable_robot::SmallestTensionMargin(robot, d, {{f.x(), f.y(), moment}});
    const auto mt = cable_robot::SmallestTensionMargin(turned, dt, {{tf.x(), tf.y(), moment}});
    ASSERT_TRUE(m && mt);
    EXPECT_NEAR(*mt, *m, 1e-9 * 500) << trial;
  }
}

const std::string kFiveCables = R"([study]
name = "five"

[problem]
kind = "cable_robot.planar"
cables = 5
t_min_N = 10.0
t_max_N = 500.0
anchor_1_x_mm = 0.0
anchor_1_y_mm = 1000.0
anchor_2_x_mm = -951.0
anchor_2_y_mm = 309.0
anchor_3_x_mm = -588.0
anchor_3_y_mm = -809.0
anchor_4_x_mm = "-anchor_3_x_mm"
anchor_4_y_mm = "anchor_3_y_mm"
anchor_5_x_mm = "-anchor_2_x_mm"
anchor_5_y_mm = "anchor_2_y_mm"
attachment_1_x_mm = 0.0
attachment_1_y_mm = 150.0
attachment_2_x_mm = -143.0
attachment_2_y_mm = 46.0
attachment_3_x_mm = -88.0
attachment_3_y_mm = -121.0
attachment_4_x_mm = 88.0
attachment_4_y_mm = -121.0
attachment_5_x_mm = 143.0
attachment_5_y_mm = 46.0

[[design]]
name = "anchor_1_y_mm"
lower = 500.0
upper = 1500.0

[objective]
evaluator = "cable_geometry"
output = "footprint_m2"
sense = "minimize"

[solver]
backend = "nlopt:LN_COBYLA"
)";

TEST(CableLayouts, AStudyGivesTheLayoutCableByCable) {
  const std::string text = Replace(kFiveCables, "anchor_1_y_mm = 1000.0\n", "");
  const Study s = ParseStudy(text, "s.toml");
  ASSERT_EQ(s.problem->kind, "cable_robot.planar");
  EXPECT_EQ(s.problem->shape.at("cables"), 5);
  EXPECT_EQ(s.problem->parameters.size(), 32u);
  std::vector<double> p;
  ASSERT_EQ(ParametersAt(s, std::vector<double>{1.2}, p), "");
  EXPECT_DOUBLE_EQ(p[s.problem->IndexOf("anchor_1_y")], 1.2);
  EXPECT_DOUBLE_EQ(p[s.problem->IndexOf("anchor_4_x")], 0.588);
  EXPECT_DOUBLE_EQ(p[s.problem->IndexOf("anchor_5_x")], 0.951);
  // The shape key stays in the resolved study, as written.
  EXPECT_EQ(FindEntry(s.resolved.problem->values, "cables")->value.integer, 5);
}

TEST(CableLayouts, TheShapeKeyIsCheckedWhereItIsWritten) {
  const std::string text = Replace(kFiveCables, "anchor_1_y_mm = 1000.0\n", "");
  ExpectError(Replace(text, "cables = 5", "cables = 2"), "6", {"cables", "[3, 64]", "got 2"});
  ExpectError(Replace(text, "cables = 5", "cables = 5.5"), "6", {"cables", "integer"});
  ExpectError(Replace(text, "cables = 5\n", ""), "4", {"cable_robot.planar needs 'cables'", "3 to 64"});
  // A coordinate of a cable the layout does not have.
  ExpectError(Replace(text, "t_min_N = 10.0", "t_min_N = 10.0\nanchor_6_x_mm = 1.0"), "8",
              {"'anchor_6_x_mm' is not a parameter of cable_robot.planar", "with cables = 5",
               "anchor_<i>_x runs from i = 1 to 5"});
  // A misspelt coordinate still gets the list of every parameter.
  ExpectError(Replace(text, "t_min_N = 10.0", "t_min_N = 10.0\nanchor_1_w_mm = 1.0"), "8",
              {"'anchor_1_w_mm' is not a parameter of cable_robot.planar; valid:", "anchor_5_y_mm"});
  // Every coordinate must be given: with 6 cables, cable 6's are missing.
  const auto errors = Errors(Replace(text, "cables = 5", "cables = 6"));
  ASSERT_FALSE(errors.empty());
  EXPECT_NE(errors[0].find("anchor_6_x"), std::string::npos) << errors[0];
  // The shape cannot be swept: a sweep would change the parameter list under the design.
  ExpectError(text + "\n[sweep]\ncables = [4, 5]\n", "43", {"'cables' shapes the problem", "cannot be swept"});
  // An invalid layout at the design's start: anchor 1 on anchor 2.
  ExpectError(Replace(Replace(text, "anchor_2_x_mm = -951.0", "anchor_2_x_mm = 0.0"), "anchor_2_y_mm = 309.0",
                      "anchor_2_y_mm = 1000.0"),
              "4", {"at the design's initial point", "coincide"});
}

// In a study, each cable's limits default to the common ones; one given overrides it, and
// a bad one is an error at its line that names the cable.
TEST(CableLayouts, AStudySetsACablesOwnLimits) {
  const std::string text = Replace(kFiveCables, "anchor_1_y_mm = 1000.0\n", "");
  const Study common = ParseStudy(text, "s.toml");
  std::vector<double> p;
  ASSERT_EQ(ParametersAt(common, std::vector<double>{1.0}, p), "");
  EXPECT_EQ(p[common.problem->IndexOf("t_max_3")], p[common.problem->IndexOf("t_max")]);
  EXPECT_EQ(p[common.problem->IndexOf("t_min_5")], p[common.problem->IndexOf("t_min")]);
  const Study own = ParseStudy(Replace(text, "t_min_N = 10.0", "t_min_N = 10.0\nt_max_3_N = 250.0"), "s.toml");
  ASSERT_EQ(ParametersAt(own, std::vector<double>{1.0}, p), "");
  EXPECT_EQ(p[own.problem->IndexOf("t_max_3")], 250.0);
  EXPECT_EQ(p[own.problem->IndexOf("t_max_2")], p[own.problem->IndexOf("t_max")]);
  // The defaults are derived parameters marked as such (the record and summary leave them out).
  auto defaults = [](const Study& s) {
    return std::count_if(s.derived->derived().begin(), s.derived->derived().end(),
                         [](const DerivedParameter& d) { return d.by_default; });
  };
  EXPECT_EQ(defaults(common), 10);  // 5 cables x 2
  EXPECT_EQ(defaults(own), 9);
  ExpectError(Replace(text, "t_min_N = 10.0", "t_min_N = 10.0\nt_min_4_N = 600.0"), "4",
              {"cable 4's tension limits", "got t_min = 600"});
}

TEST(CableLayouts, EvaluatorsOfOtherProblemsAreRefused) {
  ExpectError(Replace(Replace(kFiveCables, "anchor_1_y_mm = 1000.0\n", ""), "evaluator = \"cable_geometry\"", "evaluator = \"manipulability\""), "35",
              {"unknown evaluator 'manipulability' for problem cable_robot.planar", "tension_feasibility"});
  EXPECT_THROW(FindEvaluator("manipulability")->Make(FindEvaluator("manipulability")->Defaults(), *Planar(5)),
               std::invalid_argument);
  // A shaped kind's smallest problem: 3 cables.
  EXPECT_EQ(SmallestProblem("cable_robot.planar")->parameters.size(), 20u);
  EXPECT_THROW(SmallestProblem("cable_robot.nothing"), std::invalid_argument);
}

}  // namespace
}  // namespace rehabopt
