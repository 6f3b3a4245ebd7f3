#pragma once
// The robot models a study can name in `[problem] kind`, and the parameters each one is
// built from. A parameter is either a design variable or fixed in the study file. Some kinds
// are shaped by whole numbers of [problem] (`cables = 5`): their parameter list follows
// from those, so a study's problem is made from its kind and shape when the study is read.
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "problems/cable_robot/planar_cable_robot.hpp"
#include "problems/cable_robot/spatial_cable_robot.hpp"
#include "problems/common/parameters.hpp"

namespace rehabopt {

// A whole number of [problem] that shapes a kind's parameter list; always required.
struct ShapeKey {
  std::string name;
  int lower;
  int upper;
  std::string description;
};
using Shape = std::map<std::string, int, std::less<>>;

// One problem: a kind at a shape.
struct ProblemSpec {
  std::string kind;
  Shape shape;  // a value for each of its kind's shape keys
  std::vector<ParameterSpec> parameters;
  // "" when a full parameter vector (SI) describes a valid robot, else why not. Checked
  // when a study is loaded, at the design's initial point.
  std::function<std::string(const std::vector<double>&)> check;

  // Index into `parameters`, or -1.
  int IndexOf(std::string_view name) const;
};

struct ProblemKind {
  std::string kind;
  std::string description;
  std::vector<ShapeKey> shape_keys;
  std::function<ProblemSpec(const Shape&)> make;  // from a shape MakeProblem has checked

  // The problem at `shape`: throws std::invalid_argument naming the key for a missing,
  // unknown or out-of-range one.
  std::shared_ptr<const ProblemSpec> MakeProblem(const Shape& shape) const;
  // Each shape key at its lower end (the smallest problem of the kind: what `list` shows).
  Shape SmallestShape() const;
};

const std::vector<ProblemKind>& ProblemRegistry();
const ProblemKind* FindProblem(std::string_view kind);
// The problem of a kind at its smallest shape (the only one of a kind without shape keys);
// throws std::invalid_argument for an unknown kind.
std::shared_ptr<const ProblemSpec> SmallestProblem(std::string_view kind);

// How the parameter vector of a planar cable-robot problem describes its robot; throws
// std::invalid_argument for a problem of another kind.
cable_robot::PlanarLayout PlanarLayoutOf(const ProblemSpec& problem);
// The shape of a spatial cable-robot problem (cable_robot.spatial or
// cable_robot.spatial_suspended; its parameters: SpatialParameters); throws
// std::invalid_argument for a problem of another kind.
cable_robot::SpatialShape SpatialShapeOf(const ProblemSpec& problem);

}  // namespace rehabopt
