#pragma once
// Numbers as the engine's messages, resolved studies and tables write them.
#include <cstdio>
#include <string>

namespace rehabopt {

// 10 significant digits: "0.3", "1e-06", "1234.5678".
inline std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}

// 15: what a double converted from SI and back can be trusted to (-30, not -29.999999999999996).
inline std::string Num15(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.15g", v);
  return buf;
}

}  // namespace rehabopt
