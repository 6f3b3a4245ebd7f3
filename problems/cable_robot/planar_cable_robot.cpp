#include "problems/cable_robot/planar_cable_robot.hpp"

#include "problems/cable_robot/cable_checks.hpp"
#include "problems/cable_robot/four_cable_math.hpp"
#include "problems/common/fast_sincos.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace rehabopt::cable_robot {

PlanarLayout PlanarLayout::General(int cables) {
  if (cables < kMinCables || cables > kMaxCables) {
    throw std::invalid_argument("cables must be a whole number from " + std::to_string(kMinCables) + " to " +
                                std::to_string(kMaxCables) + ", got " + std::to_string(cables));
  }
  return {false, cables};
}

std::vector<ParameterSpec> PlanarLayout::Parameters() const {
  // A frame of up to 10 m either way; attachments within 2 m of the platform centre.
  std::vector<ParameterSpec> list;
  if (rectangle) {
    list = {{"a", Quantity::kLength, 1e-3, 10.0, "half width of the anchor rectangle (x)"},
            {"b", Quantity::kLength, 1e-3, 10.0, "half depth of the anchor rectangle (y)"},
            {"e", Quantity::kLength, 0.0, 2.0, "half width of the platform attachments (x)"},
            {"f", Quantity::kLength, 0.0, 2.0, "half depth of the platform attachments (y)"}};
  } else {
    for (int i = 1; i <= cables; ++i) {
      const std::string n = std::to_string(i);
      for (const char* axis : {"x", "y"}) {
        list.push_back({"anchor_" + n + "_" + axis, Quantity::kLength, -10.0, 10.0,
                        "frame anchor of cable " + n + ", " + axis + " (frame coordinates)"});
      }
      for (const char* axis : {"x", "y"}) {
        list.push_back({"attachment_" + n + "_" + axis, Quantity::kLength, -2.0, 2.0,
                        "platform attachment of cable " + n + ", " + axis + " (platform coordinates)"});
      }
    }
  }
  list.push_back({"t_min", Quantity::kForce, 0.0, 1e5, "smallest allowed cable tension"});
  list.push_back({"t_max", Quantity::kForce, 0.0, 1e5, "largest allowed cable tension"});
  if (!rectangle) AppendCableTensionLimits(cables, list);
  return list;
}

CableRobotModel PlanarLayout::RobotFrom(std::span<const double> p) const {
  if (rectangle) {
    CheckParameterCount(p, 6, "cable_robot.planar_rectangle");
    return CableRobotModel::Rectangle(p[0], p[1], p[2], p[3], p[4], p[5]);
  }
  CheckParameterCount(p, 6 * static_cast<std::size_t>(cables) + 2, "cable_robot.planar");
  Eigen::Matrix2Xd anchors(2, cables), attachments(2, cables);
  Eigen::VectorXd lower(cables), upper(cables);
  for (int i = 0; i < cables; ++i) {
    anchors.col(i) << p[4 * i], p[4 * i + 1];
    attachments.col(i) << p[4 * i + 2], p[4 * i + 3];
    lower[i] = p[4 * cables + 2 + 2 * i], upper[i] = p[4 * cables + 3 + 2 * i];
  }
  return CableRobotModel::Make(std::move(anchors), std::move(attachments), p[4 * cables], p[4 * cables + 1],
                               std::move(lower), std::move(upper));
}

namespace {
double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }
}  // namespace

// Andrew's monotone chain.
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

