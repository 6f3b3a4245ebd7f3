#pragma once
// Quintic polynomial interpolation (paper 000, Eqs. 19-20): one segment from (q0, v0, a0)
// to (q1, v1, a1) in time T, and piecewise paths through via points with continuous
// position, velocity and acceleration.
#include <array>
#include <vector>

namespace rehabopt {

struct QuinticState {
  double position = 0.0, velocity = 0.0, acceleration = 0.0;
};

class QuinticSegment {
 public:
  // Eq. 20's coefficients; T > 0.
  QuinticSegment(QuinticState start, QuinticState end, double duration);
  QuinticState At(double t) const;  // t in [0, duration], clamped
  double duration() const { return duration_; }
  const std::array<double, 6>& coefficients() const { return c_; }

 private:
  std::array<double, 6> c_;
  double duration_;
};

// A path through knots at increasing times. Velocities at interior knots, when not
// given, are the mean of the neighbouring chords' slopes (0 where the path turns back);
// accelerations there are 0. Throws std::invalid_argument for non-increasing times.
class QuinticPath {
 public:
  QuinticPath(std::vector<double> times, std::vector<double> positions, double start_velocity = 0.0,
              double end_velocity = 0.0, double start_acceleration = 0.0, double end_acceleration = 0.0);
  QuinticState At(double t) const;
  double start_time() const { return times_.front(); }
  double end_time() const { return times_.back(); }

 private:
  std::vector<double> times_;
  std::vector<QuinticSegment> segments_;
};

}  // namespace rehabopt
