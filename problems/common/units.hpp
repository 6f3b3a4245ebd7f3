#pragma once
// Units as study files and reports write them: a name ends in its unit (`alpha_deg`,
// `a_mm`, `t_max_N`, `peak_speed_mm_s`). Everything inside rehabopt is SI (rad, m); these helpers convert at the edge.
#include <optional>
#include <string>
#include <string_view>

namespace rehabopt {

enum class Quantity {
  kDimensionless,
  kAngle,
  kLength,
  kArea,
  kVolume,
  kForce,
  kTorque,
  kMass,
  kInertia,
  kSpeed,
  kAcceleration,
  kAngularSpeed,
  kAngularAcceleration,
  kTime,
};

std::string_view QuantityName(Quantity q);

struct Unit {
  std::string_view suffix;  // "deg", "mm", "N", "mm_s", ...; empty for dimensionless
  Quantity quantity;
  double to_si;  // SI value = value * to_si
  std::string_view symbol;  // as reports print it: "mm/s²", "N·m"
};

// A name split into its base and its unit suffix ("alpha_deg" -> "alpha", deg). A name
// without a known suffix is dimensionless.
struct UnitName {
  std::string base;
  Unit unit;
};
UnitName SplitUnitName(std::string_view name);

// An SI value in `unit`, for what rehabopt writes: the decimal of at most 15 significant
// digits that converts back (value * to_si) to exactly `si` when there is one, else the
// quotient itself. So a design the user wrote as 30 deg shows as 30, not as the quotient
// 29.999999999999996, and a computed value keeps every digit it has.
double FromSi(double si, const Unit& unit);

// The unit reports use for a quantity (deg, mm, m2, N, N_m, kg, kg_m2, mm_s, mm_s2, ...).
Unit DisplayUnit(Quantity q);

// The name of `base` written in `unit` ("alpha" + deg -> "alpha_deg").
std::string WithUnit(std::string_view base, const Unit& unit);

// "alpha_deg" -> "alpha (deg)", "workspace_area.closure_area_m2" -> "workspace_area.closure_area (m²)";
// a name without a unit as it is.
std::string WithUnitSymbol(std::string_view name);

// Every spelling a quantity accepts, for error messages ("alpha_deg or alpha_rad").
std::string AcceptedSpellings(std::string_view base, Quantity q);

}  // namespace rehabopt
