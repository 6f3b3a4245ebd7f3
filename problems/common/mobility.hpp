#pragma once
// Mobility of spatial multi-loop chains by the Hunt / Gruebler formula (paper 000, Eqs. 1-2):
//   F = sum f_i - d l,  l = n - p + 1  (n joints, p links, d = 6 spatial, 3 planar);
// and Eq. 2 solved for the unknown (passive) degrees of freedom a closed chain needs:
//   F = f_k + f_uk - d l   =>   f_uk = F - f_k + d l.
#include <string>
#include <vector>

namespace rehabopt {

struct MobilityChain {
  std::vector<int> joint_dof;  // f_i of every joint
  int links = 0;               // p, the ground included
  int constraint_dimension = 6;
};

// Independent loops l = n - p + 1; throws std::invalid_argument for a negative count.
int IndependentLoops(const MobilityChain& chain);
// Eq. 1.
int Mobility(const MobilityChain& chain);
// Eq. 2: the passive DOF to add so that a chain with `known_dof` known DOF in `loops`
// loops keeps `mobility` DOF. Throws std::invalid_argument for a negative answer (the
// chain is over-mobile already).
int PassiveDofNeeded(int mobility, int known_dof, int loops, int constraint_dimension = 6);

}  // namespace rehabopt
