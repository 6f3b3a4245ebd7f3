#pragma once
// The boundary of a planar region given by a yes/no test, for plots: marching squares on a
// grid of nodes, each crossing placed by bisection along its cell edge. Unlike the outline
// of random samples it has no notches, and its error is stated: half a cell across the
// boundary between nodes, 2^-refine of an edge along it.
#include <functional>
#include <vector>

#include <Eigen/Core>

namespace rehabopt {

struct Segment {
  Eigen::Vector2d a, b;
};

// Segments of the boundary of {p in [lo, hi]: inside(p)} on an n x n grid of nodes
// (n >= 2). A saddle cell (two opposite corners inside) is resolved by the test at its
// centre. The grid's edge is not a boundary: a region cut by the box ends there.
std::vector<Segment> BoundaryContour(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, int n,
                                     const std::function<bool(const Eigen::Vector2d&)>& inside, int refine = 12);

}  // namespace rehabopt
