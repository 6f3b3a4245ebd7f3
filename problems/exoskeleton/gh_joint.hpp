#pragma once
// The equivalent glenohumeral (GH) joint of the exoskeleton paper (000_4582aeedab009592,
// section 2.2, Fig. 4): three revolute joints whose axes meet in one point. Joint 1 is
// the proximal joint; joint 2 is shoulder flexion theta2; joint 3 is distal.
//
// Geometry (frame of Fig. 4, base frame = joint-1 frame):
//   axis 2 at zero angles = (0, -1, 0), axis 3 at zero angles = (0, 0, 1);
//   orthogonal case (Fig. 4a): axis 1 = (-1, 0, 0), which gives Eq. 9's J1;
//   offset case (Fig. 4b):     axis 1 = -(cos a cos b, sin a cos b, sin b).
// The offset direction is the one whose first column of Eq. 10 is printed in the paper;
// it gives Eq. 11 (det J2 = sin b sin t2 + cos a cos b cos t2). docs/gh-joint.md records
// what in the printed Eq. 10 does not follow from this geometry.
#include <Eigen/Core>
#include <span>
#include <vector>

#include "problems/common/parameters.hpp"

namespace rehabopt::exoskeleton {

// exoskeleton.gh_joint's parameters: the axis-1 offset (alpha, beta) of Fig. 4b.
const std::vector<ParameterSpec>& GhJointParameters();
struct GhOffset {
  double alpha, beta;  // rad
};
GhOffset GhOffsetFrom(std::span<const double> params);  // ordered as GhJointParameters()

// Immutable: the joint axes in the base frame at zero joint angles (unit vectors).
struct GhJointModel {
  Eigen::Vector3d axis1;
  Eigen::Vector3d axis2;
  Eigen::Vector3d axis3;

  static GhJointModel Orthogonal();
  // Axis 1 tilted by the two angles of Fig. 4b (radians).
  static GhJointModel WithOffsetAxis1(double alpha, double beta);
};

// Orientation of the distal link, R1(q1) R2(q2) R3(q3), each a rotation about its axis.
Eigen::Matrix3d GhOrientation(const GhJointModel& model, const Eigen::Vector3d& q);

// Angular-velocity Jacobian: column i is joint axis i in the base frame at q,
// i.e. [a1, R1 a2, R1 R2 a3]; omega = J qdot.
Eigen::Matrix3d GhJacobian(const GhJointModel& model, const Eigen::Vector3d& q);

// det J depends on theta2 only, and exactly as c cos(theta2) + s sin(theta2):
// det = a1 . (R1 a2 x R1 R2 a3) = a1 . (a2 x R2 a3) since R1 turns about a1, and
// Rodrigues' formula for R2 a3 leaves a2 x (...) = (a2 x a3) cos + (a2 x (a2 x a3)) sin.
struct FlexionDeterminant {
  double cos_coeff = 0.0;
  double sin_coeff = 0.0;

  double At(double theta2) const;
  // Amplitude sqrt(c^2 + s^2): the largest |det J| over all flexion angles (Eq. 13).
  double Amplitude() const;
  // True when det J vanishes at every flexion angle (e.g. axis 1 parallel to axis 2).
  bool IsIdenticallyZero() const;
};
FlexionDeterminant GhFlexionDeterminant(const GhJointModel& model);

// Every theta2 in [lo, hi] (radians) where det J = 0, ascending. Empty when the
// determinant vanishes identically (the caller must check IsIdenticallyZero()).
std::vector<double> SingularFlexionAngles(const FlexionDeterminant& det, double lo, double hi);

// Smallest and mean |det J| over the flexion interval [lo, hi], in closed form.
struct FlexionDeterminantStats {
  double min_abs = 0.0;
  double mean_abs = 0.0;
};
FlexionDeterminantStats AbsDeterminantStats(const FlexionDeterminant& det, double lo, double hi);

}  // namespace rehabopt::exoskeleton
