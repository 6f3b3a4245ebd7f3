#include "evaluators/exoskeleton/compatibility.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <mutex>
#include <numbers>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "evaluators/exoskeleton/connected_postures.hpp"
#include "evaluators/monte_carlo.hpp"
#include "problems/exoskeleton/arm.hpp"
#include "problems/exoskeleton/arm_follower.hpp"
#include "evaluators/exoskeleton/following.hpp"
#include "problems/exoskeleton/arm_targets.hpp"

namespace rehabopt::exoskeleton {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;
// What one chunk of targets gave; chunks are summed in their order, so the smooth sum is
// the same for any thread count.
struct Tally {
  long long samples = 0, followed = 0, unreachable = 0, open = 0, singular = 0, dull = 0, disconnected = 0, near = 0;
  long long p1 = 0, p2 = 0, wrist_unreachable = 0, third_rotation = 0, handle = 0, touching = 0;
  std::array<long long, kArmJoints> beyond{};
  std::array<long long, BodyClearance::kLinks> touching_link{};
  double smooth = 0, clearance_smooth = 0, clearance = INFINITY;
  double nearest_singularity = INFINITY;
  double singular_set_distance = INFINITY;
  std::array<double, 2> singular_set_at{NAN, NAN};

  void Add(const PostureOutcome& o, double singular_margin) {
    Nearest(o.singular_set_distance, o.singular_set_at);
    ++samples, followed += o.followed, unreachable += o.unreachable, open += o.open, singular += o.singular, dull += o.dull;
    disconnected += o.disconnected, near += o.singular_set_distance < singular_margin;
    p1 += o.p1, p2 += o.p2, smooth += o.smooth;
    wrist_unreachable += o.wrist_unreachable, third_rotation += o.third_rotation, handle += o.handle;
    touching += o.touching, clearance_smooth += o.clearance_smooth, clearance = std::min(clearance, o.clearance);
    for (int k = 0; k < BodyClearance::kLinks; ++k) touching_link[k] += o.touching_link[k];
    for (int j = 0; j < kArmJoints; ++j) beyond[j] += o.beyond[j];
    nearest_singularity = std::min(nearest_singularity, o.nearest_singularity);
  }
  // The first of equal distances, in the postures' order: the same for any thread count.
  void Nearest(double distance, const std::array<double, 2>& at) {
    if (distance < singular_set_distance) singular_set_distance = distance, singular_set_at = at;
  }
  void Add(const Tally& t) {
    Nearest(t.singular_set_distance, t.singular_set_at);
    samples += t.samples, followed += t.followed, unreachable += t.unreachable, open += t.open, singular += t.singular;
    dull += t.dull, disconnected += t.disconnected, near += t.near;
    p1 += t.p1, p2 += t.p2, smooth += t.smooth;
    wrist_unreachable += t.wrist_unreachable, third_rotation += t.third_rotation, handle += t.handle;
    touching += t.touching, clearance_smooth += t.clearance_smooth, clearance = std::min(clearance, t.clearance);
    for (int k = 0; k < BodyClearance::kLinks; ++k) touching_link[k] += t.touching_link[k];
    for (int j = 0; j < kArmJoints; ++j) beyond[j] += t.beyond[j];
    nearest_singularity = std::min(nearest_singularity, t.nearest_singularity);
  }
};

// The outputs: fraction, standard_error, smooth, singularity_distance, then the singular
// set's place (the same for every person: the clavicle moves no GH axis), min_clearance,
// then the shares averaged over the people who fit, then worst_fraction, worst_smooth,
// worst_person, fitting, needed_upper_arm_adjustment and needed_forearm_adjustment.
constexpr std::size_t kSingularSetOutputs = 3, kMinClearance = 4 + kSingularSetOutputs, kFirstShare = kMinClearance + 1;
constexpr std::size_t kPopulationOutputs = 6;

class Compatibility final : public Evaluator {
 public:
  explicit Compatibility(const Settings& s)
      : Evaluator("compatibility", static_cast<int>(ArmParameters().size()), Outputs(), ThreadSafety::kFull),
        f_(ReadFollowingTargets(s)),
        width_length_(s.at("smooth_length")[0]),
        samples_(WholeValue(s, "samples")),
        seed_(static_cast<std::uint64_t>(WholeValue(s, "seed"))),
        singular_margin_(s.at("singular_margin")[0]) {
    const std::vector<double>& rows = s.at("population_file");
    for (std::size_t r = 0; r + 2 < rows.size(); r += 3) {
      people_.push_back({rows[r], rows[r + 1], rows[r + 2]});
      CheckBodyFits(f_.limits, rows[r], rows[r + 1], " (population_file, row " + std::to_string(r / 3 + 1) + ")");
    }
    const std::vector<ParameterSpec>& names = ArmParameters();
    for (std::size_t i = 0; i < names.size(); ++i) {
      const std::string& n = names[i].name;
      if (n == "upper_arm" || n == "forearm" || n == "upper_arm_adjustment" || n == "forearm_adjustment") fit_only_.push_back(i);
    }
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
        {"singular_set_distance", Quantity::kAngle,
         "smallest angle from the humerus of any target, in reach or not, to a GH singular direction: how far the "
         "singular set keeps from the targets (0 where it crosses them; exact over the ranges' directions)"},
        {"singular_set_plane_of_elevation", Quantity::kAngle,
         "plane of elevation of the target direction nearest the singular set (on it, where it crosses the ranges)"},
        {"singular_set_elevation", Quantity::kAngle, "elevation of that direction"},
        {"min_clearance", Quantity::kLength,
         "clearance = \"on\": the least distance from the mechanism to the wearer's body or to itself over the postures "
         "within every other limit (negative: overlapping; 0 also when off or there are none)"},
        {"unreachable", Quantity::kDimensionless, "share of postures whose humerus is in the GH joint's dead cone around axis 1"},
        {"chain_open", Quantity::kDimensionless, "share where the girdle chain does not close (P2 horizontal, parallelogram short)"},
        {"singular", Quantity::kDimensionless,
         "share of all postures whose humerus is in the GH joint's reach with |det J_GH| below min_gh_determinant"},
        {"low_manipulability", Quantity::kDimensionless,
         "share of all postures whose humerus is in reach with whole-arm manipulability below min_manipulability (0 unchecked)"},
        {"disconnected", Quantity::kDimensionless,
         "share of postures followed on their own that the mechanism cannot move to from the hanging arm through followed "
         "postures (reach_step > 0; else 0)"},
        {"near_singular", Quantity::kDimensionless,
         "share of postures whose humerus is within singular_margin of a GH singular direction, in reach or not"}};
    for (const AnatomicalJoint& j : ArmJointTable()) {
      o.push_back({std::string("beyond_") + j.name, Quantity::kDimensionless,
                   std::string("share of the postures it can follow that need ") + j.name + " beyond its stops"});
    }
    o.push_back({"beyond_p1", Quantity::kDimensionless, "share that needs slider P1 beyond its travel"});
    o.push_back({"beyond_p2", Quantity::kDimensionless, "share that needs slider P2 beyond its travel"});
    o.push_back({"wrist_unreachable", Quantity::kDimensionless,
                 "share whose hand no wrist and handle angles give (a handle axis tilted towards the forearm's)"});
    o.push_back({"needs_third_rotation", Quantity::kDimensionless,
                 "hand_connection = \"rigid\": share whose hand needs a third rotation, which the wrist's two joints lack"});
    o.push_back({"beyond_handle_joint", Quantity::kDimensionless,
                 "hand_connection = \"handle\": share that needs the handle joint beyond its range"});
    o.push_back({"touching_body", Quantity::kDimensionless,
                 "clearance = \"on\": share of the postures within every other limit whose mechanism comes within "
                 "min_clearance of the wearer's body or of itself"});
    o.push_back({"clearance_smooth", Quantity::kDimensionless,
                 "mean over the postures of a sigmoid of the clearance's margin over smooth_length (1 beyond another "
                 "limit, where it is not measured): a smooth companion of 1 - touching_body"});
    for (int k = 0; k < BodyClearance::kLinks; ++k) {
      o.push_back({std::string("touching_") + BodyClearance::LinkName(k), Quantity::kDimensionless,
                   std::string("share of the postures within every other limit in which the ") +
                       BodyClearance::LinkName(k) + " comes within min_clearance of what it may not touch (clearance = \"on\")"});
    }
    // Over population_file's people (or the design's own arm, one person who fits).
    o.push_back({"worst_fraction", Quantity::kDimensionless, "the least fraction of any person (0 for one the links cannot fit)"});
    o.push_back({"worst_smooth", Quantity::kDimensionless,
                 "the least smooth of any person, each person's smooth times a sigmoid of each link's adjustment margin"});
    o.push_back({"worst_person", Quantity::kDimensionless, "the row of population_file of the worst-served person (0: no file)"});
    o.push_back({"fitting", Quantity::kDimensionless, "share of the people whose upper arm and forearm the adjustable links fit"});
    o.push_back({"needed_upper_arm_adjustment", Quantity::kLength,
                 "the adjustment either side of upper_arm that would fit every person (0: no file)"});
    o.push_back({"needed_forearm_adjustment", Quantity::kLength,
                 "the adjustment either side of forearm that would fit every person (0: no file)"});
    return o;
  }

