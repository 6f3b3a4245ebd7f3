#pragma once
// Following a human arm with the exoskeleton's chain (issue 13): the GH joint's three
// revolute joints (Table 2 rows 3-5, axes concurrent, 1 and 2 at any angle) set for a
// humerus orientation in closed form, and numerically with Ceres as a check.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <string>

#include "problems/common/fast_sincos.hpp"
#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/shoulder_chain.hpp"

namespace rehabopt::exoskeleton {

// Where the GH joints put the upper arm: in frame 1 (= frame 2', the parallelogram does not
// turn it), the humerus axis z4 (from the elbow up the arm) and the elbow axis z5.
struct GhFrames {
  Eigen::Vector3d axis1, axis2, humerus, elbow_axis;  // z2, z3, z4, z5
};
GhFrames GhFramesAt(const GhRows& rows, const std::array<double, 3>& theta);  // theta3, theta4, theta5

// The GH joints' D-H angles for a humerus axis and an elbow axis (unit, orthogonal, frame
// 1). Axis 3 is the humerus, so axis 2 must be orthogonal to it and at the twist t of row 3
// from axis 1: z3 = a z2 + b h + c (z2 x h) with c = +-sqrt(sin^2 t - k^2) / (1 - k^2),
// k = z2 . h. Two solutions where |k| < sin t, one (a singularity) where |k| = sin t, none
// closer to axis 1: the humerus cannot point within 90 deg - t of +-axis 1. det[z2 z3 z4]
// = -c (1 - k^2), so the two solutions are the two signs of the GH determinant: a motion
// stays on one branch unless it passes the singularity, and `branch` (+1 or -1) names it.
struct GhSolution {
  bool ok = false;                   // false: the humerus is out of the joint's reach
  std::array<double, 3> theta{};     // theta3, theta4, theta5 (rad, in (-pi, pi])
  double determinant = 0.0;          // det[z2 z3 z4] = z2 . (z3 x z4), the GH joint's |det J| with sign
  double reach_margin = 0.0;         // sin t - |k|: 0 at the singularity, < 0 out of reach
};
GhSolution FollowHumerus(const GhRows& rows, const Eigen::Vector3d& humerus, const Eigen::Vector3d& elbow_axis,
                         int branch);

// The same with the design's constants (frame 2, axis 1, row 3's twist) computed once: what
// FollowHumerus and the posture follower call. The angles' sines and cosines come from the
// axes themselves, so the only transcendental calls are the three atan2.
class GhJointSolver {
 public:
  explicit GhJointSolver(const GhRows& rows);
  GhSolution Solve(const Eigen::Vector3d& humerus, const Eigen::Vector3d& elbow_axis, int branch) const;
  const Eigen::Vector3d& axis1() const { return axis1_; }
  double twist() const { return rows_.row3_twist; }

