#include "problems/cable_robot/spatial_interference.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "problems/cable_robot/planar_cable_robot.hpp"
#include "problems/common/capsule.hpp"
#include "problems/common/convex_clip.hpp"

namespace rehabopt::cable_robot {

void SpatialInterferenceModel::Check() const {
  if (!(cable_diameter > 0) || !std::isfinite(cable_diameter)) {
    throw std::invalid_argument("cable_diameter must be > 0, got " + std::to_string(cable_diameter * 1e3) + " mm");
  }
  for (std::size_t k = 0; k < obstacles.size(); ++k) {
    const SpatialObstacle& o = obstacles[k];
    const std::string which = "obstacle " + std::to_string(k + 1);
    if (o.points.empty() || o.points.size() == 3) {
      throw std::invalid_argument(which + " has " + std::to_string(o.points.size()) +
                                  " points: one (a sphere), two (a capsule) or four and more (a convex solid)");
    }
    for (const Eigen::Vector3d& p : o.points) {
      if (!p.allFinite()) throw std::invalid_argument(which + " has a coordinate that is not finite");
    }
    if (!std::isfinite(o.radius) || o.radius < 0 || (o.points.size() <= 2 && o.radius == 0)) {
      throw std::invalid_argument(which + ": radius must be " + (o.points.size() <= 2 ? "> 0" : ">= 0") + ", got " +
                                  std::to_string(o.radius * 1e3) + " mm");
    }
    if (o.points.size() >= 4) {
      Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(o.points.size()));
      for (std::size_t i = 0; i < o.points.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = o.points[i];
      if (ConvexHullPlanes(m).cols() == 0) throw std::invalid_argument(which + "'s points lie in one plane: a solid has volume");
    }
  }
}

Eigen::Matrix4Xd ConvexHullPlanes(const Eigen::Matrix3Xd& points) {
  const Eigen::Index n = points.cols();
  const double extent = n > 0 ? (points.rowwise().maxCoeff() - points.rowwise().minCoeff()).norm() : 0.0;
  const double tol = 1e-9 * std::max(extent, 1e-300);
  std::vector<Eigen::Vector4d> planes;
  // Every plane through three points with all points on its inner side is a face's (at most
  // C(12, 3) = 220 triples for the largest robot, once per robot).
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = i + 1; j < n; ++j) {
      for (Eigen::Index k = j + 1; k < n; ++k) {
        Eigen::Vector3d normal = (points.col(j) - points.col(i)).cross(points.col(k) - points.col(i));
        if (!(normal.norm() > tol * extent)) continue;  // collinear
        normal.normalize();
        const Eigen::VectorXd side = normal.transpose() * points - Eigen::RowVectorXd::Constant(n, normal.dot(points.col(i)));
        if (side.minCoeff() < -tol) normal = -normal;
        if ((normal.transpose() * points).minCoeff() - normal.dot(points.col(i)) < -tol) continue;  // points on both sides
        const Eigen::Vector4d plane(normal.x(), normal.y(), normal.z(), normal.dot(points.col(i)));
        const bool seen = std::any_of(planes.begin(), planes.end(),
                                      [&](const Eigen::Vector4d& q) { return (q - plane).cwiseAbs().maxCoeff() <= tol; });
        if (!seen) planes.push_back(plane);
      }
    }
  }
  // One plane holding every point: flat, no body.
  for (const Eigen::Vector4d& q : planes) {
    if ((q.head<3>().transpose() * points).maxCoeff() - q[3] <= tol) return {};
  }
  Eigen::Matrix4Xd out(4, static_cast<Eigen::Index>(planes.size()));
  for (std::size_t f = 0; f < planes.size(); ++f) out.col(static_cast<Eigen::Index>(f)) = planes[f];
  return out;
}

