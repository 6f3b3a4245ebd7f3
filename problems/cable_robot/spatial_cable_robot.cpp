#include "problems/cable_robot/spatial_cable_robot.hpp"

#include <Eigen/Dense>
#include <cmath>
#include <stdexcept>
#include <string>

#include "problems/cable_robot/cable_checks.hpp"
#include "problems/cable_robot/capacity_hyperplanes.hpp"

namespace rehabopt::cable_robot {

SpatialCableRobot SpatialCableRobot::Make(Eigen::Matrix3Xd anchors, Eigen::Matrix3Xd attachments, double t_min,
                                          double t_max) {
  const int m = static_cast<int>(anchors.cols());
  if (m < kMinCables || m > kMaxCables) {
    throw std::invalid_argument("a spatial cable robot needs " + std::to_string(kMinCables) + " to " +
                                std::to_string(kMaxCables) + " cables, got " + std::to_string(m) +
                                " (6 DOF need at least 7 cables pulling for full constraint; a platform held by "
                                "fewer under gravity is not modelled)");
  }
  if (attachments.cols() != m) {
    throw std::invalid_argument(std::to_string(m) + " anchors but " + std::to_string(attachments.cols()) +
                                " attachments");
  }
  CheckCablePoints(anchors, attachments, t_min, t_max);
  const Eigen::Matrix3Xd spread = anchors.colwise() - anchors.col(0);
  if (Eigen::FullPivLU<Eigen::Matrix3Xd>(spread).rank() < 3) {
    throw std::invalid_argument("the anchors lie in one plane: no frame around the platform can pull it both ways "
                                "across that plane");
  }
  // Attachments on one line leave the platform free to turn about it at every pose (S has
  // rank 5 or less everywhere).
  if (Eigen::FullPivLU<Eigen::Matrix3Xd>(attachments.colwise() - attachments.col(0)).rank() < 2) {
    throw std::invalid_argument("the attachments lie on one line: the cables cannot turn the platform about it at any "
                                "pose (the structure matrix has rank 5 or less everywhere)");
  }
  SpatialCableRobot robot;
  robot.anchors = std::move(anchors);
  robot.attachments = std::move(attachments);
  robot.t_min = t_min;
  robot.t_max = t_max;
  return robot;
}

std::vector<ParameterSpec> SpatialParameters(int cables) {
  // A frame of up to 10 m either way; attachments within 2 m of the platform's reference point.
  std::vector<ParameterSpec> list;
  for (int i = 1; i <= cables; ++i) {
    const std::string n = std::to_string(i);
    for (const char* axis : {"x", "y", "z"}) {
      list.push_back({"anchor_" + n + "_" + axis, Quantity::kLength, -10.0, 10.0,
                      "frame anchor of cable " + n + ", " + axis + " (frame coordinates)"});
    }
    for (const char* axis : {"x", "y", "z"}) {
      list.push_back({"attachment_" + n + "_" + axis, Quantity::kLength, -2.0, 2.0,
                      "platform attachment of cable " + n + ", " + axis + " (platform coordinates)"});
    }
  }
  list.push_back({"t_min", Quantity::kForce, 0.0, 1e5, "smallest allowed cable tension"});
  list.push_back({"t_max", Quantity::kForce, 0.0, 1e5, "largest allowed cable tension"});
  return list;
}

SpatialCableRobot SpatialRobotFrom(int cables, std::span<const double> p) {
  CheckParameterCount(p, 6 * static_cast<std::size_t>(cables) + 2, "cable_robot.spatial");
  Eigen::Matrix3Xd anchors(3, cables), attachments(3, cables);
  for (int i = 0; i < cables; ++i) {
    anchors.col(i) << p[6 * i], p[6 * i + 1], p[6 * i + 2];
    attachments.col(i) << p[6 * i + 3], p[6 * i + 4], p[6 * i + 5];
  }
  return SpatialCableRobot::Make(std::move(anchors), std::move(attachments), p[6 * cables], p[6 * cables + 1]);
}

Eigen::Matrix3d RollPitchYaw(double roll, double pitch, double yaw) {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

SpatialCableData::SpatialCableData(const SpatialCableRobot& robot)
    : r(3, robot.num_cables()), u(3, robot.num_cables()), length(robot.num_cables()), structure(6, robot.num_cables()) {}

bool InverseKinematics(const SpatialCableRobot& robot, SpatialCableData& d, const Eigen::Vector3d& position,
                       const Eigen::Matrix3d& rotation) {
  d.r.noalias() = rotation * robot.attachments;
  bool ok = true;
  for (int i = 0; i < robot.num_cables(); ++i) {
    const Eigen::Vector3d cable = robot.anchors.col(i) - position - d.r.col(i);
    d.length[i] = cable.norm();
    ok &= d.length[i] > 1e-12;
    d.u.col(i) = cable / d.length[i];
    d.structure.col(i) << d.u.col(i), d.r.col(i).cross(d.u.col(i));
  }
  return ok;
}

Eigen::VectorXd CableSpeeds(const SpatialCableData& d, const Eigen::Vector3d& v, const Eigen::Vector3d& omega) {
  Eigen::Matrix<double, 6, 1> twist;
  twist << v, omega;
  return -(d.structure.transpose() * twist);
}

bool WrenchBoxFeasible(const SpatialCableRobot& robot, const SpatialCableData& d, const Wrench6& centre,
                       const Wrench6& half) {
  const double tol = 1e-12 * (1.0 + robot.t_max);
  // First a sufficient test, cheap: the tensions nearest to the limits' middle t_mid that
  // balance w, T(w) = t_mid + S+ (w - S t_mid) with S+ = S' (S S')^-1, are affine in w; when
  // they stay within the limits over the whole box, every wrench of it is feasible. Where
  // they do not (near the workspace's boundary), the exact test decides. Fixed-size storage
  // for up to kMaxCables columns: no allocation.
  using Columns = Eigen::Matrix<double, 6, Eigen::Dynamic, 0, 6, SpatialCableRobot::kMaxCables>;
  const Columns s = d.structure;
  const Eigen::LLT<Eigen::Matrix<double, 6, 6>> sst(s * s.transpose());
  if (sst.info() == Eigen::Success) {
    const double mid = 0.5 * (robot.t_min + robot.t_max), half_range = 0.5 * (robot.t_max - robot.t_min);
    const Columns x = sst.solve(s);  // (S S')^-1 S: its transpose is S+
    const Wrench6 rhs = centre - mid * s.rowwise().sum();
    const Eigen::Matrix<double, Eigen::Dynamic, 1, 0, SpatialCableRobot::kMaxCables, 1> deviation =
        (x.transpose() * rhs).cwiseAbs() + x.transpose().cwiseAbs() * half.cwiseAbs();
    if (deviation.maxCoeff() <= half_range) return true;
  }
  const CapacityHyperplanes h = CapacityHyperplanesOf(d.structure, robot.t_min - tol, robot.t_max + tol);
  return CapacityMarginOfBox(h, centre, half) >= 0;
}

}  // namespace rehabopt::cable_robot
