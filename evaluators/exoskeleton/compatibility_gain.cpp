// exoskeleton.compatibility_gain: where a design's share of followed postures over the
// paper's design comes from (issue 31). The design against the paper's -- the parameters'
// defaults for the GH offset (30, 45) deg, Table 3's stops and the +-50 mm slider travel,
// every other parameter the design's -- and against the paper's with one group of the
// design's parameters at a time, all on the same postures (common random numbers), so that
// each gain is a paired difference with its standard error.
#include <cmath>
#include <numbers>
#include <optional>
#include <string>

#include "evaluators/analysis.hpp"
#include "evaluators/exoskeleton/arm_analyses.hpp"
#include "evaluators/exoskeleton/following.hpp"
#include "evaluators/monte_carlo.hpp"

namespace rehabopt::exoskeleton {
namespace {
// The paper's design, it with the design's GH offset, stops or slider travel alone, the design.
constexpr int kVariants = 5, kGroups = 3;
const char* const kVariantNames[kVariants] = {"paper", "gh_offset", "stops", "strokes", "design"};

// The group of a parameter of exoskeleton.arm (an index into kVariantNames less 1), or -1
// for one the comparison keeps at the design's value.
int GroupOf(const std::string& name) {
  if (name == "alpha" || name == "beta") return 0;
  for (const AnatomicalJoint& j : ArmJointTable()) {
    if (name == std::string(j.name) + "_lower" || name == std::string(j.name) + "_upper") return 1;
  }
  if (name.rfind("p1_", 0) == 0 || name.rfind("p2_", 0) == 0) return 2;
  return -1;
}

struct Tally {
  long long n = 0;
  std::array<long long, kVariants> followed{}, differ{};  // differ: followed or not unlike the paper's design
  void Add(const std::array<bool, kVariants>& o) {
    ++n;
    for (int k = 0; k < kVariants; ++k) followed[k] += o[k], differ[k] += o[k] != o[0];
  }
  void Add(const Tally& t) {
    n += t.n;
    for (int k = 0; k < kVariants; ++k) followed[k] += t.followed[k], differ[k] += t.differ[k];
  }
};

class CompatibilityGain final : public Analysis {
 public:
  explicit CompatibilityGain(const Settings& s)
      : f_(ReadFollowingTargets(s)), samples_(WholeValue(s, "samples")), seed_(static_cast<std::uint64_t>(WholeValue(s, "seed"))) {}

  // Every variant keeps the design's arm lengths: its body is theirs.
  void CheckDesign(std::span<const double> p) const override { CheckDesignsBodyFits(f_.limits, p); }

