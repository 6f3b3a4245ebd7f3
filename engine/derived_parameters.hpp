#pragma once
// Derived parameters: a [problem] parameter written as an expression of the others,
//   b_mm = "1.5 * a_mm"        f_mm = "e_mm"        gh_height_mm = "shoulder_offset_mm * tan(beta_rad)"
// Each name in an expression is a parameter (design variable, fixed or derived) in the unit
// its name states; the value is in the unit of the key. Expressions are muParser's
// (libmuparser-dev); docs/study-format.md lists what they may use.
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "problems/common/units.hpp"

namespace rehabopt {

// The longest expression a study may write (StudyLimits' spirit: every size is bounded).
inline constexpr std::size_t kMaxExpressionLength = 1000;

struct DerivedParameter {
  std::string key;         // as written, with its unit: "b_mm"
  int parameter = -1;      // the problem parameter it sets
  Unit unit;               // of `key`: the expression's value is in it
  double lower = 0, upper = 0;  // the parameter's physical range (SI)
  std::string expression;  // as written
  struct Input {
    std::string name;  // as the expression writes it: "a_mm"
    int parameter;     // whose value (SI) / to_si it stands for
    double to_si;
  };
  std::vector<Input> inputs;
  // Not written by the study: a parameter left to its default (ParameterSpec::default_from),
  // derived as a copy of another. Not recorded or summarised (its source is).
  bool by_default = false;
};

// What parsing an expression found: the names it uses, or why it does not parse, with the
// 0-based position of the offending character in the expression.
struct ParsedExpression {
  std::vector<std::string> names;
  std::string error;
  int position = -1;
};
ParsedExpression ParseExpression(const std::string& expression);

// Orders `derived` so that each comes after the derived parameters it uses; a cycle is
// returned as its path ("b_mm -> c_mm -> b_mm"), and `derived` is then left as it was.
std::string SortByDependency(std::vector<DerivedParameter>& derived);

// The derived parameters of a study, evaluated at a design. Safe to call from many threads at
// once: a muParser instance is not, so each call takes a set of parsers of its own from a pool.
class ParameterExpressions {
 public:
  // `derived` in dependency order (SortByDependency), each expression parsed fine.
  explicit ParameterExpressions(std::vector<DerivedParameter> derived);
  ~ParameterExpressions();
  ParameterExpressions(const ParameterExpressions&) = delete;
  ParameterExpressions& operator=(const ParameterExpressions&) = delete;

  const std::vector<DerivedParameter>& derived() const { return derived_; }

  // Sets the derived entries of `p` (SI) from the others. Returns "" or why not: a value
  // that is not finite or outside the parameter's range, with the expression and its inputs;
  // `failed` gets the index (in derived()) of the one that failed.
  std::string Evaluate(std::vector<double>& p, int* failed = nullptr) const;

 private:
  struct Parsers;
  std::unique_ptr<Parsers> Take() const;
  void Give(std::unique_ptr<Parsers> parsers) const;

  std::vector<DerivedParameter> derived_;
  mutable std::mutex mutex_;
  mutable std::vector<std::unique_ptr<Parsers>> pool_;
};

}  // namespace rehabopt
