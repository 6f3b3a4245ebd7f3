#include "problems/registry.hpp"

#include <stdexcept>

#include "problems/cable_robot/planar_cable_robot.hpp"
#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/gh_joint.hpp"

namespace rehabopt {

int ProblemSpec::IndexOf(std::string_view name) const {
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    if (parameters[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

const std::vector<ProblemSpec>& ProblemRegistry() {
  static const std::vector<ProblemSpec> registry{
      {"exoskeleton.gh_joint",
       "Equivalent GH joint of the upper-limb exoskeleton (paper 000, section 2.2): three "
       "concurrent revolute axes, axis 1 offset by (alpha, beta) as in Fig. 4b",
       exoskeleton::GhJointParameters(),
       nullptr},
      {"exoskeleton.arm",
       "The whole 7-DOF exoskeleton of paper 000 (Table 2, Eqs. 14-18): D-H chain with the "
       "parallelogram of Eq. 15; the GH offset is Table 2's (alpha, beta) = (30, 45) deg",
       exoskeleton::ArmParameters(),
       nullptr},
      {"cable_robot.planar_rectangle",
       "Planar 3-DOF pelvis robot with 4 cables (paper 001): anchors (+-a, +-b), platform "
       "attachments (+-e, +-f), tension limits",
       cable_robot::RectangleParameters(),
       [](const std::vector<double>& p) -> std::string {
         try {
           cable_robot::RectangleFrom(p);
         } catch (const std::invalid_argument& e) {
           return e.what();
         }
         return "";
       }},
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
