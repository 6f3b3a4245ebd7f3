// [requirements] (engine/study_requirements.hpp): settings stated once for every evaluator
// and analysis that declares them, a table's own value winning; the errors of a key no table
// takes and of a key that is not a requirement; settings read under their earlier names; and
// the registry's rule that a requirement has one default per problem kind.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "engine/study.hpp"
#include "evaluators/analysis.hpp"
#include "evaluators/registry.hpp"
#include "study_text.hpp"

namespace rehabopt {
namespace {
using study_text::Errors;
using study_text::ExpectError;
using study_text::Replace;

// The paper's robot: tension margin over a region as the objective, a constraint on the
// interference share, the workspace analysis, and the requirements once (lines 10-14).
const std::string kStudy = R"([study]
name = "r"
[problem]
kind = "cable_robot.planar_rectangle"
a_mm = 1000.0
b_mm = 1000.0
f_mm = 250.0
t_min_N = 10.0
t_max_N = 500.0
[requirements]
region_x_mm = [-20.0, 20.0]
region_theta_deg = [-3.0, 3.0]
load_N = [150.0, 120.0]
cable_diameter_mm = 6.0
[[design]]
name = "e_mm"
lower = 50.0
upper = 150.0
[objective]
evaluator = "tension_feasibility"
output = "margin_N"
sense = "maximize"
region_nodes = 2
[[constraint]]
evaluator = "cable_interference"
output = "cable_cable"
upper = 0.0
load_N = [10.0, 10.0]
samples = 50
[solver]
backend = "grid"
[[analysis]]
kind = "cable_robot.workspace"
samples = 100
)";

const std::vector<double>& SettingOf(const std::vector<EvaluatorUse>& uses, const std::string& evaluator,
                                     const std::string& name) {
  for (const EvaluatorUse& u : uses) {
    if (u.spec->name == evaluator) return u.settings.at(name);
  }
  throw std::invalid_argument(evaluator);
}

TEST(Requirements, EveryTableThatDeclaresOneTakesItUnlessItSaysOtherwise) {
  const Study s = ParseStudy(kStudy, "s.toml");
  constexpr double kMm = 1e-3, kDeg = 3.141592653589793 / 180;
  EXPECT_EQ(SettingOf(s.evaluators, "tension_feasibility", "region_x"), (std::vector<double>{-20 * kMm, 20 * kMm}));
  EXPECT_EQ(SettingOf(s.evaluators, "tension_feasibility", "region_theta"), (std::vector<double>{-3 * kDeg, 3 * kDeg}));
  EXPECT_EQ(SettingOf(s.evaluators, "tension_feasibility", "load"), (std::vector<double>{150, 120}));
  // What no requirement says stays at its default; the constraint's own load wins.
  EXPECT_EQ(SettingOf(s.evaluators, "tension_feasibility", "region_y"), (std::vector<double>{-12.5 * kMm, 12.5 * kMm}));
  EXPECT_EQ(SettingOf(s.evaluators, "cable_interference", "region_x"), (std::vector<double>{-20 * kMm, 20 * kMm}));
  EXPECT_EQ(SettingOf(s.evaluators, "cable_interference", "cable_diameter"), (std::vector<double>{6 * kMm}));
  EXPECT_EQ(SettingOf(s.evaluators, "cable_interference", "load"), (std::vector<double>{10, 10}));
  ASSERT_EQ(s.analyses.size(), 1u);
  EXPECT_EQ(s.analyses[0].settings.at("region_theta"), (std::vector<double>{-3 * kDeg, 3 * kDeg}));
  EXPECT_EQ(s.analyses[0].settings.at("load"), (std::vector<double>{150, 120}));
  EXPECT_EQ(s.analyses[0].settings.at("cable_diameter"), (std::vector<double>{6 * kMm}));
  // The resolved study says what each table uses, and keeps [requirements].
  const std::string text = SpecText(s.resolved);
  EXPECT_NE(text.find("[requirements]\nregion_x_mm = [-20.0, 20.0]"), std::string::npos) << text;
  EXPECT_NE(text.find("samples = 50\ncable_diameter_mm = 6.0\ncable_layers = [0.0]\n"), std::string::npos) << text;
  EXPECT_NE(text.find("region_theta_deg = [-3.0, 3.0]\nregion_x_mm = [-20.0, 20.0]\nregion_y_mm = [-12.5, 12.5]"),
            std::string::npos) << text;
  EXPECT_NE(text.find("load_N = [10.0, 10.0]"), std::string::npos) << text;
  // It reads back into the same settings.
  const Study again = ParseStudy(text, "resolved.toml");
  ASSERT_EQ(again.evaluators.size(), s.evaluators.size());
  for (std::size_t k = 0; k < s.evaluators.size(); ++k) EXPECT_EQ(again.evaluators[k].settings, s.evaluators[k].settings);
  EXPECT_EQ(again.analyses[0].settings, s.analyses[0].settings);
}

TEST(Requirements, AComparisonMetricsEvaluatorTakesThemToo) {
  const std::string text = kStudy + R"([reference]
e_mm = 100.0
[comparison]
maximize = ["workspace_area.closure_area_m2"]
)";
  const Study s = ParseStudy(text, "s.toml");
  constexpr double kDeg = 3.141592653589793 / 180;
  EXPECT_EQ(SettingOf(s.evaluators, "workspace_area", "region_theta"), (std::vector<double>{-3 * kDeg, 3 * kDeg}));
  EXPECT_EQ(SettingOf(s.evaluators, "workspace_area", "load"), (std::vector<double>{150, 120}));
}

