#pragma once
// Evaluators of planar cable robots: the paper's rectangle ("cable_robot.planar_rectangle")
// and any layout ("cable_robot.planar"), the robot built from the parameters by the
// problem's PlanarLayout. Wrenches are what the cables must apply to the
// platform: an external load box (+-Fx, +-Fy, +-Mz, its 8 corners, which suffice since
// the feasible wrenches form a convex set) and, along the gait of Eq. 12, the pelvis's
// inertial wrench (m a_x, m a_y, I epsilon) times a load factor.
#include "evaluators/registry.hpp"
#include "problems/cable_robot/interference.hpp"
#include "problems/cable_robot/planar_cable_robot.hpp"

namespace rehabopt::cable_robot {

// The problem kinds the planar evaluators and analyses take.
std::vector<std::string> PlanarProblemKinds();

// The 8 corners of the load box (Fx, Fy, Mz) = (+-load[0], +-load[1], +-moment).
std::vector<Eigen::Vector3d> LoadCorners(const std::vector<double>& load, double moment);

// The settings of an interference model (cable_diameter, cable_layers, min_clearance,
// obstacles_file), which the interference evaluator and the analyses share.
std::vector<SettingSpec> InterferenceSettings();
// Their model for a robot of `layout`; throws SettingError naming the setting.
InterferenceModel InterferenceModelFrom(const Settings& s, const PlanarLayout& layout);

// `paper_outputs` ("auto", "on", "off"): whether paper 001's own test (section 2.2) and its
// areas are reported; "auto" for the paper's rectangle (cable_robot.planar_rectangle) only,
// so that a robot of one's own gets no rows about the paper's.
SettingSpec PaperOutputsSetting();
bool PaperOutputs(const Settings& s, const ProblemSpec& problem);

// `cable_geometry`: footprint (the frame's area), width and depth.
EvaluatorSpec CableGeometrySpec();
// `tension_feasibility`: the smallest tension margin over a grid of the required region
// under the load box, and along the gait; negative when some wrench cannot be balanced.
EvaluatorSpec TensionFeasibilitySpec();
// `cable_workspace_coverage`: Monte-Carlo fraction of the required region (x, y, theta)
// that is wrench-feasible under the load box; common random numbers (fixed seed).
EvaluatorSpec CableWorkspaceCoverageSpec();
// `workspace_area`: Monte-Carlo areas of the wrench-closure and the wrench-feasible
// workspace over the frame, for every theta of a range (a slice when the range is one
// angle), and with paper_outputs those of the paper's controllable workspace and where the
// paper's test and wrench closure disagree.
EvaluatorSpec WorkspaceAreaSpec();
// `cable_interference`: Monte-Carlo shares of the required region's poses where cables
// interfere with each other (within a layer), run through the platform, or the cables or
// the platform touch obstacles (problems/cable_robot/interference.hpp), the least clearance,
// a smooth companion, and the share both interference-free and wrench-feasible.
EvaluatorSpec CableInterferenceSpec();
// `cable_trajectory`: along a trajectory CSV (timed poses, optional wrenches; derivatives by
// the quadratic through neighbouring rows) or the paper's gait: the tension margin under the
// inertial wrench (times load_factor) plus the row's, the shares of feasible and
// interference-free poses, and the cable speeds and accelerations against the motors' limits.
EvaluatorSpec CableTrajectorySpec();
// `gait_cable_rates`: peak cable speed and acceleration and the tension range along Eq. 12.
EvaluatorSpec GaitCableRatesSpec();

}  // namespace rehabopt::cable_robot
