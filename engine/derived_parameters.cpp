#include "engine/derived_parameters.hpp"

#include <muParser.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <map>

#include "engine/number_text.hpp"

namespace rehabopt {
namespace {

// While parsing, every name that is not a function or constant becomes a variable here.
struct NameCollector {
  std::deque<double> storage;  // stable addresses
  static double* Add(const char* /*name*/, void* self) {
    return &static_cast<NameCollector*>(self)->storage.emplace_back(0.0);
  }
};

// `a = b` assigns in muParser; a study's expression only computes a value.
int AssignmentAt(const std::string& e) {
  for (std::size_t i = 0; i < e.size(); ++i) {
    if (e[i] != '=') continue;
    const bool part_of_comparison = (i > 0 && std::string_view("<>!=").find(e[i - 1]) != std::string_view::npos) ||
                                    (i + 1 < e.size() && e[i + 1] == '=');
    if (!part_of_comparison) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace

ParsedExpression ParseExpression(const std::string& expression) {
  ParsedExpression out;
  if (expression.size() > kMaxExpressionLength) {
    out.error = "longer than " + std::to_string(kMaxExpressionLength) + " characters";
    return out;
  }
  // muParser reads a C string: a NUL would end the expression early, unseen.
  for (std::size_t i = 0; i < expression.size(); ++i) {
    if (static_cast<unsigned char>(expression[i]) < 0x20 || expression[i] == 0x7f) {
      out.error = "a control character (code " + std::to_string(static_cast<int>(expression[i])) + ")";
      out.position = static_cast<int>(i);
      return out;
    }
  }
  if (const int at = AssignmentAt(expression); at >= 0) {
    out.error = "'=' assigns; an expression gives a value (compare with '==')";
    out.position = at;
    return out;
  }
  try {
    NameCollector names;
    mu::Parser parser;
    parser.SetVarFactory(&NameCollector::Add, &names);
    parser.SetExpr(expression);
    for (const auto& [name, address] : parser.GetUsedVar()) out.names.push_back(name);
    parser.Eval();
    if (parser.GetNumResults() != 1) {
      out.error = "gives " + std::to_string(parser.GetNumResults()) + " values (separated by ','); write one";
      out.names.clear();
    }
  } catch (const mu::Parser::exception_type& e) {
    out.names.clear();
    out.error = e.GetMsg();
    out.position = e.GetPos();
  }
  return out;
}

std::string SortByDependency(std::vector<DerivedParameter>& derived) {
  std::map<int, std::size_t> by_parameter;  // parameter -> index in `derived`
  for (std::size_t i = 0; i < derived.size(); ++i) by_parameter[derived[i].parameter] = i;
  std::vector<int> state(derived.size(), 0);  // 0 new, 1 on the path, 2 done
  std::vector<std::size_t> order, path;
  std::string cycle;
  // Depth first; iterative would be no clearer, and the depth is at most the parameter count.
  auto visit = [&](auto&& self, std::size_t i) -> bool {
    if (state[i] == 2) return true;
    if (state[i] == 1) {
      const auto from = std::find(path.begin(), path.end(), i);
      for (auto it = from; it != path.end(); ++it) cycle += derived[*it].key + " -> ";
      cycle += derived[i].key;
      return false;
    }
    state[i] = 1;
    path.push_back(i);
    for (const auto& in : derived[i].inputs) {
      const auto d = by_parameter.find(in.parameter);
      if (d != by_parameter.end() && !self(self, d->second)) return false;
    }
    path.pop_back();
    state[i] = 2;
    order.push_back(i);
    return true;
  };
  for (std::size_t i = 0; i < derived.size(); ++i) {
    if (!visit(visit, i)) return cycle;
  }
  std::vector<DerivedParameter> sorted;
  for (std::size_t i : order) sorted.push_back(std::move(derived[i]));
  derived = std::move(sorted);
  return "";
}

// One parser per derived parameter, each bound to its own input values.
struct ParameterExpressions::Parsers {
  explicit Parsers(const std::vector<DerivedParameter>& derived) : parsers(derived.size()), inputs(derived.size()) {
    for (std::size_t k = 0; k < derived.size(); ++k) {
      inputs[k].assign(derived[k].inputs.size(), 0.0);  // sized once: the parser keeps their addresses
      for (std::size_t j = 0; j < derived[k].inputs.size(); ++j) {
        parsers[k].DefineVar(derived[k].inputs[j].name, &inputs[k][j]);
      }
      parsers[k].SetExpr(derived[k].expression);
    }
  }
  std::vector<mu::Parser> parsers;
  std::vector<std::vector<double>> inputs;
};

ParameterExpressions::ParameterExpressions(std::vector<DerivedParameter> derived) : derived_(std::move(derived)) {}
ParameterExpressions::~ParameterExpressions() = default;

std::unique_ptr<ParameterExpressions::Parsers> ParameterExpressions::Take() const {
  {
    const std::lock_guard lock(mutex_);
    if (!pool_.empty()) {
      auto p = std::move(pool_.back());
      pool_.pop_back();
      return p;
    }
  }
  return std::make_unique<Parsers>(derived_);
}

void ParameterExpressions::Give(std::unique_ptr<Parsers> parsers) const {
  const std::lock_guard lock(mutex_);
  pool_.push_back(std::move(parsers));
}

std::string ParameterExpressions::Evaluate(std::vector<double>& p, int* failed) const {
  std::unique_ptr<Parsers> parsers = Take();
  std::string why;
  for (std::size_t k = 0; k < derived_.size() && why.empty(); ++k) {
    const DerivedParameter& d = derived_[k];
    if (failed) *failed = static_cast<int>(k);
    for (std::size_t j = 0; j < d.inputs.size(); ++j) parsers->inputs[k][j] = p[d.inputs[j].parameter] / d.inputs[j].to_si;
    double v = NAN;
    try {
      v = parsers->parsers[k].Eval();
    } catch (const mu::Parser::exception_type& e) {
      why = "derived parameter " + d.key + " = \"" + d.expression + "\": " + e.GetMsg();
      break;
    }
    // The message, only when there is one to give.
    auto head = [&] {
      std::string h = "derived parameter " + d.key + " = \"" + d.expression + "\" = " + Num(v);
      for (std::size_t j = 0; j < d.inputs.size(); ++j) {
        h += (j ? ", " : " at ") + d.inputs[j].name + " = " + Num(parsers->inputs[k][j]);
      }
      return h;
    };
    if (!std::isfinite(v)) {
      why = head() + ": not a finite number";
    } else if (v * d.unit.to_si < d.lower - 1e-12 || v * d.unit.to_si > d.upper + 1e-12) {
      why = head() + ": outside the parameter's range [" + Num(d.lower / d.unit.to_si) + ", " +
            Num(d.upper / d.unit.to_si) + "]";
    } else {
      p[d.parameter] = v * d.unit.to_si;
    }
  }
  Give(std::move(parsers));
  return why;
}

}  // namespace rehabopt
