#include "problems/registry.hpp"

#include <numbers>
#include <stdexcept>

#include "problems/cable_robot/planar_cable_robot.hpp"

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
        {"beta", Quantity::kAngle, -pi / 2, pi / 2, "elevation of the axis-1 offset (Fig. 4b)"}},
       nullptr},
      {"exoskeleton.arm",
       "The whole 7-DOF exoskeleton of paper 000 (Table 2, Eqs. 14-18): D-H chain with the "
       "parallelogram of Eq. 15; the GH offset is Table 2's (alpha, beta) = (30, 45) deg",
       {{"base_height", Quantity::kLength, 0.0, 2.0, "l1 + d1: row 1's d"},
        {"shoulder_offset", Quantity::kLength, 0.0, 2.0, "0.5 l3 + l5: row 1's a"},
        {"clavicle", Quantity::kLength, 0.0, 1.0, "l_sg: the parallelogram's link"},
        {"link_angle", Quantity::kAngle, -pi, pi, "g: the link's angle to the sagittal axis"},
        {"gh_height", Quantity::kLength, -1.0, 1.0, "Eq. 15's z: l4 + (0.5 l3 + l5) tan(beta) / cos(alpha)"},
        {"upper_arm", Quantity::kLength, 0.05, 1.0, "l6"},
        {"forearm", Quantity::kLength, 0.05, 1.0, "l7"},
        {"elbow_offset", Quantity::kLength, 0.0, 0.5, "l9"},
        {"forearm_slider", Quantity::kLength, -0.5, 0.5, "d2, a passive slider, locked"},
        {"handle", Quantity::kLength, -0.5, 0.5,
         "d3: wrist centre to the handle frame 11 along z10 (negative: towards the hand, as rows 5 and 8 go down "
         "the arm with negative d)"}},
       nullptr},
      {"cable_robot.planar_rectangle",
       "Planar 3-DOF pelvis robot with 4 cables (paper 001): anchors (+-a, +-b), platform "
       "attachments (+-e, +-f), tension limits",
       {{"a", Quantity::kLength, 1e-3, 10.0, "half width of the anchor rectangle (x)"},
        {"b", Quantity::kLength, 1e-3, 10.0, "half depth of the anchor rectangle (y)"},
        {"e", Quantity::kLength, 0.0, 2.0, "half width of the platform attachments (x)"},
        {"f", Quantity::kLength, 0.0, 2.0, "half depth of the platform attachments (y)"},
        {"t_min", Quantity::kForce, 0.0, 1e5, "smallest allowed cable tension"},
        {"t_max", Quantity::kForce, 0.0, 1e5, "largest allowed cable tension"}},
       [](const std::vector<double>& p) -> std::string {
         try {
           cable_robot::CableRobotModel::Rectangle(p[0], p[1], p[2], p[3], p[4], p[5]);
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
