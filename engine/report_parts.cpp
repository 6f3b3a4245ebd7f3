#include "engine/report_parts.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>

#include "engine/files.hpp"
#include "engine/run.hpp"

namespace rehabopt::report {

std::string Label(const std::string& key) {
  const std::string plain = key.rfind("objective:", 0) == 0 ? key.substr(10) : key;
  const auto dot = plain.find('.');
  std::string text = WithUnitSymbol(dot == std::string::npos ? plain : plain.substr(dot + 1));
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
  r.summary = ReadRunSummary(file);
  // The plots show at most kMaxCloudPoints of a cloud: a big history is read thinned.
  if (fs::exists(dir / EvaluationRecord::kFileName)) r.history = ReadRecord(dir, "history", kMaxHistoryRows);
  return r;
}

std::string StudyId(const StudyResults& s) { return "study-" + s.summary.study.name; }

std::string StandardErrorKey(const std::string& metric, const NamedValues& metrics) {
  const std::string base = WithUnitSymbol(metric);  // "e.closure_area (m²)"
  const std::size_t unit_at = base.find(" (");
  const std::size_t stem = unit_at == std::string::npos ? metric.size() : unit_at;
  const std::string with_se = metric.substr(0, stem) + "_se" + metric.substr(stem);
  if (metrics.count(with_se)) return with_se;
  const auto dot = metric.find('.');
  if (dot != std::string::npos && metric.substr(dot + 1) == "fraction") {
    const std::string se = metric.substr(0, dot) + ".standard_error";
    if (metrics.count(se)) return se;
  }
  return "";
}

std::string MetricCell(const NamedValues& metrics, const std::string& metric) {
  const double v = ValueOr(metrics, metric);
  const std::string se = StandardErrorKey(metric, metrics);
  return se.empty() || std::isnan(v) ? CellText(v) : CellText(v) + " ± " + CellText(metrics.at(se));
}

double ValueOr(const NamedValues& values, const std::string& name, double none) {
  const auto it = values.find(name);
  return it == values.end() ? none : it->second;
}

bool IsStandardError(const std::string& metric, const NamedValues& metrics) {
  for (const auto& [k, v] : metrics) {
    if (k != metric && StandardErrorKey(k, metrics) == metric) return true;
  }
  return false;
}

std::string RunColour(std::size_t k) { return kPalette[k % std::size(kPalette)]; }

int RunOfPoint(const StudyResults& s, const SummaryPoint& point) {
  for (std::size_t k = 0; k < s.summary.runs.size(); ++k) {
    if (s.summary.runs[k].backend + " best" == point.label) return static_cast<int>(k);
  }
  return -1;
}

}  // namespace rehabopt::report