 private:
  GhRows rows_;
  Eigen::Matrix3d frame2_t_;  // frame 2's axes in frame 1, transposed
  Eigen::Vector3d axis1_;
  double sin_t_, cos_t_;
};

// The same three angles by least squares on the chain's frames (Ceres, from `start`): an
// independent check of the closed form. ok when the axes match to 1e-9. Throws
// std::runtime_error in a build without Ceres.
GhSolution FollowHumerusNumerically(const GhRows& rows, const Eigen::Vector3d& humerus,
                                    const Eigen::Vector3d& elbow_axis, const std::array<double, 3>& start);

// A human arm posture for a right arm, in the base frame's axes (x anterior, y up, z
// lateral: the thorax axes of the ISB). The plane of elevation and the elevation are ISB's
// (Wu et al. 2005, humerus Y-X-Y; plane 0: abduction in the frontal plane, 90 deg:
// flexion). The axial rotation (> 0: internal) is measured from where a plain swing in the
// plane of elevation (about the horizontal axis across it) leaves the hanging arm: ISB's
// third angle plus the plane of elevation, so that the humerus is Ry(plane) Rx(-elevation)
// Ry(axial_rotation - plane). ISB's angle alone is not a clinical rotation -- a plain
// swing in the flexion plane has ISB rotation -90 deg -- and this one is: the hanging arm's
// rotation whatever the plane, ISB's in the frontal plane; Table 3's limits apply to it.
// The forearm turns by elbow_flexion about the humerus's lateral axis, then by
// forearm_rotation (pronation > 0) about its own long axis; the hand by wrist_flexion
// (flexion > 0) about the rotated forearm's flexion axis, then by wrist_deviation (radial
// deviation, Table 3's abduction, > 0) about the floating one (HandRotation). All zero: the
// arm hanging, palm towards the body (Table 3's measurement posture).
struct ArmPosture {
  double plane_of_elevation = 0, elevation = 0, axial_rotation = 0, elbow_flexion = 0;  // rad
  double forearm_rotation = 0, wrist_flexion = 0, wrist_deviation = 0;                  // rad
  bool MovesWrist() const { return forearm_rotation != 0 || wrist_flexion != 0 || wrist_deviation != 0; }
};

// The humerus's axis up the arm and the elbow's axis (base frame) of a posture: HumerusAxes's
// Ry(plane) Rx(-elevation) Ry(rotation - plane) in closed form, one inline sine and cosine
// per angle (tested equal), for the loops over many postures.
inline void HumerusUpAndElbow(const ArmPosture& a, Eigen::Vector3d& up, Eigen::Vector3d& elbow) {
  double sp, cp, se, ce, sr, cr;
  FastSinCos(a.plane_of_elevation, sp, cp);
  FastSinCos(a.elevation, se, ce);
  FastSinCos(a.axial_rotation - a.plane_of_elevation, sr, cr);  // ISB's third angle
  up = {-se * sp, ce, -se * cp};
  elbow = {cp * sr + sp * ce * cr, se * cr, -sp * sr + cp * ce * cr};
}

// The joints before the wrist: the girdle, the GH joint's three and the elbow (ArmJointTable's
// first five).
inline constexpr int kShoulderAndElbowJoints = 5;

// The hand's rotation from its zero relative to the forearm, in the forearm frame that is the
// base frame at the zero posture (x anterior, y up the forearm, z lateral): Ry(forearm
// rotation) Rx(wrist flexion) Rz(wrist deviation). With the palm towards the body, pronation
// turns it backwards, flexion moves the fingers towards it, radial deviation towards the thumb.
Eigen::Matrix3d HandRotation(const ArmPosture& posture);
// The inverse: the forearm rotation, wrist flexion and deviation (written into `posture`) of a
// hand rotation, flexion in [-90, 90] deg, the other two in (-180, 180].
void SetHandAngles(const Eigen::Matrix3d& hand, ArmPosture& posture);

// The wrist with the hand connection's joint: three revolutes about unit axes a (theta9), b
// (theta10) and c (the handle), given at the zero posture in one frame, so that the hand
// turns by exp(a t9) exp(b t10) exp(c th) (a product of exponentials). For a rotation R:
// R c = exp(a t9) exp(b t10) c fixes t9 and t10 (two rotations taking c to R c: the
// intermediate z = exp(b t10) c has a.z = a.Rc, b.z = b.c, |z| = 1, so z = x a + y b +
// g (a x b) with g = +-sqrt(...): none where the square is negative, one at the wrist's
// singularity, where g = 0 and a, exp(a t9) b, R c are coplanar); R^T a fixes th alike.
// Of the two, the branch is the one of the zero posture (the sign of c . (a x b)).
struct WristSolution {
  bool ok = false;               // false: no wrist angles give R (the handle axis tilted towards b)
  std::array<double, 3> theta{};  // t9, t10, th (rad, in (-pi, pi])
  double determinant = 0;        // det[a, exp(a t9) b, R c]: 0 at the wrist's singularity, with the branch's sign
};
class WristSolver {
 public:
  WristSolver(const Eigen::Vector3d& a, const Eigen::Vector3d& b, const Eigen::Vector3d& c);
  WristSolution Solve(const Eigen::Matrix3d& r) const;
  // For HandRotation(hand), without making the matrix: what the follower calls.
  WristSolution Solve(const ArmPosture& hand) const;
  // The determinant at the zero rotation, c . (a x b): its sign names the assembly branch.
  double ZeroDeterminant() const { return det_; }

