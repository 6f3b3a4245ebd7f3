#include "problems/cable_robot/tension_lp.hpp"

#include <glpk.h>

#include <memory>
#include <mutex>
#include <vector>

namespace rehabopt::cable_robot {

bool GlpkIsThreadLocal() {
  static const bool tls = glp_config("TLS") != nullptr;
  return tls;
}

namespace {
// GLPK's per-thread environment lives until glp_free_env: called as each thread that used
// it ends (the main thread at exit), so that threads coming and going leak nothing.
struct ThreadEnvironment {
  ~ThreadEnvironment() { glp_free_env(); }
};
}  // namespace

MarginLpResult SolveMarginLp(const Eigen::MatrixXd& s, const Eigen::VectorXd& w, const Eigen::VectorXd& t_min,
                             const Eigen::VectorXd& t_max) {
  static std::mutex one_at_a_time;  // only for a GLPK without thread-local storage
  std::unique_lock lock(one_at_a_time, std::defer_lock);
  if (GlpkIsThreadLocal()) {
    static thread_local ThreadEnvironment environment;
    (void)environment;  // constructed in this thread, so destroyed when it ends
  } else {
    lock.lock();
  }
  glp_term_out(GLP_OFF);  // GLPK prints to stdout, per thread, unless told not to
  const int n = static_cast<int>(s.rows()), m = static_cast<int>(s.cols());
  const std::unique_ptr<glp_prob, void (*)(glp_prob*)> lp(glp_create_prob(), glp_delete_prob);
  glp_prob* p = lp.get();
  glp_set_obj_dir(p, GLP_MAX);
  glp_add_cols(p, m + 1);  // T_1..T_m, then s
  for (int j = 1; j <= m; ++j) glp_set_col_bnds(p, j, GLP_FR, 0.0, 0.0);
  glp_set_col_bnds(p, m + 1, GLP_UP, 0.0, 0.5 * (t_max - t_min).minCoeff());
  glp_set_obj_coef(p, m + 1, 1.0);
  glp_add_rows(p, n + 2 * m);
  // GLPK's triplets are 1-based; entry 0 is unused.
  std::vector<int> ia{0}, ja{0};
  std::vector<double> ar{0.0};
  auto add = [&](int row, int col, double v) { ia.push_back(row), ja.push_back(col), ar.push_back(v); };
  for (int k = 1; k <= n; ++k) {
    glp_set_row_bnds(p, k, GLP_FX, w[k - 1], w[k - 1]);
    for (int j = 1; j <= m; ++j) {
      if (s(k - 1, j - 1) != 0.0) add(k, j, s(k - 1, j - 1));
    }
  }
  for (int i = 1; i <= m; ++i) {
    glp_set_row_bnds(p, n + i, GLP_LO, t_min[i - 1], 0.0);  // T_i - s >= t_min_i
    add(n + i, i, 1.0), add(n + i, m + 1, -1.0);
    glp_set_row_bnds(p, n + m + i, GLP_UP, 0.0, t_max[i - 1]);  // T_i + s <= t_max_i
    add(n + m + i, i, 1.0), add(n + m + i, m + 1, 1.0);
  }
  glp_load_matrix(p, static_cast<int>(ia.size()) - 1, ia.data(), ja.data(), ar.data());
  glp_scale_prob(p, GLP_SF_AUTO);
  glp_smcp options;
  glp_init_smcp(&options);
  options.msg_lev = GLP_MSG_OFF;
  MarginLpResult r;
  if (const int code = glp_simplex(p, &options); code != 0) {
    r.message = "GLPK's simplex stopped with code " + std::to_string(code);
    return r;
  }
  if (glp_get_status(p) != GLP_OPT) {
    r.message = "GLPK found no optimum (status " + std::to_string(glp_get_status(p)) + ")";
    return r;
  }
  r.solved = true;
  r.margin = glp_get_obj_val(p);
  r.tensions.resize(m);
  for (int j = 1; j <= m; ++j) r.tensions[j - 1] = glp_get_col_prim(p, j);
  return r;
}

}  // namespace rehabopt::cable_robot