 protected:
  // One person's shares (the outputs fraction ... beyond_p2, in their order); the people of
  // population_file share the target postures (common random numbers).
  std::vector<double> Shares(const ArmDimensions& dims, double clavicle, double upper_arm, double forearm) const {
    const ArmFollower follower(dims, f_.rhythm, clavicle);
    const std::optional<BodyClearance> wearer = ClearanceFor(f_.limits, follower, upper_arm, forearm);
    const BodyClearance* const body = Body(wearer);
    std::optional<ConnectedPostures> reach;
    if (f_.reach_grid) reach.emplace(ReachedPostures(*f_.reach_grid, f_.limits, follower, body));
    const ConnectedPostures* const connected = reach ? &*reach : nullptr;
    // Targets from the study: each one a posture or a path, checked in chunks of the
    // Monte-Carlo size (the random numbers unused); else postures drawn over the ranges.
    const long long n_targets = f_.targets ? static_cast<long long>(f_.targets->size()) : samples_;
    const std::vector<Tally> tallies =
        ChunkResults<Tally>(n_targets, seed_, f_.ranges.Draws(), [&](long long first, long long last, CounterRng& rng, Tally& t) {
          for (long long i = first; i < last; ++i) {
            t.Add(f_.targets ? Target(follower, connected, body, static_cast<std::size_t>(i))
                             : ClassifyReached(f_.limits, follower, connected, f_.ranges.Draw(rng), body),
                  singular_margin_);
          }
        });
    Tally all;
    for (const Tally& t : tallies) all.Add(t);  // in chunk order
    if (!f_.targets) {  // over the ranges, exactly: not the nearest of the drawn postures
      const SingularSetApproach near = follower.NearestSingularDirection(f_.ranges.ranges[0], f_.ranges.ranges[1]);
      all.singular_set_distance = near.distance, all.singular_set_at = {near.plane_of_elevation, near.elevation};
    }
    const double n = static_cast<double>(all.samples);
    const double fraction = all.followed / n;
    std::vector<double> out{fraction,
                            f_.targets ? 0.0 : std::sqrt(fraction * (1 - fraction) / n),  // a given set is the whole population
                            all.smooth / n,
                            std::isfinite(all.nearest_singularity) ? all.nearest_singularity : 0.0,
                            all.singular_set_distance,
                            all.singular_set_at[0],
                            all.singular_set_at[1],
                            std::isfinite(all.clearance) ? all.clearance : 0.0,
                            all.unreachable / n,
                            all.open / n,
                            all.singular / n,
                            all.dull / n,
                            all.disconnected / n,
                            all.near / n};
    for (int j = 0; j < kArmJoints; ++j) out.push_back(all.beyond[j] / n);
    out.push_back(all.p1 / n);
    out.push_back(all.p2 / n);
    out.push_back(all.wrist_unreachable / n);
    out.push_back(all.third_rotation / n);
    out.push_back(all.handle / n);
    out.push_back(all.touching / n);
    out.push_back(all.clearance_smooth / n);
    for (const long long t : all.touching_link) out.push_back(t / n);
    return out;
  }

