#pragma once
// What the parts of `rehabopt report` share (engine/report.cpp, engine/report_plots.cpp):
// a study's results as loaded, labels with units, the HTML writer, the colours.
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/record.hpp"
#include "engine/run_summary.hpp"
#include "engine/svg_plot.hpp"
#include "problems/common/units.hpp"

namespace rehabopt::report {
using nlohmann::json;
namespace fs = std::filesystem;
using Points = std::vector<std::pair<double, double>>;
using Marker = SeriesStyle::Marker;

inline constexpr const char* kFeasible = "#1f77b4";
inline constexpr const char* kInfeasible = "#9a9a9a";
inline constexpr const char* kFailed = "#d62728";
inline constexpr const char* kOptimum = "#2ca02c";
inline constexpr const char* kReference = "#ff7f0e";
inline constexpr const char* kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                           "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
inline constexpr std::size_t kMaxCloudPoints = 4000;  // per plot: keeps the page light
inline constexpr std::int64_t kMaxHistoryRows = 200000;  // read of a record's history, thinned above

// An axis label from a key: "manipulability.min_abs_det" -> "min abs det [manipulability]",
// "workspace_area.closure_area_m2" -> "closure area (m²) [workspace_area]", "alpha_deg" -> "alpha (deg)".
std::string Label(const std::string& key);

struct Csv {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  int Col(const std::string& name) const {
    const auto it = std::find(columns.begin(), columns.end(), name);
    return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
  }
};

Csv ReadCsv(const fs::path& path);

// Every k-th point, so that at most `max` remain.
Points Thin(const Points& p, std::size_t max);

class Html {
 public:
  void Raw(const std::string& s) { os_ << s; }
  void Tag(const std::string& tag, const std::string& text, const std::string& attrs = "") {
    os_ << '<' << tag << (attrs.empty() ? "" : " " + attrs) << '>' << Escape(text) << "</" << tag << ">\n";
  }
  // The first row is the header, except in a key-value table (class "kv").
  void Table(const std::vector<std::vector<std::string>>& rows, const std::string& cls = "") {
    const bool header = cls != "kv";
    os_ << "<table" << (cls.empty() ? "" : " class=\"" + cls + "\"") << ">\n";
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const bool th = header && r == 0;
      os_ << "<tr>";
      for (const auto& c : rows[r]) os_ << (th ? "<th>" : "<td>") << Escape(c) << (th ? "</th>" : "</td>");
      os_ << "</tr>\n";
    }
    os_ << "</table>\n";
  }
  void Figure(const SvgPlot& plot, const std::string& caption) {
    if (plot.empty()) return;
    os_ << "<figure>" << plot.Render() << "<figcaption>" << Escape(caption) << "</figcaption></figure>\n";
  }
  std::string str() const { return os_.str(); }

 private:
  std::ostringstream os_;
};

// One results folder: its summary and, when it evaluated designs, its record's history.
struct StudyResults {
  fs::path dir;
  RunSummary summary;
  RecordTable history;
  int Col(const std::string& name) const {
    const auto it = std::find(history.columns.begin(), history.columns.end(), name);
    return it == history.columns.end() ? -1 : static_cast<int>(it - history.columns.begin());
  }
  double Value(const std::vector<json>& row, int col) const {
    return col >= 0 && row[col].is_number() ? row[col].get<double>() : NAN;
  }
};

// Throws RecordError for a folder without summary.json (a run that did not finish).
StudyResults Load(const fs::path& dir);
std::string StudyId(const StudyResults& s);

// The key of a metric's Monte-Carlo standard error among `metrics`, or "": the
// "<name>_se<unit>" sibling (closure_area_se_m2 of closure_area_m2), or the evaluator's
// "standard_error" for its "fraction".
std::string StandardErrorKey(const std::string& metric, const NamedValues& metrics);
// A metric's cell: its value, with "± SE" when it is a Monte-Carlo estimate; "-" without one.
std::string MetricCell(const NamedValues& metrics, const std::string& metric);
// Metrics that are another's standard error: shown with it, not on their own row.
bool IsStandardError(const std::string& metric, const NamedValues& metrics);
// A named value, or NaN when there is none.
double ValueOr(const NamedValues& values, const std::string& name, double none = NAN);

// The colour of run k in every plot of a study: its history panel, its best on the maps.
std::string RunColour(std::size_t k);
// The run whose best a reported point is ("<backend> best", in run order), or -1.
int RunOfPoint(const StudyResults& s, const SummaryPoint& point);

}  // namespace rehabopt::report
