#include "solvers/ipopt_solver.hpp"

#include <IpIpoptApplication.hpp>
#include <IpTNLP.hpp>

#include <cmath>
#include <limits>

#include "solvers/point_cache.hpp"

namespace rehabopt {
namespace {
constexpr double kIpoptInf = 1e19;  // Ipopt's default nlp_lower/upper_bound_inf

double ToIpopt(double bound) {
  return std::isfinite(bound) ? bound : (bound > 0 ? kIpoptInf : -kIpoptInf);
}

// Sets one option; Ipopt says false for an unknown name or a value out of its range.
bool SetOption(Ipopt::OptionsList& list, const std::string& name, const SolverOptions::OptionValue& v) {
  if (const auto* i = std::get_if<std::int64_t>(&v)) {
    // TOML writes 1 for a number Ipopt wants as real: try both. An integer Ipopt::Index
    // cannot hold is no integer option's value (cast, 2^32 + 1 would be 1).
    const bool fits = *i >= std::numeric_limits<Ipopt::Index>::min() && *i <= std::numeric_limits<Ipopt::Index>::max();
    return (fits && list.SetIntegerValue(name, static_cast<Ipopt::Index>(*i))) ||
           list.SetNumericValue(name, static_cast<double>(*i));
  }
  if (const auto* d = std::get_if<double>(&v)) return list.SetNumericValue(name, *d);
  return list.SetStringValue(name, std::get<std::string>(v));
}

struct StatusInfo {
  Termination termination;
  const char* name;
};

StatusInfo FromIpopt(Ipopt::ApplicationReturnStatus s) {
  using namespace Ipopt;
  switch (s) {
    case Solve_Succeeded: return {Termination::kConverged, "Solve_Succeeded"};
    case Solved_To_Acceptable_Level: return {Termination::kConverged, "Solved_To_Acceptable_Level"};
    case Feasible_Point_Found: return {Termination::kConverged, "Feasible_Point_Found"};
    case Infeasible_Problem_Detected: return {Termination::kSolverFailure, "Infeasible_Problem_Detected"};
    case Search_Direction_Becomes_Too_Small: return {Termination::kRoundoffLimited, "Search_Direction_Becomes_Too_Small"};
    case Diverging_Iterates: return {Termination::kSolverFailure, "Diverging_Iterates"};
    case User_Requested_Stop: return {Termination::kSolverFailure, "User_Requested_Stop"};
    case Maximum_Iterations_Exceeded: return {Termination::kMaxIterations, "Maximum_Iterations_Exceeded"};
    case Maximum_CpuTime_Exceeded: return {Termination::kMaxTime, "Maximum_CpuTime_Exceeded"};
    case Restoration_Failed: return {Termination::kSolverFailure, "Restoration_Failed"};
    case Error_In_Step_Computation: return {Termination::kSolverFailure, "Error_In_Step_Computation"};
    case Not_Enough_Degrees_Of_Freedom: return {Termination::kSolverFailure, "Not_Enough_Degrees_Of_Freedom"};
    case Invalid_Problem_Definition: return {Termination::kSolverFailure, "Invalid_Problem_Definition"};
    case Invalid_Option: return {Termination::kSolverFailure, "Invalid_Option"};
    case Invalid_Number_Detected: return {Termination::kSolverFailure, "Invalid_Number_Detected"};
    case Unrecoverable_Exception: return {Termination::kSolverFailure, "Unrecoverable_Exception"};
    case NonIpopt_Exception_Thrown: return {Termination::kSolverFailure, "NonIpopt_Exception_Thrown"};
    case Insufficient_Memory: return {Termination::kSolverFailure, "Insufficient_Memory"};
    case Internal_Error: return {Termination::kSolverFailure, "Internal_Error"};
  }
  return {Termination::kSolverFailure, "unknown Ipopt status"};
}

class Tnlp final : public Ipopt::TNLP {
 public:
  explicit Tnlp(EvaluationContext& context)
      : context_(context), cache_(context), sign_(context.problem().maximize() ? -1.0 : 1.0) {}

  const PointCache& cache() const { return cache_; }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = context_.problem().num_variables();
    m = context_.problem().num_constraints();
    nnz_jac = n * m;  // dense
    nnz_h = 0;        // limited-memory Hessian
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Ipopt::Index n, double* x_l, double* x_u, Ipopt::Index m, double* g_l,
                       double* g_u) override {
    const OptimizationProblem& p = context_.problem();
    const Eigen::VectorXd lb = p.lower(), ub = p.upper(), cl = p.constraint_lower(), cu = p.constraint_upper();
    for (Ipopt::Index i = 0; i < n; ++i) x_l[i] = ToIpopt(lb[i]), x_u[i] = ToIpopt(ub[i]);
    for (Ipopt::Index i = 0; i < m; ++i) g_l[i] = ToIpopt(cl[i]), g_u[i] = ToIpopt(cu[i]);
    return true;
  }

  bool get_starting_point(Ipopt::Index n, bool init_x, double* x, bool init_z, double*, double*, Ipopt::Index,
                          bool init_lambda, double*) override {
    if (!init_x || init_z || init_lambda) return false;
    const Eigen::VectorXd x0 = context_.problem().initial();
    for (Ipopt::Index i = 0; i < n; ++i) x[i] = x0[i];
    return true;
  }

