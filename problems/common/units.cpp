#include "problems/common/units.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>

namespace rehabopt {
namespace {
// The first unit of each quantity is the one reports use.
constexpr std::array<Unit, 20> kUnits{{
    {"deg", Quantity::kAngle, std::numbers::pi / 180.0, "deg"},
    {"rad", Quantity::kAngle, 1.0, "rad"},
    {"mm", Quantity::kLength, 1e-3, "mm"},
    {"m", Quantity::kLength, 1.0, "m"},
    {"m2", Quantity::kArea, 1.0, "m²"},
    {"mm2", Quantity::kArea, 1e-6, "mm²"},
    {"m3", Quantity::kVolume, 1.0, "m³"},
    {"N", Quantity::kForce, 1.0, "N"},
    {"N_m", Quantity::kTorque, 1.0, "N·m"},
    {"kg", Quantity::kMass, 1.0, "kg"},
    {"kg_m2", Quantity::kInertia, 1.0, "kg·m²"},
    {"mm_s", Quantity::kSpeed, 1e-3, "mm/s"},
    {"m_s", Quantity::kSpeed, 1.0, "m/s"},
    {"mm_s2", Quantity::kAcceleration, 1e-3, "mm/s²"},
    {"m_s2", Quantity::kAcceleration, 1.0, "m/s²"},
    {"deg_s", Quantity::kAngularSpeed, std::numbers::pi / 180.0, "deg/s"},
    {"rad_s", Quantity::kAngularSpeed, 1.0, "rad/s"},
    {"deg_s2", Quantity::kAngularAcceleration, std::numbers::pi / 180.0, "deg/s²"},
    {"rad_s2", Quantity::kAngularAcceleration, 1.0, "rad/s²"},
    {"s", Quantity::kTime, 1.0, "s"},
}};
constexpr Unit kNone{"", Quantity::kDimensionless, 1.0, ""};
}  // namespace

std::string_view QuantityName(Quantity q) {
  switch (q) {
    case Quantity::kDimensionless: return "dimensionless";
    case Quantity::kAngle: return "angle";
    case Quantity::kLength: return "length";
    case Quantity::kArea: return "area";
    case Quantity::kVolume: return "volume";
    case Quantity::kForce: return "force";
    case Quantity::kTorque: return "torque";
    case Quantity::kMass: return "mass";
    case Quantity::kInertia: return "moment of inertia";
    case Quantity::kSpeed: return "speed";
    case Quantity::kAcceleration: return "acceleration";
    case Quantity::kAngularSpeed: return "angular speed";
    case Quantity::kAngularAcceleration: return "angular acceleration";
    case Quantity::kTime: return "time";
  }
  return "?";
}

UnitName SplitUnitName(std::string_view name) {
  // The longest suffix wins: "a_mm_s" is a speed, not a time.
  const Unit* best = nullptr;
  for (const Unit& u : kUnits) {
    const std::size_t n = u.suffix.size();
    if (name.size() > n + 1 && name.substr(name.size() - n) == u.suffix && name[name.size() - n - 1] == '_' &&
        (!best || n > best->suffix.size())) {
      best = &u;
    }
  }
  if (!best) return {std::string(name), kNone};
  return {std::string(name.substr(0, name.size() - best->suffix.size() - 1)), *best};
}

Unit DisplayUnit(Quantity q) {
  for (const Unit& u : kUnits) {
    if (u.quantity == q) return u;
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

std::string WithUnitSymbol(std::string_view name) {
  const UnitName split = SplitUnitName(name);
  if (split.unit.suffix.empty()) return std::string(name);
  return split.base + " (" + std::string(split.unit.symbol) + ")";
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

double FromSi(double si, const Unit& unit) {
  const double quotient = si / unit.to_si;
  if (unit.to_si == 1.0 || !std::isfinite(quotient)) return quotient;
  char text[32];
  std::snprintf(text, sizeof text, "%.15g", quotient);
  const double shorter = std::strtod(text, nullptr);
  return shorter * unit.to_si == si ? shorter : quotient;
}

}  // namespace rehabopt
