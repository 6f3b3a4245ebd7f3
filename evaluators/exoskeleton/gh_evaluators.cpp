#include "evaluators/exoskeleton/gh_evaluators.hpp"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "problems/exoskeleton/gh_joint.hpp"

namespace rehabopt::exoskeleton {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr double kPi = std::numbers::pi;

// det J(theta2) = c cos theta2 + s sin theta2 and the derivatives of (c, s) by (alpha, beta).
struct DetWithGradient {
  FlexionDeterminant det;
  Eigen::Vector2d dc;  // d c / d(alpha, beta)
  Eigen::Vector2d ds;
};

DetWithGradient Determinant(std::span<const double> p) {
  const GhOffset o = GhOffsetFrom(p);
  const double ca = std::cos(o.alpha), sa = std::sin(o.alpha);
  const double cb = std::cos(o.beta), sb = std::sin(o.beta);
  const GhJointModel m = GhJointModel::WithOffsetAxis1(o.alpha, o.beta);
  const Eigen::Vector3d a2xa3 = m.axis2.cross(m.axis3);
  const Eigen::Vector3d a2xa2xa3 = m.axis2.cross(a2xa3);
  const Eigen::Vector3d da1_dalpha(sa * cb, -ca * cb, 0.0);
  const Eigen::Vector3d da1_dbeta(ca * sb, sa * sb, -cb);
  return {GhFlexionDeterminant(m),
          {da1_dalpha.dot(a2xa3), da1_dbeta.dot(a2xa3)},
          {da1_dalpha.dot(a2xa2xa3), da1_dbeta.dot(a2xa2xa3)}};
}

Eigen::Vector2d DetGradientAt(const DetWithGradient& d, double t) {
  return d.dc * std::cos(t) + d.ds * std::sin(t);
}

double Sign(double v) { return v < 0 ? -1.0 : 1.0; }

std::string Deg(double rad) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", rad / kDeg);
  return buf;
}

// Both GH evaluators compute values and gradients together: the gradient costs a few
// dot products, so one code path serves Eval and EvalWithGradient.
class GhEvaluator : public Evaluator {
 public:
  using Evaluator::Evaluator;
  bool has_gradient() const override { return true; }

 protected:
  EvalStatus DoEval(std::span<const double> p, std::span<double> out) const final {
    Eigen::MatrixXd unused(num_outputs(), num_parameters());
    return DoEvalWithGradient(p, out, unused);
  }
};

class Manipulability final : public GhEvaluator {
 public:
  explicit Manipulability(const Settings& s)
      : GhEvaluator("manipulability", 2,
                  {{"mu_max", Quantity::kDimensionless,
                    "largest |det J| over all flexion angles, sqrt(sin^2 b + cos^2 a cos^2 b)"},
                   {"min_abs_det", Quantity::kDimensionless,
                    "smallest |det J| over the flexion interval"},
                   {"mean_abs_det", Quantity::kDimensionless,
                    "mean |det J| over the flexion interval"}},
                  ThreadSafety::kFull),
        lo_(s.at("flexion")[0]),
        hi_(s.at("flexion")[1]) {}

 protected:
  EvalStatus DoEvalWithGradient(std::span<const double> p, std::span<double> out,
                                Eigen::Ref<Eigen::MatrixXd> jac) const override {
    const DetWithGradient d = Determinant(p);
    if (d.det.IsIdenticallyZero()) {
      // Axis 1 parallel to axis 2: singular at every flexion angle. All three outputs are
      // truly 0 there (a minimum of each, so 0 is a valid subgradient).
      std::fill(out.begin(), out.end(), 0.0);
      jac.setZero();
      return EvalStatus::Ok();
    }
    const double c = d.det.cos_coeff, s = d.det.sin_coeff, r = d.det.Amplitude();
    const Eigen::Vector2d dr = (c * d.dc + s * d.ds) / r;
    out[0] = r;
    jac.row(0) = dr.transpose();

    const FlexionDeterminantStats stats = AbsDeterminantStats(d.det, lo_, hi_);
    out[1] = stats.min_abs;
    if (stats.min_abs == 0.0) {
      jac.row(1).setZero();
    } else {
      const double t = std::abs(d.det.At(lo_)) <= std::abs(d.det.At(hi_)) ? lo_ : hi_;
      jac.row(1) = (Sign(d.det.At(t)) * DetGradientAt(d, t)).transpose();
    }

    out[2] = stats.mean_abs;
    const double w = hi_ - lo_;
    if (w < 1e-15) {
      jac.row(2) = (Sign(d.det.At(lo_)) * DetGradientAt(d, lo_)).transpose();
    } else {
      // mean = r (G(hi + phi) - G(lo + phi)) / w with G' = |sin|, phi = atan2(c, s).
      const double phi = std::atan2(c, s);
      const Eigen::Vector2d dphi = (s * d.dc - c * d.ds) / (r * r);
      const double g_span = stats.mean_abs * w / r;
      const double dg_dphi = std::abs(std::sin(hi_ + phi)) - std::abs(std::sin(lo_ + phi));
      jac.row(2) = ((dr * g_span + r * dg_dphi * dphi) / w).transpose();
    }
    return EvalStatus::Ok();
  }

