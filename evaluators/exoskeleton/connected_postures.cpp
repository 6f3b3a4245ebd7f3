#include "evaluators/exoskeleton/connected_postures.hpp"

#include <algorithm>
#include <cmath>
#include <deque>

#include "evaluators/monte_carlo.hpp"

namespace rehabopt::exoskeleton {
namespace {
constexpr std::uint8_t kFollowed = 1, kConnected = 2;

// The nodes of one chunk of the Monte-Carlo engine's, marked followed or not.
struct ChunkMarks {
  std::array<std::uint8_t, kMonteCarloChunk> followed;
};

double AxisNodes(const std::array<double, 2>& range, double step) {
  const double width = range[1] - range[0];
  return width > 0 ? std::ceil(width / step - 1e-9) + 1 : 1;  // 90 deg / 5 deg in radians is 18.000000000000004
}
}  // namespace

std::array<long long, 4> PostureGrid::Nodes() const {
  std::array<long long, 4> n{};
  for (int k = 0; k < 4; ++k) n[k] = static_cast<long long>(AxisNodes(ranges[k], step));
  if (elbow_node) n[3] = 1;
  return n;
}

double PostureGrid::NodeCount() const {
  double count = elbow_node ? 1 : AxisNodes(ranges[3], step);
  for (int k = 0; k < 3; ++k) count *= AxisNodes(ranges[k], step);
  return count;
}

ConnectedPostures::ConnectedPostures(const PostureGrid& grid, const std::function<bool(const ArmPosture&)>& followed)
    : grid_(grid), n_(grid.Nodes()) {
  for (int k = 0; k < 4; ++k) {
    lower_[k] = k == 3 && grid.elbow_node ? *grid.elbow_node : grid.ranges[k][0];
    spacing_[k] = n_[k] > 1 ? (grid.ranges[k][1] - grid.ranges[k][0]) / static_cast<double>(n_[k] - 1) : 0;
  }
  const long long total = n_[0] * n_[1] * n_[2] * n_[3];
  // Node i's indices from its linear index, the plane of elevation fastest.
  auto indices = [&](long long i) {
    std::array<long long, 4> at{};
    for (int k = 0; k < 4; ++k) at[k] = i % n_[k], i /= n_[k];
    return at;
  };
  const std::vector<ChunkMarks> marks =
      ChunkResults<ChunkMarks>(total, 0, 0, [&](long long first, long long last, CounterRng&, ChunkMarks& m) {
        for (long long i = first; i < last; ++i) m.followed[i - first] = followed(NodePosture(indices(i)));
      });
  state_.resize(static_cast<std::size_t>(total));
  for (long long i = 0; i < total; ++i) {
    state_[i] = marks[i / kMonteCarloChunk].followed[i % kMonteCarloChunk] ? kFollowed : 0;
    followed_ += state_[i];
  }
  // The flood from the hanging arm's nearest node, if the mechanism follows it there.
  std::array<long long, 4> home{};
  for (int k = 0; k < 4; ++k) {
    home[k] = n_[k] > 1 ? std::clamp(std::llround((0.0 - lower_[k]) / spacing_[k]), 0LL, n_[k] - 1) : 0;
  }
  const long long start = Index(home);
  if (!(state_[start] & kFollowed)) return;
  std::deque<long long> queue{start};
  state_[start] |= kConnected;
  while (!queue.empty()) {
    const long long i = queue.front();
    queue.pop_front();
    ++connected_;
    const std::array<long long, 4> at = indices(i);
    long long stride = 1;
    for (int k = 0; k < 4; stride *= n_[k], ++k) {
      for (const int side : {-1, 1}) {
        if ((side < 0 && at[k] == 0) || (side > 0 && at[k] == n_[k] - 1)) continue;
        const long long j = i + side * stride;
        if (state_[j] == kFollowed) state_[j] |= kConnected, queue.push_back(j);
      }
    }
  }
}

long long ConnectedPostures::Index(const std::array<long long, 4>& i) const {
  return i[0] + n_[0] * (i[1] + n_[1] * (i[2] + n_[2] * i[3]));
}

ArmPosture ConnectedPostures::NodePosture(const std::array<long long, 4>& i) const {
  // Both ends exactly: the last node is the upper bound, not lower + (n - 1) spacing.
  auto at = [&](int k) {
    return i[k] == n_[k] - 1 && n_[k] > 1 ? grid_.ranges[k][1] : lower_[k] + static_cast<double>(i[k]) * spacing_[k];
  };
  return {at(0), at(1), at(2), at(3)};
}

bool ConnectedPostures::Reaches(const ArmPosture& a) const {
  const std::array<double, 4> x{a.plane_of_elevation, a.elevation, a.axial_rotation, a.elbow_flexion};
  std::array<long long, 4> corner{};
  int gridded = 0;  // axes with more than one node: the cell has 2^gridded corners
  std::array<int, 4> axis{};
  for (int k = 0; k < 4; ++k) {
    if (n_[k] == 1) continue;
    const double t = std::clamp((x[k] - lower_[k]) / spacing_[k], 0.0, static_cast<double>(n_[k] - 1));
    corner[k] = std::min(static_cast<long long>(t), n_[k] - 2);
    axis[gridded++] = k;
  }
  for (int c = 0; c < (1 << gridded); ++c) {
    std::array<long long, 4> at = corner;
    for (int b = 0; b < gridded; ++b) at[axis[b]] += (c >> b) & 1;
    if (state_[Index(at)] & kConnected) return true;
  }
  return false;
}

}  // namespace rehabopt::exoskeleton