SpatialInterferenceChecker::SpatialInterferenceChecker(const SpatialCableRobot& robot, SpatialInterferenceModel model)
    : anchors_(robot.anchors), attachments_(robot.attachments), model_(std::move(model)) {
  model_.Check();
  body_planes_ = ConvexHullPlanes(attachments_);
  centroid_ = attachments_.rowwise().mean();
  bounding_radius_ = (attachments_.colwise() - centroid_).colwise().norm().maxCoeff();
  for (const SpatialObstacle& o : model_.obstacles) {
    solids_.push_back(o.points.size() >= 4 ? std::optional<ConvexSolid>(ConvexSolid(o.points)) : std::nullopt);
  }
  if (body_planes_.cols() > 0) body_.emplace(attachments_);
}

SpatialInterference SpatialInterferenceChecker::At(const Eigen::Vector3d& position, const Eigen::Matrix3d& rotation,
                                                   double threshold, InterferingParts* parts) const {
  constexpr double kThrough = 1e-9;  // m inside the body: not the round-off of a cable that leaves along a face
  SpatialInterference out;
  const int m = static_cast<int>(anchors_.cols());
  const double diameter = model_.cable_diameter;
  const Eigen::Matrix3Xd p = (rotation * attachments_).colwise() + position;  // the attachments in the frame
  if (parts) {
    parts->cables.assign(m, 0), parts->obstacles.assign(model_.obstacles.size(), 0);
    parts->platform = false;
  }
  // A clearance of a pair; `cable` and `obstacle` name its parts for `parts` (-1: none; an
  // obstacle's pair with no cable is the platform's).
  auto consider = [&](double clearance, bool& flag, int cable, int other_cable, int obstacle) {
    out.clearance = std::min(out.clearance, clearance);
    flag = flag || clearance < threshold;
    if (parts && clearance < threshold) {
      if (cable >= 0) parts->cables[cable] = 1;
      if (other_cable >= 0) parts->cables[other_cable] = 1;
      if (obstacle >= 0) parts->obstacles[obstacle] = 1;
      if (obstacle >= 0 && cable < 0) parts->platform = true;
    }
  };
  for (int i = 0; i < m; ++i) {
    for (int j = i + 1; j < m; ++j) {
      consider(SegmentDistance(p.col(i), anchors_.col(i), p.col(j), anchors_.col(j)) - diameter, out.cables, i, j, -1);
    }
  }
  if (body_planes_.cols() > 0) {
    for (int i = 0; i < m; ++i) {  // in the platform's frame: R^T (A - x) for the anchor
      const Eigen::Vector3d anchor = rotation.transpose() * (anchors_.col(i) - position);
      const double inside = LengthInsideConvex<3>(body_planes_, Eigen::Vector3d(attachments_.col(i)), Eigen::Vector3d(anchor - attachments_.col(i)));
      if (inside > out.penetration) out.penetration = inside, out.penetrating = i;
      if (parts && inside > kThrough) parts->cables[i] = 1, parts->platform = true;
    }
    out.cable_platform = out.penetration > kThrough;
  }
  const Eigen::Vector3d centre = rotation * centroid_ + position;
  for (std::size_t k = 0; k < model_.obstacles.size(); ++k) {
    const SpatialObstacle& o = model_.obstacles[k];
    const int obstacle = static_cast<int>(k);
    const Eigen::Vector3d& a = o.points.front();
    const Eigen::Vector3d& b = o.points.back();
    // A solid's distance is worked out only as far as it could matter: below the least
    // clearance so far or the threshold, plus the radii (the same result).
    auto distance = [&](const Eigen::Vector3d& x, const Eigen::Vector3d& y, double radii) {
      return solids_[k] ? solids_[k]->DistanceTo(x, y, std::max(out.clearance, threshold) + radii)
                        : SegmentDistance(x, y, a, b);
    };
    for (int i = 0; i < m; ++i) {
      const double radii = o.radius + 0.5 * diameter;
      consider(distance(p.col(i), anchors_.col(i), radii) - radii, out.obstacle, i, -1, obstacle);
    }
    if (o.cables_only) continue;
    // The platform: its bounding sphere's clearance is no more than the body's, so the body's
    // exact distance is needed only when the sphere's could lower the least clearance or fall
    // below the threshold.
    const double sphere = distance(centre, centre, o.radius + bounding_radius_) - o.radius - bounding_radius_;
    if (!body_ || !(sphere < std::max(out.clearance, threshold))) {
      if (!body_) consider(sphere, out.obstacle, -1, -1, obstacle);
      continue;
    }
    // In the platform's frame: the obstacle's core (or a solid's edges) against the body, and
    // the body's edges against a solid.
    auto local = [&](const Eigen::Vector3d& x) { return Eigen::Vector3d(rotation.transpose() * (x - position)); };
    const double matters = std::max(out.clearance, threshold) + o.radius;  // a gap at least this changes nothing
    double gap = INFINITY;
    if (!solids_[k]) {
      gap = body_->DistanceTo(local(a), local(b), matters);
    } else {
      const ConvexSolid& s = *solids_[k];
      for (const auto& [i, j] : s.edges) {
        gap = std::min(gap, body_->DistanceTo(local(s.points.col(i)), local(s.points.col(j)), std::min(gap, matters)));
      }
      for (const auto& [i, j] : body_->edges) {
        if (gap == 0) break;
        gap = std::min(gap, s.DistanceTo(rotation * body_->points.col(i) + position,
                                         rotation * body_->points.col(j) + position, std::min(gap, matters)));
      }
    }
    consider(gap - o.radius, out.obstacle, -1, -1, obstacle);
  }
  return out;
}

