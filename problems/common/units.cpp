#include "problems/common/units.hpp"

#include <array>
#include <numbers>

namespace rehabopt {
namespace {
constexpr std::array<Unit, 4> kUnits{{
    {"deg", Quantity::kAngle, std::numbers::pi / 180.0},
    {"rad", Quantity::kAngle, 1.0},
    {"mm", Quantity::kLength, 1e-3},
    {"m", Quantity::kLength, 1.0},
}};
constexpr Unit kNone{"", Quantity::kDimensionless, 1.0};
}  // namespace

std::string_view QuantityName(Quantity q) {
  switch (q) {
    case Quantity::kDimensionless: return "dimensionless";
    case Quantity::kAngle: return "angle";
    case Quantity::kLength: return "length";
  }
  return "?";
}

UnitName SplitUnitName(std::string_view name) {
  const auto pos = name.rfind('_');
  if (pos != std::string_view::npos && pos > 0) {
    const std::string_view suffix = name.substr(pos + 1);
    for (const Unit& u : kUnits) {
      if (u.suffix == suffix) return {std::string(name.substr(0, pos)), u};
    }
  }
  return {std::string(name), kNone};
}

Unit DisplayUnit(Quantity q) {
  switch (q) {
    case Quantity::kAngle: return kUnits[0];
    case Quantity::kLength: return kUnits[2];
    case Quantity::kDimensionless: break;
  }
  return kNone;
}

std::string WithUnit(std::string_view base, const Unit& unit) {
  std::string out(base);
  if (!unit.suffix.empty()) {
    out += '_';
    out += unit.suffix;
  }
  return out;
}

std::string AcceptedSpellings(std::string_view base, Quantity q) {
  if (q == Quantity::kDimensionless) return std::string(base);
  std::string out;
  for (const Unit& u : kUnits) {
    if (u.quantity != q) continue;
    if (!out.empty()) out += " or ";
    out += WithUnit(base, u);
  }
  return out;
}

}  // namespace rehabopt
