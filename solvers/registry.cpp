#include "solvers/registry.hpp"

#include <functional>

#include "solvers/nlopt_solver.hpp"
#include "solvers/sampling.hpp"
#if REHABOPT_HAVE_IPOPT
#include "solvers/ipopt_solver.hpp"
#endif
#if REHABOPT_HAVE_CERES
#include "solvers/ceres_solver.hpp"
#endif

namespace rehabopt {
namespace {
constexpr std::string_view kNloptPrefix = "nlopt:";
using Options = std::map<std::string, SolverOptions::OptionValue>;

// Back-ends a build may leave out (Drake's no_nlopt pattern): when left out, `make` is
// empty and `how_to_enable` says how to get it; the names stay known.
struct OptionalBackend {
  std::string name;
  std::string description;
  std::function<std::unique_ptr<Solver>()> make;
  std::function<std::string(const Options&)> check_options;
  std::string how_to_enable;
};

const std::vector<OptionalBackend>& OptionalBackends() {
  static const std::vector<OptionalBackend> list{
#if REHABOPT_HAVE_IPOPT
      {"ipopt", "interior-point NLP solver (Ipopt 3.11), limited-memory Hessian; constraints",
       [] { return std::make_unique<IpoptSolver>(); }, CheckIpoptOptions, ""},
#else
      {"ipopt", "interior-point NLP solver (Ipopt 3.11)", nullptr, nullptr,
       "rebuild with -DREHABOPT_WITH_IPOPT=ON (Debian package coinor-libipopt-dev)"},
#endif
#if REHABOPT_HAVE_CERES
      {"ceres", "Ceres 2.1 trust-region least squares ([[residual]] studies); bounds only",
       [] { return std::make_unique<CeresSolver>(); }, CheckCeresOptions, ""},
#else
      {"ceres", "Ceres 2.1 least squares", nullptr, nullptr,
       "rebuild with -DREHABOPT_WITH_CERES=ON (Debian package libceres-dev)"},
#endif
  };
  return list;
}

// The optional back-end of that name, built in; throws when it is left out; null when the
// name is not one of them.
const OptionalBackend* Optional(std::string_view backend) {
  for (const OptionalBackend& b : OptionalBackends()) {
    if (b.name != backend) continue;
    if (!b.make) throw BackendUnavailableError("back-end '" + b.name + "' is not available in this build: " + b.how_to_enable);
    return &b;
  }
  return nullptr;
}

std::string ValidNames() {
  std::string s = "grid, lhs, sobol, points, multistart";
  for (const auto& b : OptionalBackends()) s += ", " + b.name;
  for (const auto& a : NloptAlgorithms()) s += ", nlopt:" + std::string(a.name);
  return s;
}

const NloptAlgorithmInfo& Nlopt(std::string_view backend) {
  const NloptAlgorithmInfo* info = nullptr;
  if (backend.starts_with(kNloptPrefix)) info = FindNloptAlgorithm(backend.substr(kNloptPrefix.size()));
  if (!info) {
    throw UnknownBackendError("unknown back-end '" + std::string(backend) + "'; valid choices: " + ValidNames());
  }
  return *info;
}
}  // namespace

std::vector<BackendInfo> ListBackends() {
  std::vector<BackendInfo> out{{"grid", "full-factorial grid over the design box (the papers' method)", true, ""},
                               {"lhs", "Latin hypercube sample of `samples` points (seeded)", true, ""},
                               {"sobol", "Sobol sequence of `samples` points, digitally shifted by the seed", true, ""},
                               {"points", "the designs listed in `points_file` (CSV)", true, ""},
                               {"multistart", "the `local` back-end from each of `samples` start points", true, ""}};
  for (const auto& b : OptionalBackends()) {
    out.push_back({b.name, b.description, static_cast<bool>(b.make), b.how_to_enable});
  }
  for (const auto& a : NloptAlgorithms()) {
    out.push_back({"nlopt:" + std::string(a.name), std::string(a.description), true, ""});
  }
  return out;
}

std::optional<Sampler> SamplerNamed(std::string_view backend) {
  if (backend == "grid") return Sampler::kGrid;
  if (backend == "lhs") return Sampler::kLhs;
  if (backend == "sobol") return Sampler::kSobol;
  if (backend == "points") return Sampler::kPoints;
  return std::nullopt;
}

SolverCapabilities BackendCapabilities(std::string_view backend) {
  if (IsSamplingBackend(backend)) return SamplingSolver(std::string(backend), GridPoints({})).capabilities();
  if (const OptionalBackend* b = Optional(backend)) return b->make()->capabilities();
  return Nlopt(backend).capabilities;
}

std::string CheckBackendOptions(std::string_view backend, const Options& options) {
  if (const OptionalBackend* b = Optional(backend)) return b->check_options(options);
  if (IsSamplingBackend(backend) || backend == kMultiStart) {
    return options.empty() ? "" : "back-end '" + std::string(backend) + "' takes no options";
  }
  return CheckNloptOptions(Nlopt(backend), options);
}

std::unique_ptr<Solver> MakeSolver(std::string_view backend) {
  if (const OptionalBackend* b = Optional(backend)) return b->make();
  return std::make_unique<NloptSolver>(Nlopt(backend));
}

}  // namespace rehabopt
