#include "evaluators/boundary_contour.hpp"

#include <array>

namespace rehabopt {

std::vector<Segment> BoundaryContour(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, int n,
                                     const std::function<bool(const Eigen::Vector2d&)>& inside, int refine) {
  const Eigen::Vector2d cell = (hi - lo) / (n - 1);
  auto node = [&](int i, int j) { return Eigen::Vector2d(lo.x() + i * cell.x(), lo.y() + j * cell.y()); };
  std::vector<char> in(static_cast<std::size_t>(n) * n);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) in[static_cast<std::size_t>(j) * n + i] = inside(node(i, j)) ? 1 : 0;
  }
  auto at = [&](int i, int j) { return in[static_cast<std::size_t>(j) * n + i] != 0; };
  // The crossing between an inside and an outside point, by bisection.
  auto crossing = [&](Eigen::Vector2d p_in, Eigen::Vector2d p_out) {
    for (int k = 0; k < refine; ++k) {
      const Eigen::Vector2d mid = 0.5 * (p_in + p_out);
      (inside(mid) ? p_in : p_out) = mid;
    }
    return Eigen::Vector2d(0.5 * (p_in + p_out));
  };
  std::vector<Segment> out;
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      // Corners counter-clockwise from the lower left; edge e joins corner e and e + 1.
      const std::array<Eigen::Vector2d, 4> c{node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1)};
      const std::array<bool, 4> v{at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)};
      std::vector<int> edges;  // the edges the boundary crosses, in corner order
      for (int e = 0; e < 4; ++e) {
        if (v[e] != v[(e + 1) % 4]) edges.push_back(e);
      }
      if (edges.empty()) continue;
      auto point = [&](int e) {
        const int a = e, b = (e + 1) % 4;
        return v[a] ? crossing(c[a], c[b]) : crossing(c[b], c[a]);
      };
      if (edges.size() == 2) {
        out.push_back({point(edges[0]), point(edges[1])});
        continue;
      }
      // A saddle: corners 0 and 2 agree, 1 and 3 the other way. When the centre is on the
      // side of corners 0 and 2 those two are joined through the cell, and the boundary
      // cuts off corners 1 and 3; otherwise it cuts off corners 0 and 2.
      const bool centre = inside(0.5 * (c[0] + c[2]));
      if (centre == v[0]) {
        out.push_back({point(0), point(1)});  // around corner 1
        out.push_back({point(2), point(3)});  // around corner 3
      } else {
        out.push_back({point(3), point(0)});  // around corner 0
        out.push_back({point(1), point(2)});  // around corner 2
      }
    }
  }
  return out;
}

}  // namespace rehabopt
