// libFuzzer target: any bytes as the points_file of a two-variable study (alpha_deg in
// [0, 90], b_mm in [400, 1500]). The reader must return designs within the bounds or throw
// std::invalid_argument naming the line.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <numbers>
#include <string_view>

#include "engine/study.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using rehabopt::DesignVariable;
  static const std::vector<DesignVariable> design{
      {"alpha_deg", rehabopt::SplitUnitName("alpha_deg").unit, 0, 0.0, std::numbers::pi / 2, 0.5, std::nullopt},
      {"b_mm", rehabopt::SplitUnitName("b_mm").unit, 1, 0.4, 1.5, 1.0, std::nullopt}};
  try {
    const Eigen::MatrixXd points =
        rehabopt::ParsePointsCsv(std::string_view(reinterpret_cast<const char*>(data), size), design, "fuzz.csv");
    for (Eigen::Index k = 0; k < points.rows(); ++k) {
      for (Eigen::Index i = 0; i < points.cols(); ++i) {
        const double v = points(k, i);
        if (!(v >= design[i].lower && v <= design[i].upper)) std::abort();  // a design out of its bounds
      }
    }
  } catch (const std::invalid_argument&) {
  }
  return 0;
}