  // Shares, kept per mechanism and body: a person's depend on the design's link lengths and
  // adjustments only through the fit (the follower matches orientations and the body is the
  // person's; tested), so a study that varies only the links follows each person once. The
  // same numbers as Shares, bit for bit. `alike`: this evaluation's, so that people alike are
  // followed once in it. While MPI ranks share this evaluation's sums only those are used:
  // each rank's kept shares are its own, and every rank must make the same sums in turn.
  using SharesByKey = std::map<std::vector<double>, std::vector<double>>;
  std::vector<double> KeptShares(std::span<const double> p, const ArmDimensions& dims, double clavicle, double upper_arm,
                                 double forearm, SharesByKey& alike) const {
    std::vector<double> key(p.begin(), p.end());
    for (const std::size_t i : fit_only_) key[i] = 0;
    key.insert(key.end(), {clavicle, upper_arm, forearm});
    if (const auto it = alike.find(key); it != alike.end()) return it->second;
    const bool keep = ThreadPieceSharing() == nullptr;
    if (keep) {
      const std::lock_guard<std::mutex> lock(kept_mutex_);
      if (const auto it = kept_.find(key); it != kept_.end()) return alike[key] = it->second;
    }
    std::vector<double> shares = Shares(dims, clavicle > 0 ? clavicle : NAN, upper_arm, forearm);
    alike[key] = shares;
    if (keep) {
      const std::lock_guard<std::mutex> lock(kept_mutex_);
      if (kept_.size() >= kKeptMechanisms) kept_.clear();  // a bound on memory, not a policy: any entry is exact
      kept_.emplace(std::move(key), shares);
    }
    return shares;
  }

