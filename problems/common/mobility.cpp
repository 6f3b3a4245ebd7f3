#include "problems/common/mobility.hpp"

#include <numeric>
#include <stdexcept>

namespace rehabopt {

int IndependentLoops(const MobilityChain& c) {
  const int l = static_cast<int>(c.joint_dof.size()) - c.links + 1;
  if (l < 0) throw std::invalid_argument("more links than joints + 1: not a connected chain");
  return l;
}

int Mobility(const MobilityChain& c) {
  return std::accumulate(c.joint_dof.begin(), c.joint_dof.end(), 0) - c.constraint_dimension * IndependentLoops(c);
}

int PassiveDofNeeded(int mobility, int known_dof, int loops, int d) {
  const int f = mobility - known_dof + d * loops;
  if (f < 0) {
    throw std::invalid_argument("the chain has " + std::to_string(-f) + " DOF too many already; no passive joint can help");
  }
  return f;
}

}  // namespace rehabopt
