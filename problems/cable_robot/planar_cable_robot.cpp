#include "problems/cable_robot/planar_cable_robot.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace rehabopt::cable_robot {
namespace {

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

std::string Point(const Eigen::Vector2d& p) {
  return "(" + std::to_string(p.x()) + ", " + std::to_string(p.y()) + ") m";
}

// Andrew's monotone chain; counter-clockwise, no collinear points.
Eigen::Matrix2Xd ConvexHull(const Eigen::Matrix2Xd& pts) {
  std::vector<Eigen::Vector2d> p(pts.cols());
  for (int i = 0; i < pts.cols(); ++i) p[i] = pts.col(i);
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y()); });
  std::vector<Eigen::Vector2d> h(2 * p.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && Cross(h[k - 1] - h[k - 2], p[i] - h[k - 2]) <= 0) --k;
    h[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross(h[k - 1] - h[k - 2], p[i - 1] - h[k - 2]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  Eigen::Matrix2Xd out(2, static_cast<Eigen::Index>(k - 1));
  for (std::size_t i = 0; i + 1 < k; ++i) out.col(static_cast<Eigen::Index>(i)) = h[i];
  return out;
}

}  // namespace

CableRobotModel CableRobotModel::Make(Eigen::Matrix2Xd anchors, Eigen::Matrix2Xd attachments, double t_min,
                                      double t_max) {
  const int m = static_cast<int>(anchors.cols());
  if (m < 3) throw std::invalid_argument("a planar cable robot needs at least 3 cables, got " + std::to_string(m));
  if (attachments.cols() != m) {
    throw std::invalid_argument("expected one attachment point per cable (" + std::to_string(m) + "), got " +
                                std::to_string(attachments.cols()));
  }
  if (!anchors.allFinite() || !attachments.allFinite()) throw std::invalid_argument("cable points must be finite numbers");
  if (!(std::isfinite(t_min) && std::isfinite(t_max) && t_min >= 0 && t_min <= t_max && t_max > 0)) {
    throw std::invalid_argument("tension limits must satisfy 0 <= t_min <= t_max, t_max > 0, got t_min = " +
                                std::to_string(t_min) + " N, t_max = " + std::to_string(t_max) + " N");
  }
  for (int i = 0; i < m; ++i) {
    for (int j = i + 1; j < m; ++j) {
      if ((anchors.col(i) - anchors.col(j)).norm() < 1e-9) {
        throw std::invalid_argument("anchors " + std::to_string(i + 1) + " and " + std::to_string(j + 1) +
                                    " coincide at " + Point(anchors.col(i)));
      }
    }
  }
  CableRobotModel model;
  model.hull = ConvexHull(anchors);
  if (model.hull.cols() < 3) throw std::invalid_argument("the anchors are collinear: the frame encloses no area");
  model.anchors = std::move(anchors);
  model.attachments = std::move(attachments);
  model.t_min = t_min;
  model.t_max = t_max;
  CableRobotData home(model);
  if (!InverseKinematics(model, home, Eigen::Vector3d::Zero())) {
    throw std::invalid_argument("a cable has zero length at the home pose (0, 0, 0)");
  }
  model.home_side = home.structure.row(2).transpose().array().sign();
  return model;
}

CableRobotModel CableRobotModel::Rectangle(double a, double b, double e, double f, double t_min, double t_max) {
  if (!(a > 0 && b > 0 && e >= 0 && f >= 0)) {
    throw std::invalid_argument("rectangle sizes must be a > 0, b > 0, e >= 0, f >= 0");
  }
  Eigen::Matrix2Xd anchors(2, 4), attachments(2, 4);
  anchors << -a, a, a, -a, -b, -b, b, b;
  attachments << -e, e, e, -e, -f, -f, f, f;
  return Make(anchors, attachments, t_min, t_max);
}

CableRobotData::CableRobotData(const CableRobotModel& model)
    : r(2, model.num_cables()),
      p(2, model.num_cables()),
      cable(2, model.num_cables()),
      length(model.num_cables()),
      u(2, model.num_cables()),
      structure(3, model.num_cables()) {}

bool InverseKinematics(const CableRobotModel& model, CableRobotData& d, const Eigen::Vector3d& pose) {
  const double c = std::cos(pose.z()), s = std::sin(pose.z());
  Eigen::Matrix2d rot;
  rot << c, -s, s, c;
  d.r.noalias() = rot * model.attachments;
  d.p = d.r.colwise() + pose.head<2>();
  d.cable = model.anchors - d.p;
  d.length = d.cable.colwise().norm().transpose();
  if ((d.length.array() < 1e-12).any()) return false;
  d.u = d.cable.array().rowwise() / d.length.transpose().array();
  d.structure.topRows<2>() = d.u;
  d.structure.row(2) = d.r.row(0).cwiseProduct(d.u.row(1)) - d.r.row(1).cwiseProduct(d.u.row(0));
  return true;
}

bool InsideFrame(const CableRobotModel& model, const CableRobotData& d) {
  const auto n = model.hull.cols();
  for (int i = 0; i < d.p.cols(); ++i) {
    for (Eigen::Index k = 0; k < n; ++k) {
      const Eigen::Vector2d a = model.hull.col(k), b = model.hull.col((k + 1) % n);
      if (Cross(b - a, d.p.col(i) - a) <= 0) return false;
    }
  }
  return true;
}

void CableRates(const CableRobotData& d, const Eigen::Vector3d& twist, const Eigen::Vector3d& acc,
                Eigen::Ref<Eigen::VectorXd> speed, Eigen::Ref<Eigen::VectorXd> acceleration) {
  const double w = twist.z(), e = acc.z();
  for (int i = 0; i < d.r.cols(); ++i) {
    const Eigen::Vector2d r = d.r.col(i), k_x_r(-r.y(), r.x());
    const Eigen::Vector2d pv = twist.head<2>() + w * k_x_r;
    const Eigen::Vector2d pa = acc.head<2>() + e * k_x_r - w * w * r;
    speed[i] = -d.u.col(i).dot(pv);
    acceleration[i] = -d.u.col(i).dot(pa) + (pv.squaredNorm() - speed[i] * speed[i]) / d.length[i];
  }
}

bool PaperControllable(const CableRobotModel& model, const CableRobotData& d) {
  // (A_i - P_i) x (P - P_i) = l_i (r_i x u_i): the side of P is the sign of cable i's moment.
  for (int i = 0; i < d.structure.cols(); ++i) {
    const double side = d.structure(2, i);
    if (side == 0.0 || (side > 0) != (model.home_side[i] > 0)) return false;
  }
  return true;
}

}  // namespace rehabopt::cable_robot
