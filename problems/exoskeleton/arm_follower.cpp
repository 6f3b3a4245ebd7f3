#include "problems/exoskeleton/arm_follower.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <numbers>
#include <stdexcept>

#if REHABOPT_HAVE_CERES
#include <ceres/ceres.h>
#endif

namespace rehabopt::exoskeleton {
namespace {
constexpr double kQuarter = std::numbers::pi / 2;

// A D-H row's rotation, Rz(theta) Rx(twist).
Eigen::Matrix3d RowRotation(double theta, double twist) {
  return (Eigen::AngleAxisd(theta, Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(twist, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

Eigen::Matrix3d Frame2(const GhRows& r) { return RowRotation(r.row2_theta, r.row2_twist); }
}  // namespace

GhFrames GhFramesAt(const GhRows& r, const std::array<double, 3>& theta) {
  const Eigen::Matrix3d f2 = Frame2(r);
  const Eigen::Matrix3d f3 = f2 * RowRotation(theta[0], r.row3_twist);
  const Eigen::Matrix3d f4 = f3 * RowRotation(theta[1], -kQuarter);
  const Eigen::Matrix3d f5 = f4 * RowRotation(theta[2], kQuarter);
  return {f2.col(2), f3.col(2), f4.col(2), f5.col(2)};
}

GhSolution FollowHumerus(const GhRows& r, const Eigen::Vector3d& h, const Eigen::Vector3d& e, int branch) {
  GhSolution s;
  const Eigen::Matrix3d f2 = Frame2(r);
  const Eigen::Vector3d z2 = f2.col(2);
  const double sin_t = std::sin(r.row3_twist), cos_t = std::cos(r.row3_twist);
  const double k = z2.dot(h);
  s.reach_margin = sin_t - std::abs(k);
  // Analytically sin t >= |k| at the zero posture; round-off may cross it by an ulp or two.
  const double disc = sin_t * sin_t - k * k;
  if (s.reach_margin < -1e-12 || !(1.0 - k * k > 0.0)) return s;
  const double one_minus = 1.0 - k * k;
  const double a = cos_t / one_minus, b = -a * k;
  const double c = -(branch >= 0 ? 1.0 : -1.0) * std::sqrt(std::max(disc, 0.0)) / one_minus;
  const Eigen::Vector3d z3 = a * z2 + b * h + c * z2.cross(h);
  // Rz(theta) Rx(t) e_z = (sin theta sin t, -cos theta sin t, cos t): theta from the x and y
  // of the next axis in the current frame; likewise for the twists -90 and 90 deg.
  const Eigen::Vector3d v = f2.transpose() * z3;
  s.theta[0] = std::atan2(v.x(), -v.y());
  const Eigen::Matrix3d f3 = f2 * RowRotation(s.theta[0], r.row3_twist);
  const Eigen::Vector3d w = f3.transpose() * h;
  s.theta[1] = std::atan2(-w.x(), w.y());
  const Eigen::Matrix3d f4 = f3 * RowRotation(s.theta[1], -kQuarter);
  const Eigen::Vector3d u = f4.transpose() * e;
  s.theta[2] = std::atan2(u.x(), -u.y());
  s.determinant = z2.dot(z3.cross(h));
  s.ok = true;
  return s;
}

#if REHABOPT_HAVE_CERES
namespace {
struct AxisResiduals {
  const GhRows& rows;
  const Eigen::Vector3d &h, &e;
  bool operator()(const double* x, double* res) const {
    const GhFrames f = GhFramesAt(rows, {x[0], x[1], x[2]});
    for (int i = 0; i < 3; ++i) res[i] = f.humerus[i] - h[i], res[3 + i] = f.elbow_axis[i] - e[i];
    return true;
  }
};
}  // namespace

GhSolution FollowHumerusNumerically(const GhRows& rows, const Eigen::Vector3d& h, const Eigen::Vector3d& e,
                                    const std::array<double, 3>& start) {
  std::array<double, 3> x = start;
  ceres::Problem problem;
  problem.AddResidualBlock(new ceres::NumericDiffCostFunction<AxisResiduals, ceres::CENTRAL, 6, 3>(
                               new AxisResiduals{rows, h, e}),
                           nullptr, x.data());
  ceres::Solver::Options options;
  options.logging_type = ceres::SILENT;
  options.linear_solver_type = ceres::DENSE_QR;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-14;
  options.max_num_iterations = 200;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  GhSolution s;
  for (int i = 0; i < 3; ++i) s.theta[i] = std::remainder(x[i], 2 * std::numbers::pi);
  const GhFrames f = GhFramesAt(rows, s.theta);
  s.determinant = f.axis1.dot(f.axis2.cross(f.humerus));
  s.ok = summary.IsSolutionUsable() && (f.humerus - h).norm() < 1e-9 && (f.elbow_axis - e).norm() < 1e-9;
  return s;
}
#else
GhSolution FollowHumerusNumerically(const GhRows&, const Eigen::Vector3d&, const Eigen::Vector3d&,
                                    const std::array<double, 3>&) {
  throw std::runtime_error("the numeric GH solve needs the Ceres build (-DREHABOPT_WITH_CERES=ON)");
}
#endif

}  // namespace rehabopt::exoskeleton