  // The body's capsules must fit the design's own arm where no population_file gives the
  // people (theirs are checked with the settings).
  void CheckDesign(std::span<const double> p) const override {
    if (people_.empty()) CheckDesignsBodyFits(f_.limits, p);
  }

  EvalStatus DoEval(std::span<const double> p, std::span<double> out) const override {
    const ArmDimensions dims = ArmFrom(p);
    const std::size_t shares = out.size() - kPopulationOutputs;
    if (people_.empty()) {  // the design's own arm: one person who fits
      const bool sized = f_.limits.clearance;  // the body is the design's own arm
      SharesByKey alike;
      const std::vector<double> one =
          KeptShares(p, dims, 0.0, sized ? dims.upper_arm : 0.0, sized ? dims.forearm : 0.0, alike);
      std::copy(one.begin(), one.end(), out.begin());
      out[shares] = one[0], out[shares + 1] = one[2], out[shares + 2] = 0, out[shares + 3] = 1;
      out[shares + 4] = out[shares + 5] = 0;
      return EvalStatus::Ok();
    }
    // Each person: fitted by the adjustable links or not; the shares of those who are
    // averaged (the nearest singularity: the least), fraction and smooth over everyone.
    std::fill(out.begin(), out.end(), 0.0);
    std::vector<double> singular_set;  // the first person's: the GH axes are everyone's
    SharesByKey alike;
    double worst = INFINITY, worst_smooth = INFINITY, nearest = INFINITY, least_clearance = INFINITY;
    double needed_upper = 0, needed_forearm = 0;
    int worst_person = 0, fitting = 0;
    for (std::size_t k = 0; k < people_.size(); ++k) {
      const Person& person = people_[k];
      // People alike are followed alike: of one clavicle, and with the clearance checked, of
      // one upper arm and forearm.
      const bool sized = f_.limits.clearance;
      const std::vector<double> s =
          KeptShares(p, dims, person.clavicle, sized ? person.upper_arm : 0.0, sized ? person.forearm : 0.0, alike);
      if (k == 0) singular_set.assign(s.begin() + 4, s.begin() + 4 + kSingularSetOutputs);
      const double margin_upper = dims.upper_arm_adjustment - std::abs(person.upper_arm - dims.upper_arm);
      const double margin_forearm = dims.forearm_adjustment - std::abs(person.forearm - dims.forearm);
      const bool fits = margin_upper >= 0 && margin_forearm >= 0;
      needed_upper = std::max(needed_upper, std::abs(person.upper_arm - dims.upper_arm));
      needed_forearm = std::max(needed_forearm, std::abs(person.forearm - dims.forearm));
      const double fraction = fits ? s[0] : 0.0;
      const double smooth = Sigmoid(margin_upper / width_length_) * Sigmoid(margin_forearm / width_length_) * s[2];
      out[0] += fraction, out[2] += smooth;
      if (fraction < worst) worst = fraction, worst_person = static_cast<int>(k + 1);
      worst_smooth = std::min(worst_smooth, smooth);
      if (!fits) continue;
      ++fitting;
      out[1] += s[1];  // a bound: the standard error of a mean is at most the mean of theirs
      nearest = std::min(nearest, s[3]);
      if (f_.limits.clearance) least_clearance = std::min(least_clearance, s[kMinClearance]);
      for (std::size_t i = kFirstShare; i < shares; ++i) out[i] += s[i];
    }
    const double n = static_cast<double>(people_.size());
    out[0] /= n, out[1] /= n, out[2] /= n;
    out[3] = std::isfinite(nearest) ? nearest : 0.0;
    std::copy(singular_set.begin(), singular_set.end(), out.begin() + 4);
    out[kMinClearance] = std::isfinite(least_clearance) ? least_clearance : 0.0;
    for (std::size_t i = kFirstShare; i < shares; ++i) out[i] = fitting > 0 ? out[i] / fitting : 0.0;
    out[shares] = worst, out[shares + 1] = worst_smooth, out[shares + 2] = worst_person, out[shares + 3] = fitting / n;
    out[shares + 4] = needed_upper, out[shares + 5] = needed_forearm;
    return EvalStatus::Ok();
  }

