#include "engine/report_parts.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "engine/files.hpp"
#include "engine/run.hpp"

namespace rehabopt::report {

std::string WithUnit(const std::string& name) {
  static const std::pair<const char*, const char*> units[] = {
      {"_deg_s2", "deg/s²"}, {"_deg_s", "deg/s"}, {"_deg", "deg"},   {"_rad", "rad"},     {"_mm_s2", "mm/s²"},
      {"_mm_s", "mm/s"},     {"_mm2", "mm²"},     {"_mm", "mm"},     {"_m_s2", "m/s²"},   {"_m_s", "m/s"},
      {"_m2", "m²"},         {"_m", "m"},         {"_N_m", "N·m"},   {"_N", "N"},         {"_kg_m2", "kg·m²"},
      {"_kg", "kg"},         {"_s", "s"}};
  for (const auto& [suffix, unit] : units) {
    const std::string s(suffix);
    if (name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0) {
      return name.substr(0, name.size() - s.size()) + " (" + unit + ")";
    }
  }
  return name;
}

std::string Label(const std::string& key) {
  const std::string plain = key.rfind("objective:", 0) == 0 ? key.substr(10) : key;
  const auto dot = plain.find('.');
  std::string text = WithUnit(dot == std::string::npos ? plain : plain.substr(dot + 1));
  const std::size_t unit = std::min(text.find(" ("), text.size());
  std::replace(text.begin(), text.begin() + static_cast<std::ptrdiff_t>(unit), '_', ' ');
  return dot == std::string::npos ? text : text + " [" + plain.substr(0, dot) + "]";
}

Csv ReadCsv(const fs::path& path) {
  Csv t;
  std::ifstream in(path);
  std::string line;
  if (!std::getline(in, line)) return t;
  std::stringstream header(line);
  for (std::string c; std::getline(header, c, ',');) t.columns.push_back(c);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream cells(line);
    for (std::string c; std::getline(cells, c, ',');) row.push_back(c.empty() ? NAN : std::strtod(c.c_str(), nullptr));
    row.resize(t.columns.size(), NAN);
    t.rows.push_back(std::move(row));
  }
  return t;
}

Points Thin(const Points& p, std::size_t max) {
  if (p.size() <= max) return p;
  Points out;
  const double step = static_cast<double>(p.size()) / static_cast<double>(max);
  for (std::size_t k = 0; k < max; ++k) out.push_back(p[static_cast<std::size_t>(static_cast<double>(k) * step)]);
  return out;
}

StudyResults Load(const fs::path& dir) {
  StudyResults r;
  r.dir = dir;
  const fs::path file = dir / "summary.json";
  if (!fs::exists(file)) {
    throw RecordError(dir.string() + ": no summary.json here; " +
                      (fs::exists(dir / EvaluationRecord::kFileName)
                           ? "the run did not finish: continue it with `rehabopt run --resume " + dir.string() + "`"
                           : "not a results folder"));
  }
  r.summary = ReadJsonFile(file);
  // The plots show at most kMaxCloudPoints of a cloud: a big history is read thinned.
  if (fs::exists(dir / EvaluationRecord::kFileName)) r.history = ReadRecord(dir, "history", kMaxHistoryRows);
  return r;
}

std::string StudyId(const StudyResults& s) { return "study-" + s.summary["study"]["name"].get<std::string>(); }

std::string StandardErrorKey(const std::string& metric, const json& metrics) {
  const std::string base = WithUnit(metric);  // "e.closure_area (m²)"
  const std::size_t unit_at = base.find(" (");
  const std::size_t stem = unit_at == std::string::npos ? metric.size() : unit_at;
  const std::string with_se = metric.substr(0, stem) + "_se" + metric.substr(stem);
  if (metrics.contains(with_se)) return with_se;
  const auto dot = metric.find('.');
  if (dot != std::string::npos && metric.substr(dot + 1) == "fraction") {
    const std::string se = metric.substr(0, dot) + ".standard_error";
    if (metrics.contains(se)) return se;
  }
  return "";
}

std::string MetricCell(const json& metrics, const std::string& metric) {
  const json v = metrics.value(metric, json());
  const std::string se = StandardErrorKey(metric, metrics);
  return se.empty() || !v.is_number() ? CellText(v) : CellText(v) + " ± " + CellText(metrics[se]);
}

bool IsStandardError(const std::string& metric, const json& metrics) {
  for (const auto& [k, v] : metrics.items()) {
    if (k != metric && StandardErrorKey(k, metrics) == metric) return true;
  }
  return false;
}

std::string RunColour(std::size_t k) { return kPalette[k % std::size(kPalette)]; }

int RunOfPoint(const StudyResults& s, const json& point) {
  const std::string label = point.value("label", std::string());
  for (std::size_t k = 0; k < s.summary["runs"].size(); ++k) {
    if (s.summary["runs"][k]["backend"].get<std::string>() + " best" == label) return static_cast<int>(k);
  }
  return -1;
}

}  // namespace rehabopt::report
