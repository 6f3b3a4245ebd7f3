#pragma once
// The pelvis's gait-scale motion in 3-D, for spatial pelvis robots: paper 001's Eq. 12
// (gait.hpp: x = 25 sin(pi t + pi) mm, y = 25 sin(2 pi t) mm, theta = 5 sin(2 pi t) deg
// over a 2 s stride) extended to six coordinates. An assumption, not from the papers: the
// vertical z and the rotations about x and y added at gait's frequencies (the pelvis rises
// and tilts twice per stride, lists once), at the paper's amplitudes by default:
//   x     = A_x sin(w t + pi)       (lateral, once per stride, as Eq. 12)
//   y     = A_y sin(2 w t)          (forward, twice, as Eq. 12)
//   z     = A_z cos(2 w t)          (vertical, twice)
//   roll  = A_roll sin(2 w t)       (about x: tilt, twice)
//   pitch = A_pitch sin(w t)        (about y: list, once)
//   yaw   = A_yaw sin(2 w t)        (about z: Eq. 12's theta)
// with w = 2 pi / period. Angles are spatial_cable_robot.hpp's roll, pitch, yaw.
#include <Eigen/Core>

namespace rehabopt::cable_robot {

struct SpatialGaitState {
  Eigen::Vector3d position, velocity, acceleration;  // m, m/s, m/s^2 (frame)
  Eigen::Vector3d angles;                            // roll, pitch, yaw (rad)
  Eigen::Matrix3d rotation;                          // RollPitchYaw(angles)
  Eigen::Vector3d omega, alpha;                      // angular velocity and acceleration (frame)
};

struct SpatialGait {
  Eigen::Vector3d amplitude;        // A_x, A_y, A_z (m)
  Eigen::Vector3d angle_amplitude;  // A_roll, A_pitch, A_yaw (rad)
  double period = 2.0;              // s, one stride

  SpatialGaitState At(double t) const;
};

// The angular velocity and acceleration (frame) of R = Rz(yaw) Ry(pitch) Rx(roll) for the
// angles' first and second time derivatives.
void AngularRates(const Eigen::Vector3d& angles, const Eigen::Vector3d& rates, const Eigen::Vector3d& accelerations,
                  Eigen::Vector3d& omega, Eigen::Vector3d& alpha);

}  // namespace rehabopt::cable_robot
