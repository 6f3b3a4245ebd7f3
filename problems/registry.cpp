#include "problems/registry.hpp"

#include <stdexcept>

#include "problems/cable_robot/spatial_cable_robot.hpp"
#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/gh_joint.hpp"

namespace rehabopt {
namespace {
constexpr const char* kRectangle = "cable_robot.planar_rectangle";
constexpr const char* kPlanar = "cable_robot.planar";
constexpr const char* kSpatial = "cable_robot.spatial";
constexpr const char* kSuspended = "cable_robot.spatial_suspended";

// A problem's check from the function that builds its robot (and throws for an invalid one).
template <typename Build>
std::function<std::string(const std::vector<double>&)> CheckBy(Build build) {
  return [build](const std::vector<double>& p) -> std::string {
    try {
      build(p);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
}

ProblemSpec PlanarProblem(const char* kind, Shape shape, const cable_robot::PlanarLayout& layout) {
  return {kind, std::move(shape), layout.Parameters(), CheckBy([layout](const std::vector<double>& p) { layout.RobotFrom(p); })};
}

ProblemSpec SpatialProblem(const char* kind, const Shape& shape) {
  const cable_robot::SpatialShape spatial = SpatialShapeOf(ProblemSpec{kind, shape, {}, nullptr});
  return ProblemSpec{kind, shape, cable_robot::SpatialParameters(spatial.cables),
                     CheckBy([spatial](const std::vector<double>& p) { cable_robot::SpatialRobotFrom(spatial, p); })};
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
       "parallelogram of Eq. 15; the GH offset is Table 2's (alpha, beta) = (30, 45) deg; each "
       "joint's mechanism stops (<joint>_lower, <joint>_upper) default to Table 3",
       {},
       [](const Shape&) {
         return ProblemSpec{"exoskeleton.arm", {}, exoskeleton::ArmParameters(),
                            CheckBy([](const std::vector<double>& p) { exoskeleton::ArmFrom(p); })};
       }},
      {kRectangle,
       "Planar 3-DOF pelvis robot with 4 cables (paper 001): anchors (+-a, +-b), platform "
       "attachments (+-e, +-f), tension limits",
       {},
       [](const Shape&) { return PlanarProblem(kRectangle, {}, PlanarLayout::Rectangle()); }},
      {kPlanar,
       "Planar 3-DOF cable robot of any layout: cable i (1 .. cables) runs from the frame "
       "anchor (anchor_i_x, anchor_i_y) to the platform attachment (attachment_i_x, "
       "attachment_i_y), in platform coordinates; tension limits common or per cable (t_min_i, t_max_i)",
       {{"cables", PlanarLayout::kMinCables, PlanarLayout::kMaxCables, "the number of cables"}},
       [](const Shape& shape) { return PlanarProblem(kPlanar, shape, PlanarLayout::General(shape.at("cables"))); }},
      {kSpatial,
       "Spatial 6-DOF cable robot of any layout: cable i (1 .. cables) runs from the frame anchor "
       "(anchor_i_x, _y, _z) to the platform attachment (attachment_i_x, _y, _z), in platform "
       "coordinates; tension limits common or per cable; orientation as roll, pitch, yaw about the frame's x, y, z",
       {{"cables", cable_robot::SpatialCableRobot::kMinCables, cable_robot::SpatialCableRobot::kMaxCables,
         "the number of cables (7 at least: 6 DOF pulled both ways)"}},
       [](const Shape& shape) { return SpatialProblem(kSpatial, shape); }},
      {kSuspended,
       "Spatial 6-DOF cable robot held up by gravity: as cable_robot.spatial, but 6 cables suffice "
       "and the anchors may lie in one plane (a ceiling); the cables need only balance the "
       "required wrenches (whose centre must carry the platform's weight), not pull both ways",
       {{"cables", cable_robot::SpatialCableRobot::kMinSuspendedCables, cable_robot::SpatialCableRobot::kMaxCables,
         "the number of cables (6 at least: one per DOF)"}},
       [](const Shape& shape) { return SpatialProblem(kSuspended, shape); }},
  };
  return registry;
}

const ProblemKind* FindProblem(std::string_view kind) {
  for (const ProblemKind& p : ProblemRegistry()) {
    if (p.kind == kind) return &p;
  }
  return nullptr;
}

std::shared_ptr<const ProblemSpec> SmallestProblem(std::string_view kind) {
  const ProblemKind* k = FindProblem(kind);
  if (!k) throw std::invalid_argument("unknown problem kind '" + std::string(kind) + "'");
  return k->MakeProblem(k->SmallestShape());
}

cable_robot::PlanarLayout PlanarLayoutOf(const ProblemSpec& problem) {
  if (problem.kind == kRectangle) return cable_robot::PlanarLayout::Rectangle();
  if (problem.kind == kPlanar) return cable_robot::PlanarLayout::General(problem.shape.at("cables"));
  throw std::invalid_argument(problem.kind + " is not a planar cable robot");
}

cable_robot::SpatialShape SpatialShapeOf(const ProblemSpec& problem) {
  using cable_robot::Suspension;
  if (problem.kind == kSpatial) return {problem.shape.at("cables"), Suspension::kFullyConstrained};
  if (problem.kind == kSuspended) return {problem.shape.at("cables"), Suspension::kSuspended};
  throw std::invalid_argument(problem.kind + " is not a spatial cable robot");
}

}  // namespace rehabopt
