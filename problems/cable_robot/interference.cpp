#include "problems/cable_robot/interference.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "problems/common/capsule.hpp"
#include "problems/common/convex_clip.hpp"

namespace rehabopt::cable_robot {
namespace {

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return a.x() * b.y() - a.y() * b.x(); }

// Even-odd crossing test of a point against a simple polygon.
bool InsidePolygon(const Eigen::Vector2d& p, const std::vector<Eigen::Vector2d>& poly) {
  bool inside = false;
  for (std::size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[j];
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < a.x() + (p.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y())) {
      inside = !inside;
    }
  }
  return inside;
}

// Whether the closed segments a-b and c-d share a point (orientation tests; collinear
// overlaps included).
bool SegmentsMeet(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c, const Eigen::Vector2d& d) {
  return PlanarSegmentDistance(a, b, c, d) <= 1e-12 * std::max({1.0, (b - a).norm(), (d - c).norm()});
}

using Box = InterferenceChecker::Box;

Box BoxOf(const Eigen::Vector2d& a, const Eigen::Vector2d& b) { return {a.array().min(b.array()), a.array().max(b.array())}; }

template <typename Points>
Box BoxOf(const Points& points) {
  Box box{points[0].array(), points[0].array()};
  for (const Eigen::Vector2d& p : points) box.lo = box.lo.min(p.array()), box.hi = box.hi.max(p.array());
  return box;
}

// Whether the boxes are more than `margin` apart (with 1 nm to spare: the exact distances are
// rounded, and a skipped pair must not be one that would have set the least clearance).
bool FartherThan(const Box& a, const Box& b, double margin) {
  constexpr double kSpare = 1e-9;
  const Eigen::Array2d gap = (a.lo - b.hi).max(b.lo - a.hi).max(0.0);
  const double reach = margin + kSpare;
  return gap.matrix().squaredNorm() > reach * reach;
}

std::string Point(const Eigen::Vector2d& p) {
  char text[64];
  std::snprintf(text, sizeof text, "(%g, %g) mm", p.x() * 1e3, p.y() * 1e3);
  return text;
}

}  // namespace

void InterferenceModel::Check(int cables) const {
  if (!(cable_diameter > 0) || !std::isfinite(cable_diameter)) {
    throw std::invalid_argument("cable_diameter must be > 0, got " + std::to_string(cable_diameter * 1e3) + " mm");
  }
  if (!layers.empty() && static_cast<int>(layers.size()) != cables) {
    throw std::invalid_argument("cable_layers gives " + std::to_string(layers.size()) + " layers for " +
                                std::to_string(cables) + " cables: give one, or one per cable");
  }
  for (std::size_t k = 0; k < obstacles.size(); ++k) {
    const Obstacle& o = obstacles[k];
    const std::string which = "obstacle " + std::to_string(k + 1);
    if (o.points.empty()) throw std::invalid_argument(which + " has no points");
    for (const Eigen::Vector2d& p : o.points) {
      if (!p.allFinite()) throw std::invalid_argument(which + " has a coordinate that is not finite");
    }
    if (!std::isfinite(o.radius) || o.radius < 0) {
      throw std::invalid_argument(which + ": radius must be >= 0, got " + std::to_string(o.radius * 1e3) + " mm");
    }
    if (o.points.size() <= 2) {
      if (!(o.radius > 0)) {
        throw std::invalid_argument(which + (o.points.size() == 1 ? " is a disc" : " is a capsule") +
                                    " of radius 0: it has no size");
      }
      continue;
    }
    const std::size_t n = o.points.size();
    double area = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d& a = o.points[i];
      const Eigen::Vector2d& b = o.points[(i + 1) % n];
      if (a == b) throw std::invalid_argument(which + " repeats the vertex " + Point(a));
      area += 0.5 * Cross(a, b);
    }
    for (std::size_t i = 0; i < n; ++i) {  // edges that are not neighbours may not meet (a bow tie may have no area)
      for (std::size_t j = i + 2; j < n; ++j) {
        if (i == 0 && j == n - 1) continue;
        if (SegmentsMeet(o.points[i], o.points[i + 1], o.points[j], o.points[(j + 1) % n])) {
          throw std::invalid_argument(which + " is not a simple polygon: its edges " + std::to_string(i + 1) + " and " +
                                      std::to_string(j + 1) + " meet");
        }
      }
    }
    if (!(std::abs(area) > 1e-12)) throw std::invalid_argument(which + " is a polygon of no area");
  }
}

double DistanceToObstacle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const std::vector<Eigen::Vector2d>& o) {
  if (o.size() == 1) return PlanarSegmentDistance(a, b, o[0], o[0]);
  if (o.size() == 2) return PlanarSegmentDistance(a, b, o[0], o[1]);
  if (InsidePolygon(a, o)) return 0;
  double d = INFINITY;
  for (std::size_t i = 0; i < o.size() && d > 0; ++i) d = std::min(d, PlanarSegmentDistance(a, b, o[i], o[(i + 1) % o.size()]));
  return d;
}

InterferenceChecker::InterferenceChecker(const CableRobotModel& robot, InterferenceModel model)
    : anchors_(robot.anchors), attachments_(robot.attachments), model_(std::move(model)) {
  model_.Check(robot.num_cables());
  if (model_.layers.empty()) model_.layers.assign(robot.num_cables(), 0);
  for (const Obstacle& o : model_.obstacles) obstacle_boxes_.push_back(BoxOf(o.points));
  body_ = ConvexHull(robot.attachments);
  if (body_.cols() >= 3) {
    body_lines_.resize(3, body_.cols());
    for (Eigen::Index k = 0; k < body_.cols(); ++k) {
      const Eigen::Vector2d a = body_.col(k), e = body_.col((k + 1) % body_.cols()) - a;
      body_lines_.col(k) << -e.y(), e.x(), e.x() * a.y() - e.y() * a.x();
    }
  }
}

