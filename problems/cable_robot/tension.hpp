#pragma once
// Tension distribution for S T = w with t_min <= T <= t_max (paper Eq. 2: T = pinv(S) w +
// T_null). For m = n + 1 cables (the paper's 4 cables, 3 DOF) in closed form along the
// one-dimensional null space; for more cables as for any robot (tension_distribution.hpp).
#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "problems/cable_robot/planar_cable_robot.hpp"
#include "problems/cable_robot/tension_distribution.hpp"

namespace rehabopt::cable_robot {

// After InverseKinematics. `wrench` (Fx, Fy, Mz) is what the cables must apply, N and N m.
TensionResult DistributeTensions(const CableRobotModel& model, const CableRobotData& data, const Eigen::Vector3d& wrench);

// The smallest DistributeTensions(...).margin over the wrenches at this pose, without the
// tensions; nullopt when the structure matrix is singular here. Above 4 cables from the
// capacity hyperplanes (TensionMargin: the margin LP's optimum, exactly, without an LP; the
// hyperplanes made once for the list); otherwise by DistributeTensions.
std::optional<double> SmallestTensionMargin(const CableRobotModel& model, const CableRobotData& data,
                                            const std::vector<Eigen::Vector3d>& wrenches);

// The tensions TensionsFeasible accepts, per cable: [t_min_i, t_max_i] widened by
// 1e-12 (1 + the largest t_max_i).
std::pair<Eigen::VectorXd, Eigen::VectorXd> FeasibleTensionRange(const CableRobotModel& model);

// DistributeTensions(...).feasible(), without building the result: allocation-free for 4
// cables; above, exact by the capacity hyperplanes (capacity_hyperplanes.hpp) of the limits
// FeasibleTensionRange gives, without an LP.
bool TensionsFeasible(const CableRobotModel& model, const CableRobotData& data, const Eigen::Vector3d& wrench);
// TensionsFeasible for every wrench of the list at this pose (the hyperplanes made once).
bool AllTensionsFeasible(const CableRobotModel& model, const CableRobotData& data,
                         const std::vector<Eigen::Vector3d>& wrenches);

// Positive tensions can balance any wrench: S has rank 3 and a strictly positive null vector.
bool WrenchClosure(const CableRobotModel& model, const CableRobotData& data);

// The null-space direction of a 3 x 4 structure matrix (m = n + 1), from its 3 x 3 minors;
// zero when S has rank < 3.
Eigen::Vector4d NullVector(const Eigen::Matrix<double, 3, 4>& structure);

}  // namespace rehabopt::cable_robot
