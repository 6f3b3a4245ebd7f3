#include "problems/cable_robot/gait.hpp"

#include <cmath>
#include <numbers>

namespace rehabopt::cable_robot {

GaitState PaperGait(double t) {
  constexpr double pi = std::numbers::pi;
  constexpr double ax = 0.025, ay = 0.025, ath = 5.0 * pi / 180.0;
  const double p1 = pi * t + pi, p2 = 2 * pi * t;
  return {{ax * std::sin(p1), ay * std::sin(p2), ath * std::sin(p2)},
          {ax * pi * std::cos(p1), ay * 2 * pi * std::cos(p2), ath * 2 * pi * std::cos(p2)},
          {-ax * pi * pi * std::sin(p1), -ay * 4 * pi * pi * std::sin(p2), -ath * 4 * pi * pi * std::sin(p2)}};
}

}  // namespace rehabopt::cable_robot