  AnalysisOutput Run(std::span<const double> p) const override {
    const std::vector<ParameterSpec>& specs = ArmParameters();
    std::array<std::vector<double>, kVariants> designs;
    designs.fill(std::vector<double>(p.begin(), p.end()));
    for (std::size_t i = 0; i < specs.size(); ++i) {
      const int group = GroupOf(specs[i].name);
      if (group < 0) continue;
      for (int k = 0; k < kVariants - 1; ++k) {
        if (k != group + 1) designs[k][i] = specs[i].default_value.value();
      }
    }
    std::vector<ArmFollower> followers;
    std::vector<std::optional<BodyClearance>> bodies;
    std::vector<std::optional<ConnectedPostures>> reached(kVariants);
    for (int k = 0; k < kVariants; ++k) {
      followers.emplace_back(ArmFrom(designs[k]), f_.rhythm);
      const ArmDimensions& d = followers.back().dims();
      bodies.push_back(ClearanceFor(f_.limits, followers.back(), d.upper_arm, d.forearm));
      if (f_.reach_grid) reached[k].emplace(ReachedPostures(*f_.reach_grid, f_.limits, followers[k], Body(bodies[k])));
    }
    auto followed = [&](int k, const ArmPosture& a) {
      return ClassifyReached(f_.limits, followers[k], reached[k] ? &*reached[k] : nullptr, a, Body(bodies[k])).followed;
    };
    const long long n_targets = f_.targets ? static_cast<long long>(f_.targets->size()) : samples_;
    const std::vector<Tally> tallies =
        ChunkResults<Tally>(n_targets, seed_, f_.ranges.Draws(), [&](long long first, long long last, CounterRng& rng, Tally& t) {
          for (long long i = first; i < last; ++i) {
            std::array<bool, kVariants> o;
            if (f_.targets) {  // a path is followed only if each of its postures is
              o.fill(true);
              for (std::size_t j = f_.targets->starts[i]; j < f_.targets->starts[i + 1]; ++j) {
                for (int k = 0; k < kVariants; ++k) o[k] = o[k] && followed(k, f_.targets->postures[j]);
              }
            } else {
              const ArmPosture a = f_.ranges.Draw(rng);
              for (int k = 0; k < kVariants; ++k) o[k] = followed(k, a);
            }
            t.Add(o);
          }
        });
    Tally all;
    for (const Tally& t : tallies) all.Add(t);  // in chunk order
    const double n = static_cast<double>(all.n);
    AnalysisOutput out;
    // One row per variant; its first three columns say which of the design's groups it takes.
    AnalysisTable table{"variants", {"design_gh_offset", "design_stops", "design_strokes", "fraction", "gain", "gain_se"}, {}};
    std::array<double, kVariants> gain{};
    for (int k = 0; k < kVariants; ++k) {
      // A paired difference d in {-1, 0, 1}: its mean's variance is (E d^2 - (E d)^2) / (n - 1);
      // a given target set is the whole population (no error).
      gain[k] = (all.followed[k] - all.followed[0]) / n;
      const double mean_square = all.differ[k] / n;
      const double se = f_.targets || all.n < 2 ? 0.0 : std::sqrt(std::max(mean_square - gain[k] * gain[k], 0.0) / (n - 1));
      const auto takes = [k](int group) { return k == kVariants - 1 || k == group + 1 ? 1.0 : 0.0; };
      table.rows.push_back({takes(0), takes(1), takes(2), all.followed[k] / n, gain[k], se});
      const std::string name = kVariantNames[k];
      if (k == 0) {
        out.values.push_back({"paper_fraction", all.followed[0] / n});
      } else {
        out.values.push_back({(k == kVariants - 1 ? std::string("gain") : "gain_" + name), gain[k]});
        out.values.push_back({(k == kVariants - 1 ? std::string("gain_se") : "gain_" + name + "_se"), se});
      }
    }
    out.values.push_back({"design_fraction", all.followed[kVariants - 1] / n});
    // What the groups give together beyond the sum of what each gives alone.
    double alone = 0;
    for (int g = 1; g <= kGroups; ++g) alone += gain[g];
    out.values.push_back({"interaction", gain[kVariants - 1] - alone});
    out.tables.push_back(std::move(table));
    return out;
  }

 private:
  FollowingTargets f_;
  long long samples_;
  std::uint64_t seed_;
};
}  // namespace

AnalysisSpec CompatibilityGainAnalysisSpec() {
  return {"exoskeleton.compatibility_gain",
          "the design's share of followed postures against the paper's design (the defaults of the GH offset, Table 3's "
          "stops and the +-50 mm slider travel) and against the paper's with the design's GH offset, stops or slider "
          "travel alone: each gain a paired difference on the same postures with its standard error (the "
          "compatibility evaluator's settings of the same names; one person, the design's own arm)",
          {"exoskeleton.arm"},
          JoinSettings(RangeSettings(),
                       JoinSettings(TargetSettings(),
                                    JoinSettings(LimitSettings(),
                                                 JoinSettings(RhythmSettings(),
                                                              JoinSettings({ReachSetting()},
                                                                           MonteCarloSettings(20000, "target postures, drawn uniformly over the ranges (common to every variant)")))))),
          [](const Settings& s, const ProblemSpec&) { return std::make_unique<CompatibilityGain>(s); }};
}

}  // namespace rehabopt::exoskeleton
