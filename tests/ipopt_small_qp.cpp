#include "ipopt_small_qp.hpp"

#include <IpIpoptApplication.hpp>

#include <mutex>
#include <IpTNLP.hpp>

#include <cmath>

namespace rehabopt::cable_robot {
namespace {

double Inf(double v) { return std::isfinite(v) ? v : (v > 0 ? 1e19 : -1e19); }

class QpNlp final : public Ipopt::TNLP {
 public:
  explicit QpNlp(const SmallQp& qp) : qp_(qp), x_(qp.x0) {}
  const Eigen::VectorXd& x() const { return x_; }

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = static_cast<Ipopt::Index>(qp_.h.size());
    m = static_cast<Ipopt::Index>(qp_.C.rows());
    nnz_jac = n * m;
    nnz_h = n;  // diagonal
    style = C_STYLE;
    return true;
  }
  bool get_bounds_info(Ipopt::Index n, double* xl, double* xu, Ipopt::Index m, double* gl, double* gu) override {
    for (Ipopt::Index i = 0; i < n; ++i) xl[i] = Inf(qp_.xl[i]), xu[i] = Inf(qp_.xu[i]);
    for (Ipopt::Index i = 0; i < m; ++i) gl[i] = Inf(qp_.cl[i]), gu[i] = Inf(qp_.cu[i]);
    return true;
  }
  bool get_starting_point(Ipopt::Index n, bool, double* x, bool, double*, double*, Ipopt::Index, bool, double*) override {
    for (Ipopt::Index i = 0; i < n; ++i) x[i] = qp_.x0[i];
    return true;
  }
  bool eval_f(Ipopt::Index n, const double* x, bool, double& f) override {
    const Eigen::Map<const Eigen::VectorXd> v(x, n);
    f = 0.5 * v.cwiseProduct(qp_.h).dot(v) + qp_.c.dot(v);
    return true;
  }
  bool eval_grad_f(Ipopt::Index n, const double* x, bool, double* g) override {
    const Eigen::Map<const Eigen::VectorXd> v(x, n);
    Eigen::Map<Eigen::VectorXd>(g, n) = v.cwiseProduct(qp_.h) + qp_.c;
    return true;
  }
  bool eval_g(Ipopt::Index n, const double* x, bool, Ipopt::Index m, double* g) override {
    Eigen::Map<Eigen::VectorXd>(g, m) = qp_.C * Eigen::Map<const Eigen::VectorXd>(x, n);
    return true;
  }
  bool eval_jac_g(Ipopt::Index n, const double*, bool, Ipopt::Index m, Ipopt::Index, Ipopt::Index* rows,
                  Ipopt::Index* cols, double* values) override {
    for (Ipopt::Index k = 0; k < m * n; ++k) {
      if (values) {
        values[k] = qp_.C(k / n, k % n);
      } else {
        rows[k] = k / n, cols[k] = k % n;
      }
    }
    return true;
  }
  bool eval_h(Ipopt::Index n, const double*, bool, double obj_factor, Ipopt::Index, const double*, bool,
              Ipopt::Index, Ipopt::Index* rows, Ipopt::Index* cols, double* values) override {
    for (Ipopt::Index i = 0; i < n; ++i) {
      if (values) {
        values[i] = obj_factor * qp_.h[i];
      } else {
        rows[i] = cols[i] = i;
      }
    }
    return true;
  }
  void finalize_solution(Ipopt::SolverReturn, Ipopt::Index n, const double* x, const double*, const double*,
                         Ipopt::Index, const double*, const double*, double, const Ipopt::IpoptData*,
                         Ipopt::IpoptCalculatedQuantities*) override {
    x_ = Eigen::Map<const Eigen::VectorXd>(x, n);
  }

 private:
  const SmallQp& qp_;
  Eigen::VectorXd x_;
};

}  // namespace

