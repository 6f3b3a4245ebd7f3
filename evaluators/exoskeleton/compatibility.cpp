#include "evaluators/exoskeleton/compatibility.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <string>
#include <vector>

#include "evaluators/monte_carlo.hpp"
#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/arm_follower.hpp"

namespace rehabopt::exoskeleton {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
constexpr int kDraws = 4;  // plane of elevation, elevation, axial rotation, elbow flexion
const char* const kPostureAngles[kDraws] = {"plane_of_elevation", "elevation", "axial_rotation", "elbow_flexion"};

// What one chunk of postures gave; chunks are summed in their order, so the smooth sum is
// the same for any thread count.
struct Tally {
  long long samples = 0, followed = 0, unreachable = 0, open = 0, singular = 0, p1 = 0, p2 = 0;
  std::array<long long, kFollowedJoints> beyond{};
  double smooth = 0;
  double nearest_singularity = INFINITY;  // over the postures within every stop and stroke
};

double Sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }

class Compatibility final : public Evaluator {
 public:
  explicit Compatibility(const Settings& s)
      : Evaluator("compatibility", static_cast<int>(ArmParameters().size()), Outputs(), ThreadSafety::kFull),
        min_determinant_(s.at("min_gh_determinant")[0]),
        width_angle_(s.at("smooth_angle")[0]),
        width_length_(s.at("smooth_length")[0]),
        width_determinant_(s.at("smooth_determinant")[0]),
        samples_(WholeValue(s, "samples")),
        seed_(static_cast<std::uint64_t>(WholeValue(s, "seed"))) {
    for (int k = 0; k < kDraws; ++k) ranges_[k] = {s.at(kPostureAngles[k])[0], s.at(kPostureAngles[k])[1]};
    rhythm_.elevation_start = s.at("girdle_elevation_start")[0];
    rhythm_.elevation_slope = s.at("girdle_elevation_slope")[0];
    rhythm_.protraction_start = s.at("protraction_start")[0];
    rhythm_.protraction_slope = s.at("protraction_slope")[0];
  }

  static std::vector<OutputSpec> Outputs() {
    std::vector<OutputSpec> o{
        {"fraction", Quantity::kDimensionless, "share of target postures followed within every stop and stroke, not near a singularity"},
        {"standard_error", Quantity::kDimensionless, "Monte-Carlo standard error of fraction"},
        {"smooth", Quantity::kDimensionless,
         "mean over the postures of the product of a sigmoid of each limit's margin over its width: a smooth companion of fraction"},
        {"singularity_distance", Quantity::kAngle,
         "smallest angle from the humerus to a GH singular direction over the postures within every stop and stroke "
         "(0 also when there are none)"},
        {"unreachable", Quantity::kDimensionless, "share of postures whose humerus is in the GH joint's dead cone around axis 1"},
        {"chain_open", Quantity::kDimensionless, "share where the girdle chain does not close (P2 horizontal, parallelogram short)"},
        {"singular", Quantity::kDimensionless, "share of the reachable postures with |det J_GH| below min_gh_determinant"}};
    for (const AnatomicalJoint& j : std::span(ArmJointTable()).first(kFollowedJoints)) {
      o.push_back({std::string("beyond_") + j.name, Quantity::kDimensionless,
                   std::string("share of the postures it can follow that need ") + j.name + " beyond its stops"});
    }
    o.push_back({"beyond_p1", Quantity::kDimensionless, "share that needs slider P1 beyond its travel"});
    o.push_back({"beyond_p2", Quantity::kDimensionless, "share that needs slider P2 beyond its travel"});
    return o;
  }

 protected:
  EvalStatus DoEval(std::span<const double> p, std::span<double> out) const override {
    const ArmDimensions dims = ArmFrom(p);
    const ArmFollower follower(dims, rhythm_);
    const long long pieces = (samples_ + kMonteCarloChunk - 1) / kMonteCarloChunk;
    std::vector<Tally> tallies(static_cast<std::size_t>(pieces));
    ForEachRange(samples_, seed_, kDraws, [&](long long first, long long last, CounterRng& rng) {
      Tally& t = tallies[static_cast<std::size_t>(first / kMonteCarloChunk)];
      for (long long i = first; i < last; ++i) Classify(follower, rng, t);
    });
    Tally all;
    for (const Tally& t : tallies) {  // in chunk order
      all.samples += t.samples, all.followed += t.followed, all.unreachable += t.unreachable, all.open += t.open;
      all.singular += t.singular, all.p1 += t.p1, all.p2 += t.p2, all.smooth += t.smooth;
      for (int j = 0; j < kFollowedJoints; ++j) all.beyond[j] += t.beyond[j];
      all.nearest_singularity = std::min(all.nearest_singularity, t.nearest_singularity);
    }
    const double n = static_cast<double>(all.samples);
    const double fraction = all.followed / n;
    std::size_t k = 0;
    out[k++] = fraction;
    out[k++] = std::sqrt(fraction * (1 - fraction) / n);
    out[k++] = all.smooth / n;
    out[k++] = std::isfinite(all.nearest_singularity) ? all.nearest_singularity : 0.0;
    out[k++] = all.unreachable / n;
    out[k++] = all.open / n;
    out[k++] = all.singular / n;
    for (int j = 0; j < kFollowedJoints; ++j) out[k++] = all.beyond[j] / n;
    out[k++] = all.p1 / n;
    out[k++] = all.p2 / n;
    return EvalStatus::Ok();
  }

