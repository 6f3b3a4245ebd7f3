#include "problems/cable_robot/four_cable_lanes.hpp"

#include <stdexcept>

#include "problems/cable_robot/four_cable_math.hpp"
#include "problems/cable_robot/tension.hpp"
#include "problems/common/avx2_clone.hpp"
#include "problems/common/fast_sincos.hpp"

namespace rehabopt::cable_robot {

FourCableLanes::FourCableLanes(const CableRobotModel& m) {
  if (m.num_cables() != 4) {
    throw std::invalid_argument("FourCableLanes: the model has " + std::to_string(m.num_cables()) + " cables, not 4");
  }
  for (int i = 0; i < 8; ++i) attachments_[i] = m.attachments.data()[i], anchors_[i] = m.anchors.data()[i];
  const auto edges = m.hull_lines.cols();  // 3 or 4 for 4 anchors
  for (int k = 0; k < 4; ++k) {
    for (int j = 0; j < 3; ++j) edges_[3 * k + j] = k < edges ? m.hull_lines(j, k) : (j == 2 ? -1.0 : 0.0);  // 0 > -1
  }
  for (int i = 0; i < 4; ++i) home_positive_[i] = m.home_side[i] > 0;
  const auto range = FeasibleTensionRange(m);
  for (int i = 0; i < 4; ++i) lo_[i] = range.first[i], hi_[i] = range.second[i];
}

REHABOPT_AVX2_CLONE
void FourCableLanes::Test(const Lanes& x, const Lanes& y, const Lanes& theta,
                          const std::vector<Eigen::Vector3d>& wrenches, Verdicts& v) const {
  // Local copies: the outputs cannot alias them, so the loops vectorise.
  double b[8], a[8], e[12];
  bool home[4];
  for (int i = 0; i < 8; ++i) b[i] = attachments_[i], a[i] = anchors_[i];
  for (int i = 0; i < 12; ++i) e[i] = edges_[i];
  for (int i = 0; i < 4; ++i) home[i] = home_positive_[i];
  double s[12][kLanes], n[4][kLanes];  // S and its null vector, point by point
  for (int l = 0; l < kLanes; ++l) {
    bool inside = true, cables = true, paper = true;
    double sl[12], nl[4], sn, cs;
    FastSinCos(theta[l], sn, cs);
    for (int i = 0; i < 4; ++i) {
      double rx, ry, px, py, lx, ly, len, ux, uy, moment;
      formulas::Attachment(cs, sn, b[2 * i], b[2 * i + 1], x[l], y[l], rx, ry, px, py);
      for (int k = 0; k < 4; ++k) inside &= formulas::InsideEdge(e[3 * k], e[3 * k + 1], e[3 * k + 2], px, py);
      cables &= formulas::Cable(a[2 * i], a[2 * i + 1], px, py, rx, ry, lx, ly, len, ux, uy, moment);
      paper &= formulas::SameSideAsHome(moment, home[i]);
      sl[3 * i] = ux, sl[3 * i + 1] = uy, sl[3 * i + 2] = moment;
    }
    formulas::NullVector(sl, nl);
    for (int j = 0; j < 12; ++j) s[j][l] = sl[j];
    for (int j = 0; j < 4; ++j) n[j][l] = nl[j];
    v.placed[l] = inside & cables;
    v.paper[l] = paper;
    v.closure[l] = formulas::Closure(nl);
    v.feasible[l] = 1;
  }
  for (const Eigen::Vector3d& w3 : wrenches) {
    const double w[3] = {w3.x(), w3.y(), w3.z()}, lo[4] = {lo_[0], lo_[1], lo_[2], lo_[3]},
                 hi[4] = {hi_[0], hi_[1], hi_[2], hi_[3]};
    for (int l = 0; l < kLanes; ++l) {
      double sl[12], nl[4];
      for (int j = 0; j < 12; ++j) sl[j] = s[j][l];
      for (int j = 0; j < 4; ++j) nl[j] = n[j][l];
      v.feasible[l] &= formulas::Feasible(sl, nl, w, lo, hi);
    }
  }
}

}  // namespace rehabopt::cable_robot
