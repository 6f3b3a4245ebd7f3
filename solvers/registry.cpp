#include "solvers/registry.hpp"

#include "solvers/sampling.hpp"
#include "solvers/ipopt_solver.hpp"
#include "solvers/nlopt_solver.hpp"

namespace rehabopt {
namespace {
constexpr std::string_view kNloptPrefix = "nlopt:";

// Known back-ends that this build does not contain yet.
const std::vector<BackendInfo>& Unavailable() {
  static const std::vector<BackendInfo> list{
      {"ceres", "least-squares solver (Ceres 2.1)", false,
       "not built into this version of rehabopt; use nlopt:LD_SLSQP meanwhile"},
  };
  return list;
}

std::string ValidNames() {
  std::string s = "grid, lhs, sobol, points, multistart, ipopt";
  for (const auto& a : NloptAlgorithms()) s += ", nlopt:" + std::string(a.name);
  return s;
}

const NloptAlgorithmInfo& Nlopt(std::string_view backend) {
  // (ipopt and grid are handled by the callers)
  for (const BackendInfo& b : Unavailable()) {
    if (b.name == backend) {
      throw BackendUnavailableError("back-end '" + b.name + "' is not available: " + b.how_to_enable);
    }
  }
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
                               {"multistart", "the `local` back-end from each of `samples` start points", true, ""},
                               {"ipopt", "interior-point NLP solver (Ipopt 3.11), limited-memory Hessian; constraints", true, ""}};
  for (const auto& a : NloptAlgorithms()) {
    out.push_back({"nlopt:" + std::string(a.name), std::string(a.description), true, ""});
  }
  for (const auto& b : Unavailable()) out.push_back(b);
  return out;
}

SolverCapabilities BackendCapabilities(std::string_view backend) {
  if (IsSamplingBackend(backend)) return SamplingSolver(std::string(backend), GridPoints({})).capabilities();
  if (backend == "ipopt") return IpoptSolver().capabilities();
  return Nlopt(backend).capabilities;
}

bool IsSamplingBackend(std::string_view backend) {
  return backend == "grid" || backend == "lhs" || backend == "sobol" || backend == "points";
}

std::string CheckBackendOptions(std::string_view backend,
                                const std::map<std::string, SolverOptions::OptionValue>& options) {
  if (backend == "ipopt") return CheckIpoptOptions(options);
  if (!options.empty()) return "back-end '" + std::string(backend) + "' takes no options";
  return "";
}

std::unique_ptr<Solver> MakeSolver(std::string_view backend) {
  if (backend == "ipopt") return std::make_unique<IpoptSolver>();
  return std::make_unique<NloptSolver>(Nlopt(backend));
}

}  // namespace rehabopt
