#pragma once
// The whole 7-DOF exoskeleton (paper 000, section 3.1, Table 2, Eqs. 14-18), standard
// D-H with the parallelogram row 2' of Eq. 15 (a translation of the GH centre, no
// rotation). Active joints, in order: the parallelogram (Table 2's theta2: shoulder-girdle
// protraction/retraction), theta3, theta4, theta5 (the offset GH joint), theta7 (elbow),
// theta9, theta10 (wrist). Table 2 has no row 6; its rows 7 and 9 carry the elbow's offset
// l9 out and back. Every length the paper does not print is an assumption of the study file.
#include <Eigen/Geometry>
#include <array>
#include <numbers>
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
  // The GH joint's axis-1 offset (Fig. 4b), which sets Table 2's rows 2 and 3 (GhRowsFor);
  // the paper's choice by default.
  double gh_alpha = std::numbers::pi / 6, gh_beta = std::numbers::pi / 4;
  // Each joint's mechanism stops, as anatomical angles (ArmJointTable's order): a designer's
  // choice, Table 3's mechanism column by default. lower <= upper.
  std::array<double, kArmJoints> stop_lower = Table3Stops(false), stop_upper = Table3Stops(true);
  // The passive sliders' travel from their rest position (the arm hanging): P1 (lateral,
  // in row 1's d) and P2 (the upper-arm cuff, along the humerus). The paper prints no
  // strokes; +-50 mm by default covers the 40 and 48 mm that 60 deg of elevation needs
  // (exoskeleton.shoulder_chain). lower <= upper.
  double p1_lower = -0.05, p1_upper = 0.05, p2_lower = -0.05, p2_upper = 0.05;
  // How far the telescoping upper-arm and forearm links (l6, l7) adjust either side of their
  // nominal lengths to fit a person (the paper's adjustment joints P_a; it prints no range:
  // +-30 mm by default).
  double upper_arm_adjustment = 0.03, forearm_adjustment = 0.03;
  // The hand connection's passive revolute (`hand_connection = "handle"` of the following
  // evaluators; docs/exoskeleton.md, "The hand connection"): its axis through the wrist
  // centre, at the zero posture turned from anterior (across the palm) towards lateral by the
  // azimuth and towards the forearm by the elevation, and its range. The paper has no such
  // joint: across the palm (0, 0) and +-90 deg, beyond the human wrist's -70..85 deg of
  // flexion, by default. lower <= upper.
  double handle_axis_azimuth = 0.0, handle_axis_elevation = 0.0;
  double handle_joint_lower = -std::numbers::pi / 2, handle_joint_upper = std::numbers::pi / 2;
};

// The handle joint's axis at the zero posture (base frame, unit).
Eigen::Vector3d HandleAxisAtZero(const ArmDimensions& dims);

// Table 2's fixed rows of the GH joint from its axis-1 offset (alpha, beta) of Fig. 4b, with
// frame 1 as Fig. 4's frame: row 2 (theta = alpha - 90 deg, twist = 90 deg + beta) turns z2
// onto axis 1, -(cos a cos b, sin a cos b, sin b); row 3's twist is the angle between axes 1
// and 2, acos(sin a cos b). (30, 45) deg gives row 2's printed -60 and 135 deg exactly and
// 69.295 deg where Table 2 prints 69. Row 4's -90 deg (axes 2 and 3 orthogonal) is fixed.
struct GhRows {
  double row2_theta, row2_twist, row3_twist;  // rad
};
GhRows GhRowsFor(double alpha, double beta);

// exoskeleton.arm's parameters, and the arm of a parameter vector in their order (throws
// std::invalid_argument for a joint or slider whose lower limit is above its upper one, or
// an offset that puts GH axis 1 on axis 2, or a handle axis in the plane of the wrist's two).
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
  std::array<double, 2> fixed_theta_cos_sin_;  // row 2's constant theta (-60 deg in Table 2)
};

// Geometric Jacobian of the handle frame (rows: linear velocity, then angular velocity).
Eigen::Matrix<double, 6, kArmJoints> ArmJacobian(const ArmPose& pose);

// sqrt(det(J J^T)) and the 2-norm condition number of J.
struct ArmDexterity {
  double manipulability;
  double condition_number;
};
ArmDexterity Dexterity(const Eigen::Matrix<double, 6, kArmJoints>& jacobian);

// The whole arm's manipulability at the handle with the Jacobian's linear rows over the
// arm's length l6 + l7, so that it is a number free of units: sqrt(det(J J^T)).
double ScaledManipulability(const ArmDimensions& dims, const ArmJoints& q, ArmPose& scratch);

// The active joints by the motion each drives, with Table 3's mechanism range.
struct AnatomicalJoint {
  const char* name;
  double lower, upper;    // mechanism range (Table 3), anatomical, rad: the stops' defaults
};
const std::array<AnatomicalJoint, kArmJoints>& ArmJointTable();

// The mapping between anatomical and D-H angles: D-H = anatomical + zero, the zero being the
// D-H posture with the arm hanging, palm towards the body (Table 3's measurement posture).
// There the GH axes are Fig. 4's zero configuration (axis 2 along frame 1's -y, axis 3 along
// its z, up the arm) and the elbow axis is parallel to axis 2: the paper's trajectory start
// theta0 = (0, 112, -139, 0, 0, 0) deg is that posture to Table 2's rounding (section 3.3;
// theta0 lists six values for seven joints, the wrist's last taken as 0). theta3, theta4,
// theta5 come from FollowHumerus on the assembly branch, the others are 0.
ArmJoints ArmJointZeros(const ArmDimensions& dims);

// The GH joint's branch (FollowHumerus) that the mechanism is assembled in: the one of the
// zero posture, where det[z2 z3 z4] is Eq. 11's cos a cos b (axis 2 along -y). +1 for the
// paper's design, where theta0 has det = 0.612; +1 also where the zero is singular.
int GhAssemblyBranch(const ArmDimensions& dims);

}  // namespace rehabopt::exoskeleton