CableRobotModel CableRobotModel::Make(Eigen::Matrix2Xd anchors, Eigen::Matrix2Xd attachments, double t_min,
                                      double t_max, Eigen::VectorXd t_lower, Eigen::VectorXd t_upper) {
  const int m = static_cast<int>(anchors.cols());
  if (m < 3) throw std::invalid_argument("a planar cable robot needs at least 3 cables, got " + std::to_string(m));
  if (attachments.cols() != m) {
    throw std::invalid_argument("expected one attachment point per cable (" + std::to_string(m) + "), got " +
                                std::to_string(attachments.cols()));
  }
  CheckCablePoints(anchors, attachments);
  CableTensionLimits(m, t_min, t_max, t_lower, t_upper);
  // A platform whose attachments all coincide is a point: no cable has a moment about it at
  // any pose, so S has rank 2 everywhere.
  if ((attachments.colwise() - attachments.col(0)).cwiseAbs().maxCoeff() < 1e-9) {
    throw std::invalid_argument("the attachments coincide: the cables cannot turn the platform at any pose (the "
                                "structure matrix has rank 2 everywhere)");
  }
  CableRobotModel model;
  model.hull = ConvexHull(anchors);
  if (model.hull.cols() < 3) throw std::invalid_argument("the anchors are collinear: the frame encloses no area");
  // Edge a -> b: (b - a) x (p - a) > 0  <=>  -e_y p_x + e_x p_y > e_x a_y - e_y a_x.
  const auto nh = model.hull.cols();
  model.hull_lines.resize(3, nh);
  for (Eigen::Index k = 0; k < nh; ++k) {
    const Eigen::Vector2d a = model.hull.col(k), e = model.hull.col((k + 1) % nh) - a;
    model.hull_lines.col(k) << -e.y(), e.x(), e.x() * a.y() - e.y() * a.x();
  }
  model.anchors = std::move(anchors);
  model.attachments = std::move(attachments);
  model.t_min = t_min;
  model.t_max = t_max;
  model.t_lower = std::move(t_lower);
  model.t_upper = std::move(t_upper);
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

namespace {
// Eq. 3: the attachment points at the pose (r_i = R P_i^B and P_i). Raw column-major
// pointers, hoisted: the compiler cannot see that the outputs do not alias the model.
void PlatformPoints(const CableRobotModel& model, CableRobotData& d, const Eigen::Vector3d& pose) {
  double s, c;
  FastSinCos(pose.z(), s, c);  // within 1e-15 of libm, tested
  const double* __restrict b = model.attachments.data();
  double* __restrict r = d.r.data();
  double* __restrict p = d.p.data();
  for (Eigen::Index i = 0, n = model.attachments.cols(); i < n; ++i) {
    formulas::Attachment(c, s, b[2 * i], b[2 * i + 1], pose.x(), pose.y(), r[2 * i], r[2 * i + 1], p[2 * i], p[2 * i + 1]);
  }
}

// Eq. 4 and the structure matrix from the attachment points; false for a zero-length cable.
bool Cables(const CableRobotModel& model, CableRobotData& d) {
  const double* __restrict a = model.anchors.data();
  const double* __restrict p = d.p.data();
  const double* __restrict r = d.r.data();
  double* __restrict cable = d.cable.data();
  double* __restrict length = d.length.data();
  double* __restrict u = d.u.data();
  double* __restrict st = d.structure.data();
  bool ok = true;
  for (Eigen::Index i = 0, n = model.anchors.cols(); i < n; ++i) {
    ok &= formulas::Cable(a[2 * i], a[2 * i + 1], p[2 * i], p[2 * i + 1], r[2 * i], r[2 * i + 1], cable[2 * i],
                          cable[2 * i + 1], length[i], u[2 * i], u[2 * i + 1], st[3 * i + 2]);
    st[3 * i] = u[2 * i], st[3 * i + 1] = u[2 * i + 1];
  }
  return ok;
}
}  // namespace

// Cable by cable in plain doubles: the hot path of every workspace.
bool InverseKinematics(const CableRobotModel& model, CableRobotData& d, const Eigen::Vector3d& pose) {
  PlatformPoints(model, d, pose);
  return Cables(model, d);
}

bool PlacePlatform(const CableRobotModel& model, CableRobotData& d, const Eigen::Vector3d& pose) {
  PlatformPoints(model, d, pose);
  return InsideFrame(model, d) && Cables(model, d);
}

bool InsideFrame(const CableRobotModel& model, const CableRobotData& d) {
  const double* __restrict line = model.hull_lines.data();
  const double* __restrict p = d.p.data();
  const Eigen::Index points = d.p.cols();
  bool inside = true;  // no early exit: a branch per test costs more than the tests
  for (Eigen::Index k = 0, n = model.hull_lines.cols(); k < n; ++k) {
    for (Eigen::Index i = 0; i < points; ++i) {
      inside &= formulas::InsideEdge(line[3 * k], line[3 * k + 1], line[3 * k + 2], p[2 * i], p[2 * i + 1]);
    }
  }
  return inside;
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
    if (!formulas::SameSideAsHome(d.structure(2, i), model.home_side[i] > 0)) return false;
  }
  return true;
}

}  // namespace rehabopt::cable_robot