std::vector<std::pair<int, int>> HullEdges(const Eigen::Matrix3Xd& points, const Eigen::Matrix4Xd& planes) {
  const int m = static_cast<int>(points.cols());
  const double extent = (points.rowwise().maxCoeff() - points.rowwise().minCoeff()).norm();
  const double tol = 1e-9 * std::max(extent, 1e-300);
  const Eigen::Vector3d centroid = points.rowwise().mean();
  std::vector<std::pair<int, int>> edges;
  if (planes.cols() > 0) {  // an edge of the hull lies on two of its faces
    for (int i = 0; i < m; ++i) {
      for (int j = i + 1; j < m; ++j) {
        int faces = 0;
        for (Eigen::Index f = 0; f < planes.cols(); ++f) {
          const Eigen::Vector3d n = planes.col(f).head<3>();
          const double c = planes(3, f);
          faces += std::abs(n.dot(points.col(i)) - c) <= tol && std::abs(n.dot(points.col(j)) - c) <= tol;
        }
        if (faces >= 2) edges.emplace_back(i, j);
      }
    }
    return edges;
  }
  // Flat: the outline in its plane, the attachments in turn around their centroid (those
  // inside the outline are left out by the planar hull).
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  for (int j = 1; j < m && normal.norm() <= tol * extent; ++j) {
    for (int k = j + 1; k < m && normal.norm() <= tol * extent; ++k) {
      normal = (points.col(j) - points.col(0)).cross(points.col(k) - points.col(0));
    }
  }
  if (!(normal.norm() > tol * extent)) {  // collinear: the segment between the farthest two
    int a = 0, b = 0;
    for (int i = 0; i < m; ++i) {
      for (int j = i + 1; j < m; ++j) {
        if ((points.col(i) - points.col(j)).norm() > (points.col(a) - points.col(b)).norm()) a = i, b = j;
      }
    }
    if (a != b) edges.emplace_back(a, b);
    return edges;
  }
  const Eigen::Vector3d e1 = (points.col(1) - points.col(0)).normalized(), e2 = normal.normalized().cross(e1);
  Eigen::Matrix2Xd flat(2, m);
  for (int i = 0; i < m; ++i) {
    const Eigen::Vector3d r = points.col(i) - centroid;
    flat.col(i) << r.dot(e1), r.dot(e2);
  }
  const Eigen::Matrix2Xd hull = ConvexHull(flat);
  std::vector<int> order;
  for (Eigen::Index h = 0; h < hull.cols(); ++h) {
    for (int i = 0; i < m; ++i) {
      if ((flat.col(i) - hull.col(h)).norm() <= tol) {
        order.push_back(i);
        break;
      }
    }
  }
  for (std::size_t k = 0; k < order.size(); ++k) edges.emplace_back(order[k], order[(k + 1) % order.size()]);
  return edges;
}

std::vector<std::pair<int, int>> SpatialInterferenceChecker::BodyEdges() const { return HullEdges(attachments_, body_planes_); }

