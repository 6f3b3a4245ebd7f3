#pragma once
// Which postures the mechanism can move to from the hanging arm through postures it follows
// (issue 31). A posture the follower solves on the assembly branch may still lie beyond a
// band that every motion from home must cross -- the GH joint's dead cone and the singular
// band around it, a stop, a stroke -- and then no wearer gets there. The followed postures
// are marked on a grid over the target ranges; those joined to the hanging arm by steps
// between neighbouring followed nodes (a flood fill) are the ones the mechanism reaches,
// and a posture reaches when a corner of its grid cell does.
#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "problems/exoskeleton/arm_follower.hpp"

namespace rehabopt::exoskeleton {

// The grid: each of ArmPosture's four angles over its range [lower, upper] at nodes no
// farther apart than `step`, both ends nodes (one node where the range is one value).
// elbow_node set: the elbow is one node at that angle instead of its range -- when no
// limit that counts couples it to the shoulder (the manipulability unchecked), the
// followed set is the shoulder's times the elbow's interval, and its connection is the
// shoulder's.
struct PostureGrid {
  std::array<std::array<double, 2>, 4> ranges{};  // rad, ArmPosture's order
  double step = 0;                                // rad, > 0
  std::optional<double> elbow_node;               // rad; none: the elbow's range is gridded too

  std::array<long long, 4> Nodes() const;
  double NodeCount() const;  // a double: a tiny step must not wrap
};

class ConnectedPostures {
 public:
  // followed(posture) for each node, called from several threads at once; the nodes are
  // marked in chunks (the Monte-Carlo engine's, so an interrupt or MPI ranks split them).
  ConnectedPostures(const PostureGrid& grid, const std::function<bool(const ArmPosture&)>& followed);

  // True when some corner of the grid cell of `a` (clamped into the ranges) is joined to
  // the hanging arm (ArmPosture{} clamped into the ranges, at its nearest node).
  bool Reaches(const ArmPosture& a) const;

  long long nodes() const { return static_cast<long long>(state_.size()); }
  long long followed_nodes() const { return followed_; }
  long long connected_nodes() const { return connected_; }

 private:
  long long Index(const std::array<long long, 4>& i) const;
  ArmPosture NodePosture(const std::array<long long, 4>& i) const;

  PostureGrid grid_;
  std::array<long long, 4> n_{};
  std::array<double, 4> lower_{}, spacing_{};
  std::vector<std::uint8_t> state_;  // kFollowed | kConnected per node
  long long followed_ = 0, connected_ = 0;
};

}  // namespace rehabopt::exoskeleton
