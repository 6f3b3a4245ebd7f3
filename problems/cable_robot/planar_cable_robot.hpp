#pragma once
// Planar cable-driven parallel robot (paper 001_43d8d960ee309568): a platform with pose
// (x, y, theta) pulled by m >= 3 cables from frame anchors A_i to platform attachments P_i.
// Conventions (the paper's, sections 1 and 3.1): L_i = A_i - P_i points from the platform
// to the frame, u_i = L_i / l_i, r_i = R(theta) P_i^B is the attachment relative to the
// platform centre. A cable pulls the platform along +u_i, so the structure matrix of
// Eq. 1 has columns [u_i; r_i x u_i] and S T = w balances the wrench w the cables must
// apply. Model/Data split: the model is immutable, Data is per-thread scratch.
#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "problems/common/parameters.hpp"

namespace rehabopt::cable_robot {

// The convex hull of points (columns), counter-clockwise, without collinear points: fewer
// than 3 columns when the points are collinear or coincide.
Eigen::Matrix2Xd ConvexHull(const Eigen::Matrix2Xd& points);

struct CableRobotModel {
  Eigen::Matrix2Xd anchors;      // A_i in the frame, one column per cable (m)
  Eigen::Matrix2Xd attachments;  // P_i in the platform frame
  double t_min = 0.0;            // N: the common limits ...
  double t_max = 0.0;            // N
  Eigen::VectorXd t_lower;       // N: ... and each cable's, the common ones unless set per cable
  Eigen::VectorXd t_upper;
  Eigen::Matrix2Xd hull;         // the anchors' convex hull, counter-clockwise: the frame
  Eigen::Matrix3Xd hull_lines;   // its edges as (nx, ny, c): inside when nx x + ny y > c
  Eigen::VectorXd home_side;     // sign of r_i x u_i at pose (0, 0, 0), for PaperControllable

  int num_cables() const { return static_cast<int>(anchors.cols()); }

  // Checks the layout; throws std::invalid_argument naming what is wrong: fewer than 3
  // cables, unequal counts, non-finite coordinates, coincident or collinear anchors,
  // attachments that all coincide (S rank-deficient at every pose), t_min < 0 or t_min > t_max
  // (common or a cable's). Empty t_lower / t_upper: the common limits for every cable.
  static CableRobotModel Make(Eigen::Matrix2Xd anchors, Eigen::Matrix2Xd attachments, double t_min, double t_max,
                              Eigen::VectorXd t_lower = {}, Eigen::VectorXd t_upper = {});
  // The paper's rectangle: A = (-a,-b), (a,-b), (a,b), (-a,b); P = (-e,-f), (e,-f), (e,f), (-e,f).
  static CableRobotModel Rectangle(double a, double b, double e, double f, double t_min, double t_max);
};

// How a planar problem's parameter vector describes its robot, and its parameter list in
// that order:
// - the paper's rectangle (cable_robot.planar_rectangle): [a, b, e, f, t_min, t_max];
// - any layout (cable_robot.planar) of `cables` cables: anchor_i_x, anchor_i_y,
//   attachment_i_x, attachment_i_y for i = 1 .. cables, then t_min, t_max (common limits),
//   then t_min_i, t_max_i for each cable (each the common one unless a study sets it).
// RobotFrom throws std::invalid_argument for a vector of the wrong length or an invalid robot.
struct PlanarLayout {
  static constexpr int kMinCables = 3;
  static constexpr int kMaxCables = 64;  // far above any published planar robot; bounds the parameter list

  bool rectangle = true;
  int cables = 4;

  static PlanarLayout Rectangle() { return {true, 4}; }
  static PlanarLayout General(int cables);  // throws outside [kMinCables, kMaxCables]

  std::vector<ParameterSpec> Parameters() const;
  CableRobotModel RobotFrom(std::span<const double> params) const;
};

struct CableRobotData {
  explicit CableRobotData(const CableRobotModel& model);
  Eigen::Matrix2Xd r;          // R(theta) P_i^B
  Eigen::Matrix2Xd p;          // P_i in the frame
  Eigen::Matrix2Xd cable;      // L_i = A_i - P_i
  Eigen::VectorXd length;      // l_i
  Eigen::Matrix2Xd u;          // u_i
  Eigen::Matrix3Xd structure;  // S = J^T (3 x m), columns [u_i; r_i x u_i]
};

// Eqs. 3-4 and the structure matrix of Eq. 1 at pose (x, y, theta). False when a cable
// has zero length (P_i on A_i), where u_i is undefined.
bool InverseKinematics(const CableRobotModel& model, CableRobotData& data, const Eigen::Vector3d& pose);

// Every attachment point strictly inside the frame (the anchors' convex hull).
bool InsideFrame(const CableRobotModel& model, const CableRobotData& data);

// InverseKinematics for a pose that must keep the platform inside the frame: false when it
// does not (checked before the cables are computed: workspaces reject such poses early) or
// a cable has zero length. On false the cable data are not for this pose.
bool PlacePlatform(const CableRobotModel& model, CableRobotData& data, const Eigen::Vector3d& pose);

// Cable speeds and accelerations (Eqs. 5-11) for the platform twist (vx, vy, omega) and
// its derivative (ax, ay, epsilon), after InverseKinematics at the same pose:
//   l'_i  = -u_i . P'_i,                     P'_i  = v + omega k x r_i
//   l''_i = -u_i . P''_i + (|P'_i|^2 - l'_i^2) / l_i,   P''_i = a + epsilon k x r_i - omega^2 r_i.
// The printed Eqs. 6, 8 and 9 carry +u_i . W_pi: with u_i pointing from P_i to A_i that is
// the rate of -l_i (docs/cable-robot.md); the velocity Jacobian is -S^T.
void CableRates(const CableRobotData& data, const Eigen::Vector3d& twist, const Eigen::Vector3d& acceleration,
                Eigen::Ref<Eigen::VectorXd> speed, Eigen::Ref<Eigen::VectorXd> acceleration_out);

// The paper's controllable-workspace test (section 2.2): the reference point P lies on
// the same side of every cable line P_i A_i as at the reference pose (0, 0, 0); call after
// InverseKinematics.
bool PaperControllable(const CableRobotModel& model, const CableRobotData& data);

}  // namespace rehabopt::cable_robot
