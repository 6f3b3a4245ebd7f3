#pragma once
// For tests that load study texts: the errors of a text, a text with one part replaced, and
// the check that a text has exactly one error, where and what it should be.
#include <gtest/gtest.h>

#include <initializer_list>
#include <regex>
#include <string>
#include <vector>

#include "engine/study.hpp"

namespace rehabopt::study_text {

// The [problem] table of exo_workspace.toml's arm (exoskeleton.arm), every dimension given,
// for study texts to put after their [study] table.
inline const std::string kArmProblem = R"([problem]
kind = "exoskeleton.arm"
base_height_mm = 0.0
shoulder_offset_mm = 150.0
clavicle_mm = 150.0
link_angle_deg = 90.0
gh_height_mm = 0.0
upper_arm_mm = 321.5
forearm_mm = 243.5
elbow_offset_mm = 50.0
forearm_slider_mm = 0.0
handle_mm = -80.0
)";

// A grid over the GH joint's two angles for mu_max: the smallest study with design variables.
inline const std::string kGhGrid = R"([study]
name = "t"

[problem]
kind = "exoskeleton.gh_joint"

[[design]]
name = "alpha_deg"
lower = 0.0
upper = 90.0

[[design]]
name = "beta_deg"
lower = 0.0
upper = 90.0

[objective]
evaluator = "manipulability"
output = "mu_max"
sense = "maximize"

[solver]
backend = "grid"
)";

// A grid over the cable robot's frame height b (500…1500 mm, every `grid_step_mm`) for its
// Monte-Carlo wrench-closure area at theta = 0 (one orientation): about 5 ms of work per
// 100,000 samples per node, so that runs can be stopped mid-way. `e_mm` is the [problem]'s
// e line, or a [sweep] table over e; `solvers` are the [[solver]] tables.
inline std::string CableAreaGrid(const std::string& name, const std::string& e_mm, double grid_step_mm, int samples,
                                 const std::string& solvers = "[[solver]]\nbackend = \"grid\"\n") {
  return "[study]\nname = \"" + name + R"("
[problem]
kind = "cable_robot.planar_rectangle"
a_mm = 1000.0
f_mm = 250.0
t_min_N = 10.0
t_max_N = 500.0
)" + e_mm + R"(
[[design]]
name = "b_mm"
lower = 500.0
upper = 1500.0
grid_step = )" + std::to_string(grid_step_mm) + R"(
[objective]
evaluator = "workspace_area"
output = "closure_area_m2"
sense = "maximize"
region_theta_deg = [0.0, 0.0]
samples = )" + std::to_string(samples) + "\n" + solvers;
}

// The error messages of a study text (as file "s.toml", one study), or an empty list when it loads.
inline std::vector<std::string> Errors(const std::string& text) {
  try {
    ParseStudy(text, "s.toml");
    return {};
  } catch (const StudyError& e) {
    return e.issues();
  }
}

// `text` with the first `from` replaced by `to` (which must be there).
inline std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  return pos == std::string::npos ? text : text.replace(pos, from.size(), to);
}

// Exactly one error, at `at` ("8": line 8, any column; "8:15": line 8, column 15), containing
// every one of `parts`.
inline void ExpectError(const std::string& text, const std::string& at, std::initializer_list<std::string> parts) {
  const auto errors = Errors(text);
  ASSERT_EQ(errors.size(), 1u) << (errors.empty() ? "no error" : errors[0] + " ...");
  const std::string& e = errors[0];
  const std::string where = at.find(':') == std::string::npos ? at + ":\\d+" : at;
  EXPECT_TRUE(std::regex_search(e, std::regex("^s\\.toml:" + where + ": "))) << e;
  for (const auto& p : parts) EXPECT_NE(e.find(p), std::string::npos) << "'" << p << "' not in: " << e;
}
inline void ExpectError(const std::string& text, int line, std::initializer_list<std::string> parts) {
  ExpectError(text, std::to_string(line), parts);
}

}  // namespace rehabopt::study_text
