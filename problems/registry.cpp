#include "problems/registry.hpp"

#include <stdexcept>

#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/gh_joint.hpp"

namespace rehabopt {
namespace {
constexpr const char* kRectangle = "cable_robot.planar_rectangle";
constexpr const char* kPlanar = "cable_robot.planar";

ProblemSpec PlanarProblem(const char* kind, Shape shape, const cable_robot::PlanarLayout& layout) {
  return {kind, std::move(shape), layout.Parameters(), [layout](const std::vector<double>& p) -> std::string {
            try {
              layout.RobotFrom(p);
            } catch (const std::invalid_argument& e) {
              return e.what();
            }
            return "";
          }};
}
}  // namespace

int ProblemSpec::IndexOf(std::string_view name) const {
  for (std::size_t i = 0; i < parameters.size(); ++i) {
    if (parameters[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

std::shared_ptr<const ProblemSpec> ProblemKind::MakeProblem(const Shape& shape) const {
  for (const auto& [name, value] : shape) {
    bool known = false;
    for (const ShapeKey& k : shape_keys) known = known || k.name == name;
    if (!known) throw std::invalid_argument(kind + " has no shape key '" + name + "'");
  }
  for (const ShapeKey& k : shape_keys) {
    const auto it = shape.find(k.name);
    if (it == shape.end()) throw std::invalid_argument(kind + " needs '" + k.name + "' (" + k.description + ")");
    if (it->second < k.lower || it->second > k.upper) {
      throw std::invalid_argument(k.name + " must be a whole number from " + std::to_string(k.lower) + " to " +
                                  std::to_string(k.upper) + ", got " + std::to_string(it->second));
    }
  }
  return std::make_shared<const ProblemSpec>(make(shape));
}

Shape ProblemKind::SmallestShape() const {
  Shape shape;
  for (const ShapeKey& k : shape_keys) shape.emplace(k.name, k.lower);
  return shape;
}

const std::vector<ProblemKind>& ProblemRegistry() {
  using cable_robot::PlanarLayout;
  static const std::vector<ProblemKind> registry{
      {"exoskeleton.gh_joint",
       "Equivalent GH joint of the upper-limb exoskeleton (paper 000, section 2.2): three "
       "concurrent revolute axes, axis 1 offset by (alpha, beta) as in Fig. 4b",
       {},
       [](const Shape&) { return ProblemSpec{"exoskeleton.gh_joint", {}, exoskeleton::GhJointParameters(), nullptr}; }},
      {"exoskeleton.arm",
       "The whole 7-DOF exoskeleton of paper 000 (Table 2, Eqs. 14-18): D-H chain with the "
       "parallelogram of Eq. 15; the GH offset is Table 2's (alpha, beta) = (30, 45) deg",
       {},
       [](const Shape&) { return ProblemSpec{"exoskeleton.arm", {}, exoskeleton::ArmParameters(), nullptr}; }},
      {kRectangle,
       "Planar 3-DOF pelvis robot with 4 cables (paper 001): anchors (+-a, +-b), platform "
       "attachments (+-e, +-f), tension limits",
       {},
       [](const Shape&) { return PlanarProblem(kRectangle, {}, PlanarLayout::Rectangle()); }},
      {kPlanar,
       "Planar 3-DOF cable robot of any layout: cable i (1 .. cables) runs from the frame "
       "anchor (anchor_i_x, anchor_i_y) to the platform attachment (attachment_i_x, "
       "attachment_i_y), in platform coordinates; common tension limits",
       {{"cables", PlanarLayout::kMinCables, PlanarLayout::kMaxCables, "the number of cables"}},
       [](const Shape& shape) { return PlanarProblem(kPlanar, shape, PlanarLayout::General(shape.at("cables"))); }},
  };
  return registry;
}

const ProblemKind* FindProblem(std::string_view kind) {
  for (const ProblemKind& p : ProblemRegistry()) {
    if (p.kind == kind) return &p;
  }
  return nullptr;
}

std::shared_ptr<const ProblemSpec> FixedProblem(std::string_view kind) {
  const ProblemKind* k = FindProblem(kind);
  if (!k) throw std::invalid_argument("unknown problem kind '" + std::string(kind) + "'");
  if (!k->shape_keys.empty()) throw std::invalid_argument(k->kind + " needs its shape (" + k->shape_keys[0].name + ")");
  return k->MakeProblem({});
}

cable_robot::PlanarLayout PlanarLayoutOf(const ProblemSpec& problem) {
  if (problem.kind == kRectangle) return cable_robot::PlanarLayout::Rectangle();
  if (problem.kind == kPlanar) return cable_robot::PlanarLayout::General(problem.shape.at("cables"));
  throw std::invalid_argument(problem.kind + " is not a planar cable robot");
}

}  // namespace rehabopt
