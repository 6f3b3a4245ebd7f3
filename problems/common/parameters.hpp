#pragma once
// A robot model's study parameters: each model declares its list next to the function that
// turns a parameter vector (SI, in that order) into its geometry, so the two cannot drift.
#include <optional>
#include <span>
#include <stdexcept>
#include <string>
#include <string_view>

#include "problems/common/units.hpp"

namespace rehabopt {

struct ParameterSpec {
  std::string name;  // without unit suffix
  Quantity quantity;
  double lower;  // physically meaningful range, SI
  double upper;
  std::string description;
  // A parameter a study may leave out: it then takes this parameter's value (a cable's
  // tension limit, the common one). Empty: the study must give it.
  std::string default_from = {};
  // A parameter a study may leave out that then takes this value (SI; a joint stop, Table
  // 3's); study.resolved.toml writes it.
  std::optional<double> default_value = {};
};

// A parameter vector must have the model's length: "expected 6 parameters, got 4".
inline void CheckParameterCount(std::span<const double> p, std::size_t expected, std::string_view model) {
  if (p.size() != expected) {
    throw std::invalid_argument(std::string(model) + ": expected " + std::to_string(expected) + " parameters, got " +
                                std::to_string(p.size()));
  }
}

}  // namespace rehabopt
