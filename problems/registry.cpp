#include "problems/registry.hpp"

#include <numbers>

namespace rehabopt {

int ProblemSpec::IndexOf(std::string_view name) const {
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    if (parameters[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

const std::vector<ProblemSpec>& ProblemRegistry() {
  constexpr double pi = std::numbers::pi;
  static const std::vector<ProblemSpec> registry{
      {"exoskeleton.gh_joint",
       "Equivalent GH joint of the upper-limb exoskeleton (paper 000, section 2.2): three "
       "concurrent revolute axes, axis 1 offset by (alpha, beta) as in Fig. 4b",
       {{"alpha", Quantity::kAngle, -pi, pi, "azimuth of the axis-1 offset (Fig. 4b)"},
        {"beta", Quantity::kAngle, -pi / 2, pi / 2, "elevation of the axis-1 offset (Fig. 4b)"}}},
  };
  return registry;
}

const ProblemSpec* FindProblem(std::string_view kind) {
  for (const ProblemSpec& p : ProblemRegistry()) {
    if (p.kind == kind) return &p;
  }
  return nullptr;
}

}  // namespace rehabopt