Interference InterferenceChecker::At(const CableRobotData& d, const Eigen::Vector3d& pose, double threshold,
                                      InterferingParts* parts) const {
  constexpr double kThrough = 1e-9;  // m inside the body: not the round-off of a cable that leaves along an edge
  Interference out;
  const int m = static_cast<int>(anchors_.cols());
  const double diameter = model_.cable_diameter;
  if (parts) {
    parts->cables.assign(m, 0), parts->obstacles.assign(model_.obstacles.size(), 0);
    parts->platform = false;
  }
  auto consider = [&](double clearance, Interference::Kind kind, int first, int second) {
    if (clearance < out.clearance) out.clearance = clearance, out.kind = kind, out.first = first, out.second = second;
    bool& flag = kind == Interference::kCables ? out.cables : out.obstacle;
    flag = flag || clearance < threshold;
    if (parts && clearance < threshold) {
      if (first >= 0) parts->cables[first] = 1;
      if (kind == Interference::kCables) parts->cables[second] = 1;
      if (kind != Interference::kCables) parts->obstacles[second] = 1;
      if (kind == Interference::kPlatformObstacle) parts->platform = true;
    }
  };
  // A pair is skipped when its boxes are farther apart than it would need to be to lower
  // the least clearance so far or to fall below the threshold: its clearance is no less.
  auto bound = [&] { return std::max(out.clearance, threshold); };
  auto cable_box = [&](int i) { return BoxOf(d.p.col(i), anchors_.col(i)); };
  // Cables of one layer with each other (two from one attachment point or one post meet
  // there: on one layer they interfere, stacked on two they may).
  for (int i = 0; i < m; ++i) {
    const Box around = cable_box(i);
    for (int j = i + 1; j < m; ++j) {
      if (model_.layers[i] != model_.layers[j]) continue;
      if (FartherThan(around, cable_box(j), bound() + diameter)) continue;
      consider(PlanarSegmentDistance(Eigen::Vector2d(d.p.col(i)), Eigen::Vector2d(anchors_.col(i)),
                               Eigen::Vector2d(d.p.col(j)), Eigen::Vector2d(anchors_.col(j))) - diameter,
               Interference::kCables, i, j);
    }
  }
  // Each cable against the platform's body, in the platform's frame: R^T (A - x) for the anchor.
  const double c = std::cos(pose.z()), s = std::sin(pose.z());
  if (body_lines_.cols() > 0) {
    for (int i = 0; i < m; ++i) {
      const Eigen::Vector2d rel = anchors_.col(i) - pose.head<2>();
      const Eigen::Vector2d anchor(c * rel.x() + s * rel.y(), -s * rel.x() + c * rel.y());
      const Eigen::Vector2d from = attachments_.col(i);
      const double inside = LengthInsideConvex<2>(body_lines_, from, Eigen::Vector2d(anchor - from));
      if (inside > out.penetration) out.penetration = inside, out.penetrating = i;
      if (parts && inside > kThrough) parts->cables[i] = 1, parts->platform = true;
    }
    out.cable_platform = out.penetration > kThrough;
  }
  if (model_.obstacles.empty()) return out;
  // The body in the frame at this pose, as its outline (a point or a segment when the
  // attachments are collinear).
  std::vector<Eigen::Vector2d> body(body_.cols() > 0 ? body_.cols() : 1);
  for (std::size_t k = 0; k < body.size(); ++k) {
    const Eigen::Vector2d b = body_.cols() > 0 ? Eigen::Vector2d(body_.col(k)) : Eigen::Vector2d(attachments_.col(0));
    body[k] = Eigen::Vector2d(c * b.x() - s * b.y(), s * b.x() + c * b.y()) + pose.head<2>();
  }
  const Box body_box = BoxOf(body);
  for (std::size_t k = 0; k < model_.obstacles.size(); ++k) {
    const Obstacle& o = model_.obstacles[k];
    const int obstacle = static_cast<int>(k);
    const Box& around = obstacle_boxes_[k];
    for (int i = 0; i < m; ++i) {
      if (FartherThan(cable_box(i), around, bound() + o.radius + 0.5 * diameter)) continue;
      const double gap = DistanceToObstacle(d.p.col(i), anchors_.col(i), o.points);
      consider(gap - o.radius - 0.5 * diameter, Interference::kCableObstacle, i, obstacle);
    }
    if (FartherThan(body_box, around, bound() + o.radius)) continue;
    double gap = INFINITY;
    for (std::size_t e = 0; e < body.size() && gap > 0; ++e) {
      gap = std::min(gap, DistanceToObstacle(body[e], body[(e + 1) % body.size()], o.points));
    }
    // An obstacle wholly inside the body touches none of its edges.
    if (body.size() >= 3 && InsidePolygon(o.points[0], body)) gap = 0;
    consider(gap - o.radius, Interference::kPlatformObstacle, -1, obstacle);
  }
  return out;
}

const char* InterferenceChecker::KindName(Interference::Kind kind) {
  switch (kind) {
    case Interference::kCables: return "cable_cable";
    case Interference::kCableObstacle: return "cable_obstacle";
    case Interference::kPlatformObstacle: return "platform_obstacle";
    case Interference::kNone: break;
  }
  return "none";
}

}  // namespace rehabopt::cable_robot