namespace {
Eigen::Matrix3Xd Columns(const std::vector<Eigen::Vector3d>& corners) {
  Eigen::Matrix3Xd m(3, static_cast<Eigen::Index>(corners.size()));
  for (std::size_t i = 0; i < corners.size(); ++i) m.col(static_cast<Eigen::Index>(i)) = corners[i];
  return m;
}
}  // namespace

ConvexSolid::ConvexSolid(const std::vector<Eigen::Vector3d>& corners) : ConvexSolid(Columns(corners)) {}

ConvexSolid::ConvexSolid(const Eigen::Matrix3Xd& corners)
    : points(corners), lo(corners.rowwise().minCoeff()), hi(corners.rowwise().maxCoeff()) {
  planes = ConvexHullPlanes(points);
  edges = HullEdges(points, planes);
  const double extent = (hi - lo).norm();
  for (Eigen::Index f = 0; f < planes.cols(); ++f) {
    // The face's points in turn around their centroid.
    const Eigen::Vector3d n = planes.col(f).head<3>();
    std::vector<Eigen::Vector3d> face;
    for (Eigen::Index i = 0; i < points.cols(); ++i) {
      if (std::abs(n.dot(points.col(i)) - planes(3, f)) <= 1e-9 * extent) face.push_back(points.col(i));
    }
    Eigen::Vector3d mid = Eigen::Vector3d::Zero();
    for (const Eigen::Vector3d& q : face) mid += q / static_cast<double>(face.size());
    const Eigen::Vector3d far = *std::max_element(face.begin(), face.end(), [&](const auto& x, const auto& y) {
      return (x - mid).squaredNorm() < (y - mid).squaredNorm();
    });
    const Eigen::Vector3d e1 = (far - mid).normalized(), e2 = n.cross(e1);
    std::sort(face.begin(), face.end(), [&](const Eigen::Vector3d& x, const Eigen::Vector3d& y) {
      return std::atan2((x - mid).dot(e2), (x - mid).dot(e1)) < std::atan2((y - mid).dot(e2), (y - mid).dot(e1));
    });
    faces.push_back(std::move(face));
  }
}

double ConvexSolid::DistanceTo(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double bound) const {
  const Eigen::Vector3d gap = (lo - a.cwiseMax(b)).cwiseMax(a.cwiseMin(b) - hi).cwiseMax(0.0);
  if (gap.squaredNorm() >= bound * bound) return gap.norm();  // no nearer than the boxes
  if (LengthInsideConvex<3>(planes, a, Eigen::Vector3d(b - a)) > 0) return 0;
  double d = INFINITY;
  bool inside_a = true, inside_b = true;
  for (Eigen::Index f = 0; f < planes.cols(); ++f) {
    const Eigen::Vector3d n = planes.col(f).head<3>();
    const double ha = n.dot(a) - planes(3, f), hb = n.dot(b) - planes(3, f);  // > 0: the inner side
    inside_a = inside_a && ha >= 0, inside_b = inside_b && hb >= 0;
    if (ha >= 0 && hb >= 0) continue;  // the face is behind both ends: not the nearest
    const std::vector<Eigen::Vector3d>& loop = faces[static_cast<std::size_t>(f)];
    // An end above the face (its projection inside the polygon: on one side of every edge).
    for (const auto& [p, h] : {std::pair<const Eigen::Vector3d&, double>(a, ha), {b, hb}}) {
      if (h >= 0) continue;
      int left = 0, right = 0;
      for (std::size_t k = 0; k < loop.size(); ++k) {
        const double side = (loop[(k + 1) % loop.size()] - loop[k]).cross(p - loop[k]).dot(n);
        left += side > 0, right += side < 0;
      }
      if (left == 0 || right == 0) d = std::min(d, -h);
    }
    for (std::size_t k = 0; k < loop.size(); ++k) d = std::min(d, SegmentDistance(a, b, loop[k], loop[(k + 1) % loop.size()]));
  }
  return inside_a || inside_b ? 0.0 : d;
}

}  // namespace rehabopt::cable_robot
