#include "solvers/registry.hpp"

#include <functional>
#include <limits>
#include <sstream>

#include "solvers/nlopt_solver.hpp"
#include "solvers/sampling.hpp"
#if REHABOPT_HAVE_IPOPT
#include "solvers/ipopt_solver.hpp"
#endif
#if REHABOPT_HAVE_CERES
#include "solvers/ceres_solver.hpp"
#endif
#if REHABOPT_HAVE_PAGMO
#include "solvers/pagmo_solver.hpp"
#endif

namespace rehabopt {
namespace {
constexpr std::string_view kNloptPrefix = "nlopt:";
constexpr std::string_view kPagmoPrefix = "pagmo:";
using Options = std::map<std::string, SolverOptions::OptionValue>;

// The names of pagmo's algorithms as back-ends, in a sentence.
std::string PagmoNames() {
#if REHABOPT_HAVE_PAGMO
  std::string s;
  for (const auto& a : PagmoAlgorithms()) s += (s.empty() ? "pagmo:" : ", pagmo:") + std::string(a.name);
  return s;
#else
  return "pagmo:<algorithm> (not in this build)";
#endif
}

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

// pagmo's algorithms: named whether or not this build has them ("pagmo:<name>").
#if REHABOPT_HAVE_PAGMO
const PagmoAlgorithmInfo* Pagmo(std::string_view backend) {
  if (!backend.starts_with(kPagmoPrefix)) return nullptr;
  const PagmoAlgorithmInfo* info = FindPagmoAlgorithm(backend.substr(kPagmoPrefix.size()));
  if (!info) throw UnknownBackendError("unknown back-end '" + std::string(backend) + "'; the pagmo algorithms are " + PagmoNames());
  return info;
}
#else
const void* Pagmo(std::string_view backend) {
  if (!backend.starts_with(kPagmoPrefix)) return nullptr;
  throw BackendUnavailableError("back-end '" + std::string(backend) + "' is not available in this build: rebuild "
                                "with -DREHABOPT_WITH_PAGMO=ON (Debian package libpagmo-dev)");
}
#endif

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
  return s + ", " + PagmoNames();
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
  std::vector<BackendInfo> out{{"grid", "full-factorial grid over the design box (the papers' method)", true, "", {}},
                               {"lhs", "Latin hypercube sample of `samples` points (seeded)", true, "", {}},
                               {"sobol", "Sobol sequence of `samples` points, digitally shifted by the seed", true, "", {}},
                               {"points", "the designs listed in `points_file` (CSV)", true, "", {}},
                               {"multistart", "the `local` back-end from each of `samples` start points", true, "", {}}};
  for (const auto& b : OptionalBackends()) {
    out.push_back({b.name, b.description, static_cast<bool>(b.make), b.how_to_enable, {}});
  }
  for (const auto& a : NloptAlgorithms()) {
    out.push_back({"nlopt:" + std::string(a.name), std::string(a.description), true, "", {}});
  }
#if REHABOPT_HAVE_PAGMO
  const auto number = [](double v) {
    std::ostringstream os;
    os << v;
    return v == std::numeric_limits<double>::infinity() ? std::string("inf") : os.str();
  };
  const auto option_text = [&](const PagmoOptionInfo& o) {
    std::string text = std::string(o.name) + ": ";
    if (o.kind == PagmoOptionInfo::Kind::kText) {
      for (std::size_t i = 0; i < o.choices.size(); ++i) text += (i ? " | \"" : "\"") + std::string(o.choices[i]) + "\"";
    } else {
      text += (o.kind == PagmoOptionInfo::Kind::kInteger ? "integer " : "number ") + number(o.lowest) + " to " +
              number(o.highest);
    }
    return text + "; " + std::string(o.description);
  };
  for (const auto& a : PagmoAlgorithms()) {
    BackendInfo& b = out.emplace_back(BackendInfo{
        "pagmo:" + std::string(a.name),
        std::string(a.description) + (a.native_constraints ? "" : "; constraints: feasibility first"), true, "", {}});
    for (const PagmoOptionInfo& o : PagmoCommonOptions()) {
      if (o.name == "generations" && a.budget == PagmoAlgorithmInfo::Budget::kAnnealing) continue;
      std::string text = option_text(o);
      if (o.name == "population") {
        text += " (here at least " + std::to_string(a.min_population) +
                (a.population_multiple > 1 ? ", a multiple of " + std::to_string(a.population_multiple) : "") +
                "; default " + std::to_string(a.default_population) + ")";
      }
      b.options.push_back(text);
    }
    for (const PagmoOptionInfo& o : a.options) b.options.push_back(option_text(o));
    b.options.push_back(std::string("evaluations: ") +
                        (a.budget == PagmoAlgorithmInfo::Budget::kPerGeneration ? "population x (generations + 1)"
                         : a.budget == PagmoAlgorithmInfo::Budget::kOnePerGeneration
                             ? "population + generations"
                             : "population + n_T_adj x n_range_adj x bin_size x design variables") +
                        "; the run's budget unless max_evaluations is set");
  }
#else
  out.push_back({"pagmo:<algorithm>", "pagmo2's evolutionary and swarm algorithms", false,
                 "rebuild with -DREHABOPT_WITH_PAGMO=ON (Debian package libpagmo-dev)", {}});
#endif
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
#if REHABOPT_HAVE_PAGMO
  if (const auto* info = Pagmo(backend)) return PagmoSolver(*info).capabilities();
#else
  Pagmo(backend);
#endif
  return Nlopt(backend).capabilities;
}

std::string CheckBackendOptions(std::string_view backend, const Options& options) {
  if (const OptionalBackend* b = Optional(backend)) return b->check_options(options);
  if (IsSamplingBackend(backend) || backend == kMultiStart) {
    return options.empty() ? "" : "back-end '" + std::string(backend) + "' takes no options";
  }
#if REHABOPT_HAVE_PAGMO
  if (const auto* info = Pagmo(backend)) return CheckPagmoOptions(*info, options);
#else
  Pagmo(backend);
#endif
  return CheckNloptOptions(Nlopt(backend), options);
}

std::optional<long long> PlannedEvaluations(std::string_view backend, const Options& options, int variables) {
#if REHABOPT_HAVE_PAGMO
  if (backend.starts_with(kPagmoPrefix)) {
    if (const PagmoAlgorithmInfo* info = FindPagmoAlgorithm(backend.substr(kPagmoPrefix.size()))) {
      return PagmoPlannedEvaluations(*info, options, variables);
    }
  }
#else
  (void)backend, (void)options, (void)variables;
#endif
  return std::nullopt;
}

std::unique_ptr<Solver> MakeSolver(std::string_view backend) {
  if (const OptionalBackend* b = Optional(backend)) return b->make();
#if REHABOPT_HAVE_PAGMO
  if (const auto* info = Pagmo(backend)) return std::make_unique<PagmoSolver>(*info);
#else
  Pagmo(backend);
#endif
  return std::make_unique<NloptSolver>(Nlopt(backend));
}

}  // namespace rehabopt
