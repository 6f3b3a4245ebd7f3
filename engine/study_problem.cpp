#include "engine/study_problem.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <mutex>
#include <string>
#include <unordered_map>

#include <tbb/enumerable_thread_specific.h>

#include "engine/evaluation_ranks.hpp"

namespace rehabopt {

struct StudyProblem::ThreadInstances {
  // Per thread, one slot per evaluator of the study; filled for the kPerInstance ones.
  tbb::enumerable_thread_specific<std::vector<std::unique_ptr<Evaluator>>> of_thread;
};

struct StudyProblem::Prefetched {
  struct Value {
    PointValue value;
    double seconds;
  };
  std::mutex mutex;
  std::unordered_map<std::string, Value> of_point;  // by DesignKey

  bool Take(std::span<const double> x, Value& out) {
    std::lock_guard lock(mutex);
    const auto it = of_point.find(DesignKey(x));
    if (it == of_point.end()) return false;
    out = std::move(it->second);
    of_point.erase(it);
    return true;
  }
};

StudyProblem::StudyProblem(const Study& study, EvaluationStore* record, EvaluationRanks* ranks, SharedProblem shared)
    : study_(study), record_(record), ranks_(ranks), shared_(shared) {
  if (ranks_ && ranks_->size() > 1) prefetched_ = std::make_unique<Prefetched>();
  for (const EvaluatorUse& u : study.evaluators) {
    offsets_.push_back(num_outputs_);
    num_outputs_ += u.evaluator->num_outputs();
    const ThreadSafety ts = u.evaluator->thread_safety();
    thread_safe_ = thread_safe_ && ts != ThreadSafety::kNone;
    if (ts == ThreadSafety::kPerInstance && !instances_) instances_ = std::make_unique<ThreadInstances>();
    has_gradient_ = has_gradient_ && u.evaluator->has_gradient();
    monte_carlo_ = monte_carlo_ || u.spec->monte_carlo;
  }
}

StudyProblem::~StudyProblem() = default;

const Evaluator& StudyProblem::EvaluatorOf(std::size_t k) const {
  const EvaluatorUse& u = study_.evaluators[k];
  if (u.evaluator->thread_safety() != ThreadSafety::kPerInstance) return *u.evaluator;
  std::vector<std::unique_ptr<Evaluator>>& mine = instances_->of_thread.local();
  if (mine.empty()) mine.resize(study_.evaluators.size());
  // The settings were checked when the study was loaded: the factory makes the same evaluator.
  if (!mine[k]) mine[k] = u.spec->Make(u.settings, *study_.problem);
  return *mine[k];
}

std::vector<std::string> StudyProblem::variable_names() const {
  std::vector<std::string> n;
  for (const auto& d : study_.design) n.push_back(d.name);
  return n;
}

namespace {
Eigen::VectorXd Field(const std::vector<DesignVariable>& design, double DesignVariable::*field) {
  Eigen::VectorXd v(design.size());
  for (std::size_t i = 0; i < design.size(); ++i) v[i] = design[i].*field;
  return v;
}
}  // namespace

Eigen::VectorXd StudyProblem::lower() const { return Field(study_.design, &DesignVariable::lower); }
Eigen::VectorXd StudyProblem::upper() const { return Field(study_.design, &DesignVariable::upper); }
Eigen::VectorXd StudyProblem::initial() const { return Field(study_.design, &DesignVariable::initial); }

Eigen::VectorXd StudyProblem::constraint_lower() const {
  Eigen::VectorXd v(study_.constraints.size());
  for (std::size_t i = 0; i < study_.constraints.size(); ++i) v[i] = study_.constraints[i].lower;
  return v;
}

Eigen::VectorXd StudyProblem::constraint_upper() const {
  Eigen::VectorXd v(study_.constraints.size());
  for (std::size_t i = 0; i < study_.constraints.size(); ++i) v[i] = study_.constraints[i].upper;
  return v;
}

namespace {
// One evaluator at `params`, with its share of the Jacobian d outputs / dx when asked.
EvalStatus EvaluateOne(const Evaluator& e, const std::vector<double>& params, std::span<double> out,
                       Eigen::MatrixXd* jacobian, const Eigen::MatrixXd& dparams_dx, int offset) {
  if (!jacobian) return e.Eval(params, out);
  Eigen::MatrixXd dparams(e.num_outputs(), e.num_parameters());
  const EvalStatus status = e.EvalWithGradient(params, out, dparams);
  // Only the parameters that move with x: an infinite derivative in a fixed one stays out.
  for (Eigen::Index p = 0; p < dparams_dx.rows(); ++p) {
    if (!dparams_dx.row(p).isZero(0.0)) jacobian->middleRows(offset, e.num_outputs()) += dparams.col(p) * dparams_dx.row(p);
  }
  return status;
}
}  // namespace

void StudyProblem::Run(std::span<const double> x, PointValue& value, Eigen::MatrixXd* jacobian) const {
  value.outputs.assign(num_outputs_, 0.0);
  std::vector<double> params;
  if (std::string why = ParametersAt(study_, x, params); !why.empty()) {
    value.status = EvalStatus::Failure(std::move(why));
    return;
  }
  // d(parameters)/dx: the design variables' columns of the identity, the derived
  // parameters' rows by central differences of their expressions (cheap, and O(h^2)).
  Eigen::MatrixXd dparams_dx;
  if (jacobian) {
    jacobian->setZero(num_outputs_, static_cast<Eigen::Index>(x.size()));
    dparams_dx.setZero(static_cast<Eigen::Index>(params.size()), static_cast<Eigen::Index>(x.size()));
    for (std::size_t i = 0; i < study_.design.size(); ++i) dparams_dx(study_.design[i].parameter, i) = 1.0;
    if (study_.derived) {
      std::vector<double> xs(x.begin(), x.end()), up, down;
      for (std::size_t i = 0; i < xs.size(); ++i) {
        const double h = 1e-6 * std::max(1.0, std::abs(x[i]));
        xs[i] = x[i] + h;
        std::string why = ParametersAt(study_, xs, up);
        xs[i] = x[i] - h;
        if (why.empty()) why = ParametersAt(study_, xs, down);
        xs[i] = x[i];
        if (!why.empty()) {
          value.status = EvalStatus::Failure("the derivative of the derived parameters: " + why);
          return;
        }
        for (const DerivedParameter& d : study_.derived->derived()) {
          dparams_dx(d.parameter, i) = (up[d.parameter] - down[d.parameter]) / (2 * h);
        }
      }
    }
  }
  for (std::size_t k = 0; k < study_.evaluators.size(); ++k) {
    const Evaluator& e = EvaluatorOf(k);
    std::span<double> out(value.outputs.data() + offsets_[k], e.num_outputs());
    EvalStatus status = EvalStatus::Interrupted();
    try {
      status = EvaluateOne(e, params, out, jacobian, dparams_dx, offsets_[k]);
    } catch (const EvaluationInterrupted&) {  // a Monte-Carlo sum cut short: no value
    }
    if (!status.ok()) {
      value.status = status;
      return;
    }
  }
  value.status = EvalStatus::Ok();
  if (study_.residuals.empty()) {
    value.objective = value.outputs[OutputIndex(study_.objective)];
  } else {
    value.residuals.clear();
    value.objective = 0.0;
    for (const Residual& r : study_.residuals) {
      value.residuals.push_back((value.outputs[OutputIndex(r.metric)] - r.target) / r.scale);
      value.objective += value.residuals.back() * value.residuals.back();
    }
  }
  value.constraints.clear();
  for (const Constraint& c : study_.constraints) value.constraints.push_back(value.outputs[OutputIndex(c.metric)]);
}

namespace {
double SecondsSince(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

void StudyProblem::Prefetch(const std::vector<Eigen::VectorXd>& xs) const {
  if (!(prefetched_ && ranks_->Available())) return;
  std::vector<Eigen::VectorXd> to_compute;  // what the record does not serve
  for (const Eigen::VectorXd& x : xs) {
    if (!(record_ && record_->Has(std::span<const double>(x.data(), static_cast<std::size_t>(x.size()))))) {
      to_compute.push_back(x);
    }
  }
  // Fewer points than two per rank: each is evaluated by every rank together instead.
  if (to_compute.size() < 2 * static_cast<std::size_t>(ranks_->size())) return;
  const SpreadValues spread = ranks_->Evaluate(
      to_compute, [this](std::span<const double> x, PointValue& v) { Run(x, v, nullptr); }, thread_safe_);
  std::lock_guard lock(prefetched_->mutex);
  prefetched_->of_point.clear();  // what an interrupted batch left
  for (std::size_t i = 0; i < to_compute.size(); ++i) {
    if (!spread.done[i] || spread.values[i].status.interrupted()) continue;
    const std::span<const double> x(to_compute[i].data(), static_cast<std::size_t>(to_compute[i].size()));
    prefetched_->of_point[DesignKey(x)] = {spread.values[i], spread.seconds[i]};
  }
}

void StudyProblem::Evaluate(std::span<const double> x, PointValue& value) const {
  if (record_ && record_->Find(x, value)) return;
  if (Prefetched::Value p; prefetched_ && prefetched_->Take(x, p)) {
    value = std::move(p.value);
    if (record_) record_->Store(*this, x, value, p.seconds);
    return;
  }
  const auto t0 = std::chrono::steady_clock::now();
  if (RunHereOrTogether(x, value, nullptr) && record_) record_->Store(*this, x, value, SecondsSince(t0));
}

bool StudyProblem::RunHereOrTogether(std::span<const double> x, PointValue& value, Eigen::MatrixXd* jacobian) const {
  // Only Monte-Carlo sums are shared: any other evaluation is done here alone.
  if (!(monte_carlo_ && ranks_ && ranks_->Available())) {
    Run(x, value, jacobian);
    return !value.status.interrupted();
  }
  if (ranks_->EvaluateTogether(shared_, x, jacobian != nullptr, [&] { Run(x, value, jacobian); })) {
    return !value.status.interrupted();
  }
  value = PointValue{};
  value.status = EvalStatus::Failure("interrupted before every rank's share of the Monte-Carlo samples had come "
                                     "(not recorded: a resumed run computes it)");
  return false;
}

void StudyProblem::EvaluateWithGradient(std::span<const double> x, PointValue& value, PointDerivatives& d) const {
  // Recorded with the outputs' Jacobian, so that a resumed run serves it like a value.
  Eigen::MatrixXd jac;
  if (!(record_ && record_->FindWithJacobian(x, value, jac))) {
    const auto t0 = std::chrono::steady_clock::now();
    if (RunHereOrTogether(x, value, &jac) && record_) record_->Store(*this, x, value, SecondsSince(t0), &jac);
  }
  if (!value.status.ok()) return;
  for (std::size_t i = 0; i < study_.constraints.size(); ++i) {
    d.constraints.row(i) = jac.row(OutputIndex(study_.constraints[i].metric));
  }
  if (study_.residuals.empty()) {
    d.objective = jac.row(OutputIndex(study_.objective)).transpose();
    return;
  }
  d.objective.setZero();
  for (std::size_t k = 0; k < study_.residuals.size(); ++k) {
    d.residuals.row(k) = jac.row(OutputIndex(study_.residuals[k].metric)) / study_.residuals[k].scale;
    d.objective += 2.0 * value.residuals[k] * d.residuals.row(k).transpose();
  }
}

int StudyProblem::num_objectives() const {
  return study_.objectives.empty() ? 1 : static_cast<int>(study_.objectives.size());
}

std::vector<double> StudyProblem::MinimisedObjectives(const PointValue& value) const {
  if (study_.objectives.empty()) return OptimizationProblem::MinimisedObjectives(value);
  std::vector<double> f;
  for (const auto& [m, maximize] : study_.objectives) f.push_back((maximize ? -1.0 : 1.0) * value.outputs[OutputIndex(m)]);
  return f;
}

}  // namespace rehabopt
