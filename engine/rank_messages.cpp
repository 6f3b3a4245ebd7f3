#include "engine/rank_messages.hpp"

namespace rehabopt {

void Bytes::Put(const PointValue& v) {
  Put(v.objective);
  Put(v.constraints);
  Put(v.residuals);
  Put(v.outputs);
  Put(static_cast<std::int64_t>(v.status.code));
  Put(v.status.message);
}

PointValue Bytes::Value() {
  PointValue v;
  v.objective = Double();
  v.constraints = Doubles();
  v.residuals = Doubles();
  v.outputs = Doubles();
  const std::int64_t code = Int();
  if (code != static_cast<std::int64_t>(EvalStatus::Code::kOk) &&
      code != static_cast<std::int64_t>(EvalStatus::Code::kNumericalFailure)) {
    throw std::runtime_error("bad message");
  }
  v.status.code = static_cast<EvalStatus::Code>(code);
  v.status.message = Text();
  return v;
}

Eigen::MatrixXd Bytes::Matrix() {
  const std::int64_t rows = Int();
  const std::vector<double> data = Doubles();
  if (rows < 0 || (rows == 0 ? !data.empty() : data.size() % static_cast<std::size_t>(rows) != 0)) {
    throw std::runtime_error("bad message");
  }
  const auto cols = rows == 0 ? 0 : static_cast<Eigen::Index>(data.size() / static_cast<std::size_t>(rows));
  return Eigen::Map<const Eigen::MatrixXd>(data.data(), static_cast<Eigen::Index>(rows), cols);
}

void Bytes::Put(const Evaluation& e) {
  Put(static_cast<std::int64_t>(e.index));
  Put(e.x);
  Put(e.value);
  Put(e.violation);
  Put(static_cast<std::int64_t>(e.feasible));
  Put(e.wall_seconds);
  Put(static_cast<std::int64_t>(e.for_gradient));
  Put(static_cast<std::int64_t>(e.start));
  Put(static_cast<std::int64_t>(e.attempts));
}

Evaluation Bytes::TakeEvaluation() {
  Evaluation e;
  e.index = static_cast<int>(Int());
  e.x = Doubles();
  e.value = Value();
  e.violation = Double();
  e.feasible = Int() != 0;
  e.wall_seconds = Double();
  e.for_gradient = Int() != 0;
  e.start = static_cast<int>(Int());
  e.attempts = static_cast<int>(Int());
  return e;
}

void Bytes::Put(const SolveResult& r) {
  Put(r.solver);
  Put(static_cast<std::int64_t>(r.termination));
  Put(r.message);
  Put(static_cast<std::int64_t>(r.best_index));
  Put(static_cast<std::int64_t>(r.num_evaluations));
  Put(r.wall_seconds);
  Put(static_cast<std::int64_t>(r.history.size()));
  for (const Evaluation& e : r.history) Put(e);
}

SolveResult Bytes::Result() {
  SolveResult r;
  r.solver = Text();
  const std::int64_t termination = Int();
  if (termination < 0 || termination > static_cast<std::int64_t>(Termination::kSolverFailure)) {
    throw std::runtime_error("bad message");
  }
  r.termination = static_cast<Termination>(termination);
  r.message = Text();
  r.best_index = static_cast<int>(Int());
  r.num_evaluations = static_cast<int>(Int());
  r.wall_seconds = Double();
  const std::int64_t n = Int();
  if (n < 0 || r.best_index < -1 || r.best_index >= n) throw std::runtime_error("bad message");
  for (std::int64_t i = 0; i < n; ++i) r.history.push_back(TakeEvaluation());
  return r;
}

}  // namespace rehabopt
