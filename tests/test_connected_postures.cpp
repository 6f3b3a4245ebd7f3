// ConnectedPostures (evaluators/exoskeleton/connected_postures.cpp) on followed sets whose
// connection to the hanging arm is known by construction: a wall across the elevation with
// and without a gap, a range that excludes the hanging arm, the elbow as one node, and the
// grid's size.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <numbers>
#include <random>

#include "evaluators/exoskeleton/connected_postures.hpp"

namespace rehabopt::exoskeleton {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

PostureGrid Grid(double step) {
  PostureGrid g;
  g.ranges = {{{0, 90 * kDeg}, {0, 180 * kDeg}, {-90 * kDeg, 80 * kDeg}, {-5 * kDeg, 145 * kDeg}}};
  g.step = step;
  g.elbow_node = 0.0;
  return g;
}

// A wall of unfollowed postures at elevations [100, 110] deg, across every plane above
// `gap_below` (deg): below it the wall is open, so the far side is reached around it.
bool Wall(const ArmPosture& a, double gap_below) {
  const bool in_wall = a.elevation >= 100 * kDeg && a.elevation <= 110 * kDeg;
  return !(in_wall && a.plane_of_elevation >= gap_below * kDeg);
}

TEST(ConnectedPostures, BeyondAClosedWallNothingIsReachedAroundAnOpenOneEverything) {
  std::mt19937_64 random(7);
  std::uniform_real_distribution<double> plane(0, 90 * kDeg), elevation(0, 180 * kDeg), rotation(-90 * kDeg, 80 * kDeg);
  for (const double gap_below : {-1.0, 30.0}) {  // closed: the wall spans every plane; open below 30 deg
    const ConnectedPostures c(Grid(2 * kDeg), [&](const ArmPosture& a) { return Wall(a, gap_below); });
    EXPECT_EQ(c.nodes(), 46LL * 91 * 86);
    int checked = 0;
    for (int i = 0; i < 20000; ++i) {
      const ArmPosture a{plane(random), elevation(random), rotation(random), 0.3};
      if (!Wall(a, gap_below)) continue;
      ++checked;
      // Near the wall a cell's corner may lie on its other side: 2 deg either side is the
      // grid's own blur, not judged.
      if (std::abs(a.elevation - 105 * kDeg) < 7.01 * kDeg) continue;
      const bool beyond = a.elevation > 105 * kDeg;
      EXPECT_EQ(c.Reaches(a), !beyond || gap_below > 0) << a.plane_of_elevation / kDeg << " " << a.elevation / kDeg;
    }
    EXPECT_GT(checked, 15000);
    // The followed nodes all connect when the wall is open; above it when it is closed, none.
    if (gap_below > 0) {
      EXPECT_EQ(c.connected_nodes(), c.followed_nodes());
    } else {
      EXPECT_EQ(c.connected_nodes(), 46LL * 50 * 86);  // elevations 0 ... 98 deg
    }
  }
}

// The same for any number of threads, and the hanging arm outside the ranges is joined at
// the ranges' nearest node; a hanging arm the design does not follow reaches nothing.
TEST(ConnectedPostures, SameOnAnyThreadCountAndFromTheNearestNodeToHome) {
  auto run = [](int threads, PostureGrid g, auto followed) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
    const ConnectedPostures c(g, followed);
    return std::array<long long, 2>{c.followed_nodes(), c.connected_nodes()};
  };
  auto wall = [](const ArmPosture& a) { return Wall(a, 45); };
  EXPECT_EQ(run(1, Grid(3 * kDeg), wall), run(2, Grid(3 * kDeg), wall));
  PostureGrid high = Grid(5 * kDeg);
  high.ranges[1] = {30 * kDeg, 180 * kDeg};  // starts at 30 deg: the flood starts there
  const ConnectedPostures c(high, [](const ArmPosture& a) { return Wall(a, -1); });
  EXPECT_TRUE(c.Reaches({45 * kDeg, 40 * kDeg, 0, 0}));
  EXPECT_FALSE(c.Reaches({45 * kDeg, 150 * kDeg, 0, 0}));
  const ConnectedPostures none(Grid(5 * kDeg), [](const ArmPosture& a) { return a.elevation > 1 * kDeg; });
  EXPECT_EQ(none.connected_nodes(), 0);
  EXPECT_FALSE(none.Reaches({45 * kDeg, 40 * kDeg, 0, 0}));
}

// The elbow gridded: a wall in the elbow's flexion beyond 100 deg cuts off the postures
// beyond it, one node the elbow is not looked at; the node counts as the grid says.
TEST(ConnectedPostures, TheElbowIsGriddedOnlyWhenAsked) {
  PostureGrid g = Grid(5 * kDeg);
  g.elbow_node.reset();
  EXPECT_EQ(g.Nodes(), (std::array<long long, 4>{19, 37, 35, 31}));
  EXPECT_DOUBLE_EQ(g.NodeCount(), 19.0 * 37 * 35 * 31);
  auto elbow_wall = [](const ArmPosture& a) { return std::abs(a.elbow_flexion - 100 * kDeg) > 6 * kDeg; };
  const ConnectedPostures gridded(g, elbow_wall);
  EXPECT_TRUE(gridded.Reaches({45 * kDeg, 40 * kDeg, 0, 60 * kDeg}));
  EXPECT_FALSE(gridded.Reaches({45 * kDeg, 40 * kDeg, 0, 130 * kDeg}));
  const ConnectedPostures one_node(Grid(5 * kDeg), elbow_wall);
  EXPECT_EQ(one_node.nodes(), 19 * 37 * 35);
  EXPECT_TRUE(one_node.Reaches({45 * kDeg, 40 * kDeg, 0, 130 * kDeg}));
  // Both ends of every range are nodes, however the step divides it.
  PostureGrid odd = Grid(7 * kDeg);
  EXPECT_EQ(odd.Nodes()[0], 14);  // 90 / 7 = 12.9: 13 steps of 6.92 deg
}

}  // namespace
}  // namespace rehabopt::exoskeleton