 private:
  WristSolution Solve(const Eigen::Vector3d& rc, const Eigen::Vector3d& rta) const;  // R c, R^T a
  Eigen::Vector3d a_, b_, c_, ab_, bc_cross_;  // a x b, b x c
  double cab_, bc_, ac_, det_, ab_bc_;  // a.b, b.c, a.c, c.(a x b), (a x b).(b x c)
  double inv_ab_norm2_, inv_off_c_, w_from_z_, branch_;  // 1 / |a x b|^2, 1 / (1 - (b.c)^2), |a x b|^2 / |b x c|^2
};

// The handle frame's rotation with the handle joint turned by `handle` about its axis
// (HandleAxisAtZero, carried into frame 11): the hand's orientation of the whole chain.
Eigen::Matrix3d HandFrame(const ArmDimensions& dims, const ArmJoints& q, double handle);

// The wrist's three angles for the hand rotation R (HandRotation's) by least squares on the
// whole chain's hand frame (Ceres, from `start`): an independent check of WristSolver. ok
// when the frames match to 1e-9. Throws std::runtime_error in a build without Ceres.
WristSolution FollowWristNumerically(const ArmDimensions& dims, const Eigen::Matrix3d& r, const std::array<double, 3>& start);

// The exoskeleton's configuration for one posture, on the mechanism's assembly branch.
struct PostureFollow {
  bool reachable = false;  // the humerus is outside the GH joint's dead cone around axis 1
  const char* open = nullptr;  // why the girdle chain does not close (SolveGirdleSliders), or null
  ArmJoints q{};           // D-H angles
  std::array<double, kArmJoints> anatomical{};  // q - zero, in (-pi, pi]
  // The wrist (WristSolver): in reach, the handle joint's turn (which a rigid hand connection
  // cannot make: docs/exoskeleton.md), the wrist's determinant.
  bool wrist_reachable = true;
  double handle = 0, wrist_determinant = 0;
  double p1 = 0, p2 = 0;   // the sliders' travel from rest (m)
  double gh_determinant = 0;  // det[z2 z3 z4]: the GH joint's |det J| with the branch's sign
  // The angle from the humerus to the nearest direction where the GH joint is singular
  // (the cone at 90 deg -+ t around axis 1); the humerus is in reach inside it.
  double singularity_distance = 0;  // rad
};

// Follows human postures with one design: the GH joint in closed form (FollowHumerus), the
// girdle's motion (the shoulder rhythm moves the human GH centre) taken up by the
// parallelogram, P1 and P2 (SolveGirdleSliders, the closed form of Eqs. 3-8), the elbow
// one to one (D-H theta7 = elbow flexion: +90 deg points the forearm forward, tested), the
// wrist and the handle joint for the hand (WristSolver, the wrist centres coinciding).
//
// The human's clavicle (SC joint to GH centre) is the exoskeleton's parallelogram link by
// default; a person's own `human_clavicle` scales the GH centre's motion, which the sliders
// take up, the mechanism fitted so that both GH centres and the sliders' rest coincide
// with the arm hanging.
// Where the GH joint's singular set (the humerus directions at 90 deg -+ t from axis 1,
// t row 3's twist) comes nearest to a range of humerus directions.
struct SingularSetApproach {
  double distance = 0;  // rad; 0 where the set crosses the range
  double plane_of_elevation = 0, elevation = 0;  // a direction of the range where it is nearest (on it, if it crosses)
};

class ArmFollower {
 public:
  ArmFollower(const ArmDimensions& dims, const GirdleRhythm& rhythm, double human_clavicle = NAN);
  PostureFollow Follow(const ArmPosture& posture) const;
  // The person's GH centre at a humeral elevation, moved by the girdle rhythm, in the
  // shoulder chain's frame 0 (x lateral, y anterior, z up), where the rest is (clavicle, 0, 0)
  // with the design's clavicle.
  Eigen::Vector3d PersonGhCentre(double elevation) const;
  // Over the humerus directions of the planes of elevation `planes` and the elevations
  // `elevations` (any axial rotation: the set is one of directions), exact: the cosine to
  // axis 1 takes every value between its extremes on the range, which lie at its corners,
  // on its edges' stationary points or at +-axis 1 itself.
  SingularSetApproach NearestSingularDirection(const std::array<double, 2>& planes, const std::array<double, 2>& elevations) const;
  const ArmDimensions& dims() const { return dims_; }

 private:
  // Out of line: the shoulder's postures, which leave the hand at its zero, keep Follow's
  // code as it was before the wrist.
  [[gnu::noinline]] void FollowWrist(const ArmPosture& a, PostureFollow& f) const;
  ArmDimensions dims_;
  ShoulderChain girdle_;
  GhJointSolver gh_;
  ArmJoints zero_;
  int branch_;
  double folded_twist_;  // row 3's twist folded into [0, 90] deg: the singular cone's half-angle from 90 deg
  ShoulderChain human_;  // the girdle with the person's clavicle
  WristSolver wrist_;
};

}  // namespace rehabopt::exoskeleton
