#pragma once
// Back-end names a study can ask for: "grid", "nlopt:<ALGORITHM>", and the names of
// back-ends this build does not have (reported as unavailable, not unknown).
#include <memory>
#include <stdexcept>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "solvers/solver.hpp"

namespace rehabopt {

struct BackendInfo {
  std::string name;
  std::string description;
  bool available;
  std::string how_to_enable;  // when not available
  std::vector<std::string> options;  // "name: kind, range; what it does" (pagmo's algorithms)
};
std::vector<BackendInfo> ListBackends();

class UnknownBackendError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};
class BackendUnavailableError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The back-ends that evaluate a fixed set of points, which a multi-start also takes its
// starts from; and the multi-start's name.
enum class Sampler { kGrid, kLhs, kSobol, kPoints };
std::optional<Sampler> SamplerNamed(std::string_view backend);  // "grid", "lhs", "sobol", "points"
inline constexpr std::string_view kMultiStart = "multistart";
inline bool IsSamplingBackend(std::string_view backend) { return SamplerNamed(backend).has_value(); }

// Capabilities of a back-end by name, without building it; throws the errors above.
SolverCapabilities BackendCapabilities(std::string_view backend);

// "" when the back-end accepts these options ([solver] options = {...}), else why not.
std::string CheckBackendOptions(std::string_view backend,
                                const std::map<std::string, SolverOptions::OptionValue>& options);

// How many evaluations a back-end makes when nothing stops it early, where its own options
// say (pagmo: population and generations); none for the others.
std::optional<long long> PlannedEvaluations(std::string_view backend,
                                            const std::map<std::string, SolverOptions::OptionValue>& options,
                                            int variables);

// Builds an optimiser back-end (sampling back-ends need their points: see sampling.hpp).
std::unique_ptr<Solver> MakeSolver(std::string_view backend);

}  // namespace rehabopt
