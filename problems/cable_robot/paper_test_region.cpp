#include "problems/cable_robot/paper_test_region.hpp"

#include <cmath>

namespace rehabopt::cable_robot {
namespace {

// Keeps the part of a convex polygon where n . p + c >= 0 (Sutherland-Hodgman, one edge).
std::vector<Eigen::Vector2d> Clip(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& n, double c) {
  std::vector<Eigen::Vector2d> out;
  for (std::size_t k = 0; k < poly.size(); ++k) {
    const Eigen::Vector2d& a = poly[k];
    const Eigen::Vector2d& b = poly[(k + 1) % poly.size()];
    const double fa = n.dot(a) + c, fb = n.dot(b) + c;
    if (fa >= 0) out.push_back(a);
    if ((fa >= 0) != (fb >= 0)) out.push_back(a + (b - a) * (fa / (fa - fb)));
  }
  return out;
}

}  // namespace

double ConvexPolygon::Area() const {
  double twice = 0;
  for (std::size_t k = 0; k < vertices.size(); ++k) {
    const Eigen::Vector2d& a = vertices[k];
    const Eigen::Vector2d& b = vertices[(k + 1) % vertices.size()];
    twice += a.x() * b.y() - a.y() * b.x();
  }
  return 0.5 * twice;
}

Eigen::Vector2d ConvexPolygon::Lower() const {
  Eigen::Vector2d lo = Eigen::Vector2d::Constant(INFINITY);
  for (const auto& v : vertices) lo = lo.cwiseMin(v);
  return lo;
}

Eigen::Vector2d ConvexPolygon::Upper() const {
  Eigen::Vector2d hi = Eigen::Vector2d::Constant(-INFINITY);
  for (const auto& v : vertices) hi = hi.cwiseMax(v);
  return hi;
}

ConvexPolygon PaperTestRegion(const CableRobotModel& model, std::span<const double> thetas) {
  // Start from the frame's bounding box: every accepted P has its attachments inside it.
  const Eigen::Vector2d lo = model.hull.rowwise().minCoeff(), hi = model.hull.rowwise().maxCoeff();
  std::vector<Eigen::Vector2d> poly{lo, {hi.x(), lo.y()}, hi, {lo.x(), hi.y()}};
  for (const double theta : thetas) {
    const double c = std::cos(theta), s = std::sin(theta);
    for (int i = 0; i < model.num_cables() && !poly.empty(); ++i) {
      const Eigen::Vector2d b = model.attachments.col(i);
      const Eigen::Vector2d r(c * b.x() - s * b.y(), s * b.x() + c * b.y());  // R r_i
      const Eigen::Vector2d a = model.anchors.col(i);
      // side * (r x (A - P)) >= 0, i.e. side * (r x A - r x P) with r x P = r.x P.y - r.y P.x.
      const double side = model.home_side[i] > 0 ? 1.0 : -1.0;
      poly = Clip(poly, side * Eigen::Vector2d(r.y(), -r.x()), side * (r.x() * a.y() - r.y() * a.x()));
      // Attachment i inside every hull edge: n . (P + r) > c0.
      for (int k = 0; k < model.hull_lines.cols() && !poly.empty(); ++k) {
        const Eigen::Vector2d n = model.hull_lines.col(k).head<2>();
        poly = Clip(poly, n, n.dot(r) - model.hull_lines(2, k));
      }
    }
  }
  if (poly.size() < 3) poly.clear();
  return {poly};
}

}  // namespace rehabopt::cable_robot