 private:
  double lo_, hi_;
};

class SingularFlexionAngle final : public GhEvaluator {
 public:
  explicit SingularFlexionAngle(const Settings& s)
      : GhEvaluator("singular_flexion_angle", 2,
                  {{"angle", Quantity::kAngle, "first flexion angle in the search interval with det J = 0"},
                   {"margin", Quantity::kAngle,
                    "distance of the nearest singular flexion angle from the motion range "
                    "(negative: inside it)"},
                   {"count_in_motion_range", Quantity::kDimensionless,
                    "number of singular flexion angles inside the motion range"}},
                  ThreadSafety::kFull),
        search_lo_(s.at("search")[0]),
        search_hi_(s.at("search")[1]),
        range_lo_(s.at("motion_range")[0]),
        range_hi_(s.at("motion_range")[1]) {}

 protected:
  EvalStatus DoEvalWithGradient(std::span<const double> p, std::span<double> out,
                                Eigen::Ref<Eigen::MatrixXd> jac) const override {
    const DetWithGradient d = Determinant(p);
    if (d.det.IsIdenticallyZero()) {
      return EvalStatus::Failure(
          "singular_flexion_angle: det J vanishes at every flexion angle (axis 1 parallel to axis 2), "
          "so there is no isolated singular angle");
    }
    const double c = d.det.cos_coeff, s = d.det.sin_coeff;
    // Every zero t = atan2(-c, s) + k pi moves with d t = (c ds - s dc) / (c^2 + s^2).
    const Eigen::Vector2d dt = (c * d.ds - s * d.dc) / (c * c + s * s);

    const std::vector<double> found = SingularFlexionAngles(d.det, search_lo_, search_hi_);
    if (found.empty()) {
      return EvalStatus::Failure("singular_flexion_angle: no singular flexion angle in [" + Deg(search_lo_) +
                                 ", " + Deg(search_hi_) + "] deg");
    }
    out[0] = found.front();
    jac.row(0) = dt.transpose();

    // Signed distance of each zero near the range; the nearest decides the margin.
    double margin = INFINITY, dmargin = 0.0;
    for (double z : SingularFlexionAngles(d.det, range_lo_ - kPi, range_hi_ + kPi)) {
      double dist, sign;
      if (z < range_lo_) {
        dist = range_lo_ - z, sign = -1.0;
      } else if (z > range_hi_) {
        dist = z - range_hi_, sign = 1.0;
      } else if (z - range_lo_ < range_hi_ - z) {
        dist = -(z - range_lo_), sign = -1.0;
      } else {
        dist = -(range_hi_ - z), sign = 1.0;
      }
      if (dist < margin) margin = dist, dmargin = sign;
    }
    out[1] = margin;
    jac.row(1) = (dmargin * dt).transpose();

    out[2] = static_cast<double>(SingularFlexionAngles(d.det, range_lo_, range_hi_).size());
    jac.row(2).setZero();
    return EvalStatus::Ok();
  }

 private:
  double search_lo_, search_hi_, range_lo_, range_hi_;
};

}  // namespace

EvaluatorSpec ManipulabilitySpec() {
  return {"manipulability",
          "GH-joint manipulability: mu_max (Eq. 13), min and mean |det J| over a flexion interval",
          {"exoskeleton.gh_joint"},
          {IntervalSetting("flexion", Quantity::kAngle, 0.0, 135.0 * kDeg,
                           "flexion interval [lower, upper] for min/mean |det J|")},
          [](const Settings& s, const ProblemSpec&) { return std::make_unique<Manipulability>(s); }};
}

EvaluatorSpec SingularFlexionAngleSpec() {
  return {"singular_flexion_angle",
          "GH-joint singular flexion angle (Eq. 13) and its distance from the motion range",
          {"exoskeleton.gh_joint"},
          {IntervalSetting("search", Quantity::kAngle, 90.0 * kDeg, 180.0 * kDeg,
                           "interval [lower, upper] searched for the singular flexion angle"),
           IntervalSetting("motion_range", Quantity::kAngle, 0.0, 135.0 * kDeg,
                           "required flexion range [lower, upper] that should stay free of singularities")},
          [](const Settings& s, const ProblemSpec&) { return std::make_unique<SingularFlexionAngle>(s); }};
}

}  // namespace rehabopt::exoskeleton
