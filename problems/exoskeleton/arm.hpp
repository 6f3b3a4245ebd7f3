#pragma once
// The whole 7-DOF exoskeleton (paper 000, section 3.1, Table 2, Eqs. 14-18), standard
// D-H with the parallelogram row 2' of Eq. 15 (a translation of the GH centre, no
// rotation). Active joints, in order: the parallelogram (Table 2's theta2: shoulder-girdle
// protraction/retraction), theta3, theta4, theta5 (the offset GH joint), theta7 (elbow),
// theta9, theta10 (wrist). Table 2 has no row 6; its rows 7 and 9 carry the elbow's offset
// l9 out and back. Every length the paper does not print is an assumption of the study file.
#include <Eigen/Geometry>
#include <array>
#include <span>
#include <vector>

#include "problems/common/parameters.hpp"

namespace rehabopt::exoskeleton {

inline constexpr int kArmJoints = 7;
using ArmJoints = std::array<double, kArmJoints>;

// Table 3's mechanism range of each joint (ArmJointTable's lower or upper ends).
std::array<double, kArmJoints> Table3Stops(bool upper);

struct ArmDimensions {  // SI
  double base_height = 0.0;      // l1 + d1: row 1's d
  double shoulder_offset = 0.0;  // 0.5 l3 + l5: row 1's a
  double clavicle = 0.0;         // l_sg: the parallelogram's link
  double link_angle = 0.0;       // g: the link's angle to the sagittal axis at theta2 = 0
  double gh_height = 0.0;        // l4 + (0.5 l3 + l5) tan(beta) / cos(alpha): Eq. 15's z
  double upper_arm = 0.0;        // l6
  double forearm = 0.0;          // l7
  double elbow_offset = 0.0;     // l9
  double forearm_slider = 0.0;   // d2 (a passive slider, locked in the analysis)
  double handle = 0.0;           // d3: wrist centre to the handle frame 11
  // Each joint's mechanism stops, as anatomical angles (ArmJointTable's order): a designer's
  // choice, Table 3's mechanism column by default. lower <= upper.
  std::array<double, kArmJoints> stop_lower = Table3Stops(false), stop_upper = Table3Stops(true);
};

// exoskeleton.arm's parameters, and the arm of a parameter vector in their order (throws
// std::invalid_argument for a joint whose lower stop is above its upper one).
const std::vector<ParameterSpec>& ArmParameters();
ArmDimensions ArmFrom(std::span<const double> params);

struct ArmPose {
  Eigen::Isometry3d handle;      // frame 11 in the base frame
  Eigen::Vector3d gh_centre;     // origin of frames 2', 2, 3, 4
  Eigen::Vector3d elbow;         // origin of frame 5
  Eigen::Vector3d wrist;         // origin of frames 9, 10
  std::array<Eigen::Vector3d, kArmJoints> axes;     // each active joint's axis (base frame)
  std::array<Eigen::Vector3d, kArmJoints> origins;  // a point on it
  Eigen::Vector3d parallelogram_rate;               // d gh_centre / d theta2
};

// q: the seven active joints' D-H angles (rad).
void ArmForwardKinematics(const ArmDimensions& dims, const ArmJoints& q, ArmPose& pose);

// The handle alone, for loops over many postures: the constant rows precomputed, one
// inline sine and cosine per joint, no 4 x 4 products. HandlePosition carries a point back
// through the chain row by row; HandleFrame carries the frame (rotation and position) from
// the base out, as KDL's recursive solver does. Both equal ArmForwardKinematics to
// round-off (tested).
class ArmHandleKinematics {
 public:
  explicit ArmHandleKinematics(const ArmDimensions& dims);
  Eigen::Vector3d HandlePosition(const ArmJoints& q) const;
  Eigen::Isometry3d HandleFrame(const ArmJoints& q) const;

  // kLanes postures at once, as structure of arrays (q[j][i]: joint j of posture i): the
  // same arithmetic as HandlePosition, bit for bit, in a loop over the postures that the
  // compiler turns into vector instructions (an AVX2 copy is picked at load time on CPUs
  // that have it).
  static constexpr int kLanes = 8;
  using Lanes = std::array<double, kLanes>;
  void HandlePositions(const std::array<Lanes, kArmJoints>& q, std::array<Lanes, 3>& p) const;

 private:
  struct Row {
    double d, a, cos_alpha, sin_alpha;
  };
  ArmDimensions dims_;
  std::array<Row, 10> rows_;  // Table 2 rows 1, 2, 3, 4, 5, 7, 8, 9, 10, 11
  std::array<double, 2> fixed_theta_cos_sin_;  // row 2's constant -60 deg
};

// Geometric Jacobian of the handle frame (rows: linear velocity, then angular velocity).
Eigen::Matrix<double, 6, kArmJoints> ArmJacobian(const ArmPose& pose);

// sqrt(det(J J^T)) and the 2-norm condition number of J.
struct ArmDexterity {
  double manipulability;
  double condition_number;
};
ArmDexterity Dexterity(const Eigen::Matrix<double, 6, kArmJoints>& jacobian);

// The mapping between anatomical angles and D-H angles: D-H = anatomical + zero, where
// `zero` is the D-H posture of the paper's trajectory start theta0 (section 3.3, the arm
// hanging, palm facing the body; Table 3's measurement posture). theta0 lists six values
// for seven joints: the wrist's last one is taken as 0.
struct AnatomicalJoint {
  const char* name;
  double zero;            // D-H angle at anatomical zero, rad
  double lower, upper;    // mechanism range (Table 3), anatomical, rad: the stops' defaults
};
const std::array<AnatomicalJoint, kArmJoints>& ArmJointTable();

}  // namespace rehabopt::exoskeleton