 private:
  PostureOutcome Target(const ArmFollower& follower, const ConnectedPostures* connected, const BodyClearance* body,
                        std::size_t k) const {
    PostureOutcome o;
    for (std::size_t i = f_.targets->starts[k]; i < f_.targets->starts[k + 1]; ++i) {
      o.And(ClassifyReached(f_.limits, follower, connected, f_.targets->postures[i], body));
    }
    return o;
  }

  FollowingTargets f_;
  double width_length_;  // the links' fit margins' sigmoid width, as the sliders'
  long long samples_;
  std::uint64_t seed_;
  double singular_margin_;
  struct Person {
    double upper_arm, forearm, clavicle;  // m; clavicle 0: the design's
  };
  std::vector<Person> people_;
  // KeptShares': the parameters that enter only the fit, and the shares already computed.
  std::vector<std::size_t> fit_only_;
  static constexpr std::size_t kKeptMechanisms = 4096;
  mutable std::mutex kept_mutex_;
  mutable SharesByKey kept_;
};

}  // namespace

EvaluatorSpec CompatibilitySpec() {
  return {"compatibility",
          "share of human arm postures the exoskeleton follows within its stops and strokes away from GH singularities, "
          "with a smooth companion, the nearest singularity and what stops the rest",
          {"exoskeleton.arm"},
          JoinSettings(
              // Each range within the anatomical limits (Table 3's human column where it has one).
              JoinSettings(RangeSettings(), {
               TableSetting("population_file",
                            {{"upper_arm", Quantity::kLength, 0.15, 0.5, std::nullopt},
                             {"forearm", Quantity::kLength, 0.1, 0.4, std::nullopt},
                             {"clavicle", Quantity::kLength, 0.05, 0.3, 0.0}},
                            "people to fit, one per row: upper-arm and forearm lengths (the links fit a person within "
                            "their adjustment of upper_arm and forearm), and optionally the clavicle (SC joint to GH "
                            "centre; none: the design's), which scales the GH centre's motion (docs/exoskeleton.md)"),
               ReachSetting(),
               NumberSetting("singular_margin", Quantity::kAngle, 10 * kDeg,
                             "near_singular counts the postures whose humerus is within this angle of the GH singular set",
                             0.0, 90 * kDeg)}),
              JoinSettings(TargetSettings(), JoinSettings(LimitSettings(), JoinSettings(RhythmSettings(),
              MonteCarloSettings(4096, "target postures, drawn uniformly over the ranges (unused with targets_file or trajectory_samples)"))))),
          [](const Settings& s, const ProblemSpec&) { return std::make_unique<Compatibility>(s); },
          /*monte_carlo=*/true};
}

}  // namespace rehabopt::exoskeleton