SmallQpResult SolveSmallQp(const SmallQp& qp) {
  // Debian's Ipopt solves with the sequential MUMPS, whose state is global: one solve at a
  // time in the process.
  static std::mutex one_at_a_time;
  const std::lock_guard lock(one_at_a_time);
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app = new Ipopt::IpoptApplication(/*create_console_out=*/false);
  Ipopt::OptionsList& o = *app->Options();
  o.SetIntegerValue("print_level", 0);
  o.SetStringValue("sb", "yes");
  o.SetNumericValue("tol", 1e-12);
  o.SetNumericValue("constr_viol_tol", 1e-12);
  o.SetNumericValue("bound_relax_factor", 0.0);  // the tension limits hold exactly
  o.SetStringValue("hessian_constant", "yes");
  o.SetStringValue("jac_c_constant", "yes");
  o.SetStringValue("jac_d_constant", "yes");
  SmallQpResult result;
  if (app->Initialize("") != Ipopt::Solve_Succeeded) {  // "": no ipopt.opt from the working folder
    result.message = "Ipopt could not be initialised";
    return result;
  }
  Ipopt::SmartPtr<QpNlp> nlp = new QpNlp(qp);
  const Ipopt::ApplicationReturnStatus status = app->OptimizeTNLP(Ipopt::GetRawPtr(nlp));
  result.x = nlp->x();
  result.solved = status == Ipopt::Solve_Succeeded || status == Ipopt::Solved_To_Acceptable_Level;
  result.infeasible = status == Ipopt::Infeasible_Problem_Detected;
  result.message = "Ipopt status " + std::to_string(static_cast<int>(status));
  return result;
}

SmallQp TensionMarginLp(const Eigen::MatrixXd& s, const Eigen::VectorXd& w, const Eigen::VectorXd& t_min,
                        const Eigen::VectorXd& t_max) {
  const auto n = static_cast<int>(s.rows()), m = static_cast<int>(s.cols());
  SmallQp lp;
  lp.h = Eigen::VectorXd::Zero(m + 1);
  lp.c = Eigen::VectorXd::Zero(m + 1);
  lp.c[m] = -1.0;
  lp.C = Eigen::MatrixXd::Zero(n + 2 * m, m + 1);
  lp.C.topLeftCorner(n, m) = s;
  lp.cl.resize(n + 2 * m), lp.cu.resize(n + 2 * m);
  lp.cl.head(n) = w, lp.cu.head(n) = w;
  for (int i = 0; i < m; ++i) {
    lp.C(n + i, i) = 1, lp.C(n + i, m) = -1, lp.cl[n + i] = t_min[i], lp.cu[n + i] = INFINITY;
    lp.C(n + m + i, i) = 1, lp.C(n + m + i, m) = 1, lp.cl[n + m + i] = -INFINITY, lp.cu[n + m + i] = t_max[i];
  }
  lp.xl = Eigen::VectorXd::Constant(m + 1, -INFINITY);
  lp.xu = Eigen::VectorXd::Constant(m + 1, INFINITY);
  lp.xu[m] = 0.5 * (t_max - t_min).minCoeff();
  lp.x0.resize(m + 1);
  lp.x0.head(m) = 0.5 * (t_min + t_max);
  lp.x0[m] = 0.0;
  return lp;
}

SmallQp MinimumNormQp(const Eigen::MatrixXd& s, const Eigen::VectorXd& w, const Eigen::VectorXd& t_min,
                      const Eigen::VectorXd& t_max, const Eigen::VectorXd& start) {
  const auto m = s.cols();
  SmallQp qp;
  qp.h = Eigen::VectorXd::Ones(m);
  qp.c = Eigen::VectorXd::Zero(m);
  qp.C = s;
  qp.cl = w, qp.cu = w;
  qp.xl = t_min;
  qp.xu = t_max;
  qp.x0 = start;
  return qp;
}

}  // namespace rehabopt::cable_robot
