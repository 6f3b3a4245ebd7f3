#pragma once
// The robot models a study can name in `[problem] kind`, and the parameters each one is
// built from. A parameter is either a design variable or fixed in the study file.
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include "problems/common/parameters.hpp"

namespace rehabopt {

struct ProblemSpec {
  std::string kind;
  std::string description;
  std::vector<ParameterSpec> parameters;
  // "" when a full parameter vector (SI) describes a valid robot, else why not. Checked
  // when a study is loaded, at the design's initial point.
  std::function<std::string(const std::vector<double>&)> check;

  // Index into `parameters`, or -1.
  int IndexOf(std::string_view name) const;
};

const std::vector<ProblemSpec>& ProblemRegistry();
const ProblemSpec* FindProblem(std::string_view kind);

}  // namespace rehabopt