 private:
  // One posture: its outcome into t. A limit is counted for every posture that passes the
  // limit, so the beyond_* shares may add up to more than 1 - fraction.
  void Classify(const ArmFollower& follower, CounterRng& rng, Tally& t) const {
    ArmPosture a;
    a.plane_of_elevation = rng.Uniform(ranges_[0][0], ranges_[0][1]);
    a.elevation = rng.Uniform(ranges_[1][0], ranges_[1][1]);
    a.axial_rotation = rng.Uniform(ranges_[2][0], ranges_[2][1]);
    a.elbow_flexion = rng.Uniform(ranges_[3][0], ranges_[3][1]);
    const PostureFollow f = follower.Follow(a);
    const ArmDimensions& d = follower.dims();
    ++t.samples;
    // The smooth output's product, one factor per limit: the GH joint's reach (signed angle
    // to the singular cone) and determinant first; stops and strokes where they are defined.
    const double reach = f.reachable ? f.singularity_distance : -f.singularity_distance;
    double smooth = Sigmoid(reach / width_angle_) *
                    Sigmoid((std::abs(f.reachable ? f.gh_determinant : 0.0) - min_determinant_) / width_determinant_);
    bool inside = f.reachable && !f.open;
    if (!f.reachable) ++t.unreachable;
    if (f.open) {
      ++t.open;
      smooth = 0;  // no travel to measure a margin on
    }
    const bool singular = f.reachable && std::abs(f.gh_determinant) < min_determinant_;
    t.singular += singular;
    for (int j = 0; j < kFollowedJoints; ++j) {
      // The girdle's joint is known when the chain closes, the GH joint's when it is in reach.
      const bool known = j == 0 ? !f.open : (j <= 3 ? f.reachable : true);
      if (!known) continue;
      const double margin = std::min(f.anatomical[j] - d.stop_lower[j], d.stop_upper[j] - f.anatomical[j]);
      if (margin < 0) ++t.beyond[j], inside = false;
      smooth *= Sigmoid(margin / width_angle_);
    }
    if (!f.open) {
      const double m1 = std::min(f.p1 - d.p1_lower, d.p1_upper - f.p1), m2 = std::min(f.p2 - d.p2_lower, d.p2_upper - f.p2);
      if (m1 < 0) ++t.p1, inside = false;
      if (m2 < 0) ++t.p2, inside = false;
      smooth *= Sigmoid(m1 / width_length_) * Sigmoid(m2 / width_length_);
    }
    t.smooth += smooth;
    if (inside) {
      t.nearest_singularity = std::min(t.nearest_singularity, f.singularity_distance);
      t.followed += !singular;
    }
  }

  std::array<std::array<double, 2>, kDraws> ranges_;
  GirdleRhythm rhythm_;
  double min_determinant_, width_angle_, width_length_, width_determinant_;
  long long samples_;
  std::uint64_t seed_;
};

}  // namespace

EvaluatorSpec CompatibilitySpec() {
  return {"compatibility",
          "share of human arm postures the exoskeleton follows within its stops and strokes away from GH singularities, "
          "with a smooth companion, the nearest singularity and what stops the rest",
          {"exoskeleton.arm"},
          JoinSettings(
              // Each range within the anatomical limits (Table 3's human column where it has one).
              {IntervalSetting("plane_of_elevation", Quantity::kAngle, 0.0, 90 * kDeg,
                               "ISB plane of elevation of the targets (Table 3's abduction plane 0 to its flexion plane 90 "
                               "deg; -90 deg is extension, 180 deg across the body)",
                               -90 * kDeg, 180 * kDeg),
               IntervalSetting("elevation", Quantity::kAngle, 0.0, 180 * kDeg,
                               "ISB humeral elevation of the targets (Table 3's human limit: 180 deg)", 0.0, 180 * kDeg),
               IntervalSetting("axial_rotation", Quantity::kAngle, -90 * kDeg, 80 * kDeg,
                               "ISB axial rotation of the targets, internal > 0 (Table 3's human limits)", -90 * kDeg,
                               80 * kDeg),
               IntervalSetting("elbow_flexion", Quantity::kAngle, -5 * kDeg, 145 * kDeg,
                               "elbow flexion of the targets (Table 3's human limits)", -5 * kDeg, 145 * kDeg),
               NumberSetting("min_gh_determinant", Quantity::kDimensionless, 0.1,
                             "a posture with the GH joint's |det J| below this counts as singular", 0.0, 1.0),
               NumberSetting("smooth_angle", Quantity::kAngle, 5 * kDeg, "sigmoid width of the angular margins (smooth)",
                             1e-6, std::numbers::pi),
               NumberSetting("smooth_length", Quantity::kLength, 0.005, "sigmoid width of the sliders' margins (smooth)",
                             1e-6, 1.0),
               NumberSetting("smooth_determinant", Quantity::kDimensionless, 0.05,
                             "sigmoid width of the GH determinant's margin (smooth)", 1e-6, 1.0),
               NumberSetting("girdle_elevation_start", Quantity::kAngle, 30 * kDeg,
                             "Klopcar & Lenarcic (2006): 0.31 phi - 9.3 deg", -std::numbers::pi, std::numbers::pi),
               NumberSetting("girdle_elevation_slope", Quantity::kDimensionless, 0.31,
                             "from the humeral elevation given by its start", -10, 10),
               NumberSetting("protraction_start", Quantity::kAngle, 70 * kDeg,
                             "Klopcar & Lenarcic (2006): -0.21 phi + 14.7 deg", -std::numbers::pi, std::numbers::pi),
               NumberSetting("protraction_slope", Quantity::kDimensionless, -0.21,
                             "from the humeral elevation given by its start", -10, 10)},
              MonteCarloSettings(4096, "target postures, drawn uniformly over the ranges")),
          [](const Settings& s, const ProblemSpec&) { return std::make_unique<Compatibility>(s); },
          /*monte_carlo=*/true};
}

}  // namespace rehabopt::exoskeleton