  bool eval_f(Ipopt::Index n, const double* x, bool, double& f) override {
    if (!cache_.At(x, n, false)) return false;
    f = sign_ * cache_.objective();
    return true;
  }

  bool eval_grad_f(Ipopt::Index n, const double* x, bool, double* grad) override {
    if (!cache_.At(x, n, true)) return false;
    for (Ipopt::Index i = 0; i < n; ++i) grad[i] = sign_ * cache_.gradient()[i];
    return true;
  }

  bool eval_g(Ipopt::Index n, const double* x, bool, Ipopt::Index m, double* g) override {
    if (!cache_.At(x, n, false)) return false;
    for (Ipopt::Index i = 0; i < m; ++i) g[i] = cache_.constraints()[i];
    return true;
  }

  bool eval_jac_g(Ipopt::Index n, const double* x, bool, Ipopt::Index m, Ipopt::Index, Ipopt::Index* rows,
                  Ipopt::Index* cols, double* values) override {
    if (values == nullptr) {  // structure: dense, row-major
      for (Ipopt::Index k = 0; k < m * n; ++k) rows[k] = k / n, cols[k] = k % n;
      return true;
    }
    if (!cache_.At(x, n, true)) return false;
    for (Ipopt::Index k = 0; k < m * n; ++k) values[k] = cache_.jacobian()(k / n, k % n);
    return true;
  }

  bool intermediate_callback(Ipopt::AlgorithmMode, Ipopt::Index, double, double, double, double, double, double,
                             double, double, Ipopt::Index, const Ipopt::IpoptData*,
                             Ipopt::IpoptCalculatedQuantities*) override {
    return !cache_.must_stop();
  }

  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index, const double*, const double*, const double*,
                         Ipopt::Index, const double*, const double*, double, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {}

 private:
  EvaluationContext& context_;
  PointCache cache_;
  double sign_;
};

}  // namespace

std::string CheckIpoptOptions(const std::map<std::string, SolverOptions::OptionValue>& options) {
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication(/*create_console_out=*/false);
  for (const auto& [name, value] : options) {
    // A study writes only into its results folder, and reads nothing beside the study file.
    if (name.find("file") != std::string::npos) {
      return "Ipopt option '" + name + "' names or writes a file, which a study may not do (results go to the "
             "results folder)";
    }
    const auto* text = std::get_if<std::string>(&value);
    // Ipopt accepts these values and fails only when it solves: say so at check time.
    if (name == "linear_solver" && !(text && *text == "mumps")) {
      return "Ipopt option linear_solver: this build has MUMPS only (Debian's Ipopt; the HSL and Pardiso solvers are "
             "not distributed with it): use \"mumps\" or leave it out";
    }
    // Values that need HSL routines Debian's Ipopt lacks: Ipopt prints "Abort" and ends the
    // process when it meets them, so every run and resume would die without a summary.
    if ((name == "nlp_scaling_method" && text && *text == "equilibration-based") ||
        (name == "linear_system_scaling" && text && *text == "mc19") ||
        (name == "dependency_detector" && text && *text != "none" && *text != "mumps")) {
      return "Ipopt option " + name + " = \"" + *text + "\" needs an HSL routine (MC19, MA28), which this build's "
             "Ipopt does not have (only MUMPS): leave it out or choose another value";
    }
    if (name == "warm_start_init_point" && !(text && *text == "no")) {
      return "Ipopt option warm_start_init_point: a warm start needs the multipliers of an earlier solve, which a "
             "study does not give Ipopt; leave it out (\"no\")";
    }
    if (name == "hessian_approximation" && !(text && *text == "limited-memory")) {
      return "Ipopt option hessian_approximation: rehabopt gives Ipopt first derivatives only, so it must be "
             "\"limited-memory\" (the default here)";
    }
    if (!SetOption(*app->Options(), name, value)) {
      return "Ipopt does not accept option '" + name + "' with that value (see Ipopt's option list)";
    }
  }
  return "";
}

void IpoptSolver::Validate(const OptimizationProblem&, const SolverOptions& options) const {
  const std::string why = CheckIpoptOptions(options.backend_options);
  if (!why.empty()) throw InvalidProblemError("ipopt: " + why);
}

SolveResult IpoptSolver::DoSolve(EvaluationContext& context) const {
  const SolverOptions& o = context.options();
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication();
  Ipopt::OptionsList& list = *app->Options();
  list.SetStringValue("hessian_approximation", "limited-memory");
  list.SetIntegerValue("print_level", 0);
  list.SetStringValue("sb", "yes");  // no banner
  if (o.max_time_seconds > 0) list.SetNumericValue("max_cpu_time", o.max_time_seconds);
  for (const auto& [name, value] : o.backend_options) SetOption(list, name, value);  // checked in Validate
  if (app->Initialize("") != Ipopt::Solve_Succeeded) {  // "": no ipopt.opt from the working folder
    return context.Finish(Termination::kSolverFailure, "Ipopt: initialisation failed");
  }
  Ipopt::SmartPtr<Tnlp> tnlp = new Tnlp(context);
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::GetRawPtr(tnlp));
  if (tnlp->cache().error()) std::rethrow_exception(tnlp->cache().error());
  if (context.stop()) return context.Finish(*context.stop(), context.stop_message());
  const StatusInfo info = FromIpopt(status);
  return context.Finish(info.termination, std::string("Ipopt: ") + info.name);
}

}  // namespace rehabopt