TEST(Requirements, BadKeysAreRefusedAtTheirLine) {
  // A key no table of this study declares; then one that is a resolution, not a requirement.
  ExpectError(Replace(kStudy, "cable_diameter_mm = 6.0", "region_z_mm = [-1.0, 1.0]"), 14,
              {"[requirements]", "'region_z_mm'", "not a setting of an evaluator or analysis this study uses",
               "region_theta_deg", "load_N"});
  ExpectError(Replace(kStudy, "cable_diameter_mm = 6.0", "samples = 10"), 14,
              {"[requirements]", "'samples'", "not what the robot must do"});
  ExpectError(Replace(kStudy, "cable_diameter_mm = 6.0", "region_x_deg = [1.0, 2.0]"), 14,
              {"'region_x_deg'", "not a setting"});
  // A value out of range is refused where it is written, for the first table that reads it.
  const auto errors = Errors(Replace(kStudy, "cable_diameter_mm = 6.0", "cable_diameter_mm = -1.0"));
  ASSERT_FALSE(errors.empty());
  EXPECT_NE(errors[0].find("s.toml:14:"), std::string::npos) << errors[0];
  EXPECT_NE(errors[0].find("cable_diameter"), std::string::npos) << errors[0];
  // A requirement and a sweep of the same setting: the sweep says where the clash is.
  const auto swept = Errors(Replace(kStudy, "[requirements]", "[sweep]\nload_N = [[10.0, 10.0], [20.0, 20.0]]\n[requirements]"));
  ASSERT_FALSE(swept.empty());
  EXPECT_NE(swept[0].find("also set here"), std::string::npos) << swept[0];
}

TEST(Requirements, EarlierNamesAreReadAsTheNewOnesWithAWarning) {
  const std::string text = kStudy + "region_theta_deg = [-1.0, 1.0]\n";  // [[analysis]]'s own
  const Study own = ParseStudy(Replace(text, "region_theta_deg = [-1.0, 1.0]\n", "total_theta_deg = [-1.0, 1.0]\n"), "s.toml");
  const double deg = 3.141592653589793 / 180;
  EXPECT_EQ(own.analyses[0].settings.at("region_theta"), (std::vector<double>{-1 * deg, 1 * deg}));  // not the requirement's
  bool warned = false;
  for (const std::string& w : own.warnings) warned |= w.find("'total_theta_deg'") != std::string::npos &&
                                                     w.find("is now 'region_theta_deg'") != std::string::npos;
  EXPECT_TRUE(warned);
  EXPECT_NE(SpecText(own.resolved).find("region_theta_deg = [-1.0, 1.0]"), std::string::npos);
  EXPECT_EQ(SpecText(own.resolved).find("total_theta_deg"), std::string::npos);
}

// One default per requirement within a problem kind, the same type and the same flag: the
// name means one thing for every evaluator and analysis of a robot.
TEST(Requirements, EachHasOneDefaultPerProblemKind) {
  struct Seen {
    const SettingSpec* spec;
    std::string owner;
  };
  int checked = 0;
  for (const ProblemKind& kind : ProblemRegistry()) {
    std::map<std::string, Seen> first;
    auto consider = [&](const std::vector<SettingSpec>& settings, const std::string& owner) {
      for (const SettingSpec& ss : settings) {
        const auto [it, fresh] = first.emplace(ss.name, Seen{&ss, owner});
        if (fresh) continue;
        const SettingSpec& a = *it->second.spec;
        if (!a.requirement && !ss.requirement) continue;
        ++checked;
        const std::string both = ss.name + ": " + it->second.owner + " and " + owner + " (" + kind.kind + ")";
        EXPECT_EQ(a.requirement, ss.requirement) << both;
        EXPECT_EQ(a.quantity, ss.quantity) << both;
        EXPECT_EQ(a.type, ss.type) << both;
        EXPECT_EQ(a.default_value, ss.default_value) << both;
      }
    };
    for (const EvaluatorSpec& e : EvaluatorRegistry()) {
      if (e.Evaluates(kind.kind)) consider(e.settings, e.name);
    }
    for (const AnalysisSpec& a : AnalysisRegistry()) {
      if (std::find(a.problem_kinds.begin(), a.problem_kinds.end(), kind.kind) != a.problem_kinds.end()) {
        consider(a.settings, a.name);
      }
    }
  }
  EXPECT_GT(checked, 40);  // region, loads, motion and interference settings shared by several
}

}  // namespace
}  // namespace rehabopt
