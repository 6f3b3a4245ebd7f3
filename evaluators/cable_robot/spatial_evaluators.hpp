#pragma once
// Evaluators of spatial cable robots (problem "cable_robot.spatial"). Wrenches are what the
// cables must apply to the platform (force, moment about its reference point): a box
// centre +- half, e.g. body-weight support plus what walking adds. Poses: position and
// roll, pitch, yaw (spatial_cable_robot.hpp).
#include "evaluators/registry.hpp"
#include "problems/cable_robot/spatial_cable_robot.hpp"
#include "problems/cable_robot/spatial_gait.hpp"
#include "problems/cable_robot/spatial_interference.hpp"

namespace rehabopt::cable_robot {

// The problem kinds the spatial evaluators and analyses take (cable_robot.spatial and
// cable_robot.spatial_suspended).
std::vector<std::string> SpatialProblemKinds();

// `spatial_frame`: the frame's extent (the anchors' bounding box): volume, width (x),
// depth (y), height (z).
EvaluatorSpec SpatialFrameSpec();
// `spatial_workspace`: the Monte-Carlo share of a box of poses (x, y, z, roll, pitch, yaw)
// at which every wrench of the load box is balanced within the tension limits, exactly
// per pose by the capacity hyperplanes; common random numbers, deterministic for any
// thread count.
EvaluatorSpec SpatialWorkspaceSpec();
// `spatial_interference`: Monte-Carlo shares of a pose box where cables interfere with each
// other, run through the platform, or the cables or the platform touch obstacles
// (problems/cable_robot/spatial_interference.hpp), the least clearance, a smooth companion,
// and the share both interference-free and wrench-feasible.
EvaluatorSpec SpatialInterferenceSpec();
// `spatial_trajectory`: along a trajectory CSV of 6-D poses and wrenches (derivatives as
// cable_trajectory's) or the 3-D gait (spatial_gait.hpp): the tension margin under the
// weight, inertia, support and the row's wrench, the shares of feasible and
// interference-free poses, and the cable speeds against the motors' limit.
EvaluatorSpec SpatialTrajectorySpec();

// The interference settings (cable_diameter, min_clearance, obstacles_file), shared by
// spatial_interference, spatial_trajectory and the spatial analyses, and their model
// (throws SettingError naming the setting).
std::vector<SettingSpec> SpatialInterferenceSettings();
SpatialInterferenceModel SpatialInterferenceModelFrom(const Settings& s);

// The load box's settings, shared by the spatial evaluators and analyses (load_centre,
// load_centre_moment, load, load_moment), and the box they set.
std::vector<SettingSpec> SpatialLoadSettings();
struct WrenchBox {
  Wrench6 centre, half;
};
WrenchBox SpatialLoadOf(const Settings& s);

// The 3-D gait's settings (amplitude, angle_amplitude, period) and the platform's (mass,
// inertia, gravity, support), which the gait analysis and spatial_trajectory share.
std::vector<SettingSpec> SpatialGaitSettings(const std::string& which);
SpatialGait SpatialGaitOf(const Settings& s);

// The platform moved along a gait: its mass, principal inertia, gravity and a constant
// support force, from the settings.
struct PlatformBody {
  explicit PlatformBody(const Settings& s);
  // What the cables apply: the weight and the inertial force, the support force, and the
  // moment that turns the platform (about its reference point, taken as its centre of mass).
  Wrench6 WrenchAlong(const SpatialGaitState& g) const;

  double mass;
  Eigen::Matrix3d inertia;  // principal, in the platform's frame
  Eigen::Vector3d gravity, support;
};

}  // namespace rehabopt::cable_robot
