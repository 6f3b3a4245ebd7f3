#include "engine/report.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include <nlohmann/json.hpp>

#include "engine/files.hpp"
#include "engine/record.hpp"
#include "engine/run.hpp"
#include "engine/svg_plot.hpp"
#include "evaluators/analysis.hpp"

namespace rehabopt {
namespace {
using nlohmann::json;
namespace fs = std::filesystem;
using Points = std::vector<std::pair<double, double>>;
using Marker = SeriesStyle::Marker;

constexpr const char* kFeasible = "#1f77b4";
constexpr const char* kInfeasible = "#9a9a9a";
constexpr const char* kFailed = "#d62728";
constexpr const char* kOptimum = "#2ca02c";
constexpr const char* kReference = "#ff7f0e";
constexpr const char* kPalette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                    "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
constexpr std::size_t kMaxCloudPoints = 4000;  // per plot: keeps the page light
constexpr std::int64_t kMaxHistoryRows = 200000;  // read of a record's history, thinned above


// "alpha_deg" -> "alpha (deg)", "workspace_area.closure_area_m2" -> "workspace_area.closure_area (m²)".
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

// The unit part of a column name ("q3_deg_s" -> "deg_s"), for grouping trajectory columns,
// and what columns in that unit are.
const std::pair<const char*, const char*> kTrajectoryUnits[] = {
    {"deg_s2", "angular accelerations (deg/s²)"}, {"deg_s", "angular speeds (deg/s)"}, {"deg", "angles (deg)"},
    {"mm_s2", "accelerations (mm/s²)"},           {"mm_s", "speeds (mm/s)"},           {"mm", "positions and lengths (mm)"},
    {"N_m", "moments (N·m)"},                      {"N", "forces (N)"}};

std::string UnitOf(const std::string& name) {
  for (const auto& [u, what] : kTrajectoryUnits) {
    const std::string s = std::string("_") + u;
    if (name.size() > s.size() && name.compare(name.size() - s.size(), s.size(), s) == 0) return u;
  }
  return "";
}

std::string QuantityOf(const std::string& unit) {
  for (const auto& [u, what] : kTrajectoryUnits) {
    if (unit == u) return what;
  }
  return unit;
}

struct Csv {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  int Col(const std::string& name) const {
    const auto it = std::find(columns.begin(), columns.end(), name);
    return it == columns.end() ? -1 : static_cast<int>(it - columns.begin());
  }
};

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

// Every k-th point, so that at most `max` remain; says how many were kept.
Points Thin(const Points& p, std::size_t max) {
  if (p.size() <= max) return p;
  Points out;
  const double step = static_cast<double>(p.size()) / static_cast<double>(max);
  for (std::size_t k = 0; k < max; ++k) out.push_back(p[static_cast<std::size_t>(static_cast<double>(k) * step)]);
  return out;
}

// The outline of a star-shaped point set: the farthest point from the centroid in each
// 5-degree sector, joined in angle order.
Points RadialBoundary(const Points& p) {
  if (p.size() < 3) return {};
  double cx = 0, cy = 0;
  for (const auto& [x, y] : p) cx += x, cy += y;
  cx /= static_cast<double>(p.size()), cy /= static_cast<double>(p.size());
  constexpr int kSectors = 72;
  std::vector<std::pair<double, std::pair<double, double>>> far(kSectors, {-1.0, {0, 0}});
  for (const auto& [x, y] : p) {
    const double a = std::atan2(y - cy, x - cx);
    int s = static_cast<int>((a + M_PI) / (2 * M_PI) * kSectors);
    s = std::clamp(s, 0, kSectors - 1);
    const double r = std::hypot(x - cx, y - cy);
    if (r > far[s].first) far[s] = {r, {x, y}};
  }
  Points out;
  for (const auto& [r, pt] : far) {
    if (r >= 0) out.push_back(pt);
  }
  return out;
}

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
  json summary;
  RecordTable history;
  int Col(const std::string& name) const {
    const auto it = std::find(history.columns.begin(), history.columns.end(), name);
    return it == history.columns.end() ? -1 : static_cast<int>(it - history.columns.begin());
  }
  double Value(const std::vector<json>& row, int col) const {
    return col >= 0 && row[col].is_number() ? row[col].get<double>() : NAN;
  }
};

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

void Header(Html& h, const StudyResults& s) {
  const json& st = s.summary["study"];
  h.Tag("h2", st["name"].get<std::string>(), "id=\"" + Escape(StudyId(s)) + "\"");
  if (!st.value("description", std::string()).empty()) h.Tag("p", st["description"].get<std::string>());
  std::vector<std::vector<std::string>> rows{{"problem", st["problem"]}};
  rows.push_back({"study file", st["file"]});
  rows.push_back({"results folder", s.dir.string()});
  rows.push_back({"rehabopt", st["rehabopt_version"]});
  rows.push_back({"seed", CellText(st["seed"])});
  rows.push_back({"threads", CellText(st["threads"])});
  rows.push_back({"started (UTC)", st["started_utc"]});
  if (s.summary.contains("record")) {
    const json& r = s.summary["record"];
    rows.push_back({"evaluations computed / served from the record",
                    CellText(r["computed"]) + " / " + CellText(r["served_from_record"])});
  }
  if (s.summary.value("interrupted", false)) rows.push_back({"status", "interrupted: resume it to finish"});
  h.Table(rows, "kv");
  if (s.summary["runs"].empty()) return;
  std::vector<std::vector<std::string>> runs{
      {"back-end", "termination", "message", "evaluations", "failed", "wall time (s)", "best objective", "feasible"}};
  for (const json& r : s.summary["runs"]) {
    const json best = r.value("best", json::object());
    runs.push_back({r["backend"], r["termination_text"], r["message"], CellText(r["evaluations"]),
                    CellText(r["failed_evaluations"]), CellText(r["wall_time_s"]), CellText(best.value("objective", json())),
                    CellText(best.value("feasible", json()))});
  }
  h.Tag("h3", "Runs");
  h.Table(runs);
}

// Where each reported point lies within each design variable's bounds.
void DesignAgainstBounds(Html& h, const StudyResults& s) {
  const json& vars = s.summary["design_variables"];
  if (vars.empty() || s.summary["points"].empty()) return;
  h.Tag("h3", "Design variables against their bounds");
  h.Raw("<table class=\"bounds\"><tr><th>variable</th><th>lower</th><th>upper</th>");
  for (const json& p : s.summary["points"]) h.Raw("<th>" + Escape(p["label"]) + "</th>");
  h.Raw("</tr>\n");
  for (const json& d : vars) {
    const std::string name = d["name"];
    const double lo = d["lower"], hi = d["upper"];
    h.Raw("<tr><td>" + Escape(WithUnit(name)) + "</td><td>" + CellText(lo) + "</td><td>" + CellText(hi) + "</td>");
    for (const json& p : s.summary["points"]) {
      const double v = p["design"].value(name, NAN);
      const double share = hi > lo ? std::clamp((v - lo) / (hi - lo), 0.0, 1.0) : 0.5;
      const bool at_bound = hi > lo && (share < 1e-6 || share > 1 - 1e-6);
      char bar[400];
      std::snprintf(bar, sizeof bar,
                    "<svg width=\"90\" height=\"10\"><rect x=\"0\" y=\"3\" width=\"90\" height=\"4\" fill=\"#ddd\"/>"
                    "<rect x=\"%.1f\" y=\"0\" width=\"3\" height=\"10\" fill=\"%s\"/></svg>",
                    share * 87, p.value("reference", false) ? kReference : kOptimum);
      h.Raw("<td>" + CellText(v) + (at_bound ? " (at bound)" : "") + "<br>" + bar + "</td>");
    }
    h.Raw("</tr>\n");
  }
  h.Raw("</table>\n");
}

std::vector<std::vector<std::string>> PointTable(const StudyResults& s) {
  std::vector<std::vector<std::string>> rows{{"quantity"}};
  const json& points = s.summary["points"];
  for (const json& p : points) rows[0].push_back(p["label"]);
  auto add = [&](const std::string& name, auto cell) {
    std::vector<std::string> row{name};
    for (const json& p : points) row.push_back(cell(p));
    rows.push_back(row);
  };
  for (const json& d : s.summary["design_variables"]) {
    const std::string n = d["name"];
    add(WithUnit(n), [&](const json& p) { return CellText(p["design"].value(n, json())); });
  }
  add("objective: " + s.summary["objective"]["sense"].get<std::string>() + " " +
          WithUnit(s.summary["objective"]["metric"]),
      [](const json& p) { return CellText(p.value("objective", json())); });
  add("feasible", [](const json& p) { return CellText(p.value("feasible", json())); });
  for (std::size_t i = 0; i < s.summary["constraints"].size(); ++i) {
    const json& c = s.summary["constraints"][i];
    add("constraint " + WithUnit(c["metric"]) + " in [" + CellText(c["lower"]) + ", " + CellText(c["upper"]) + "]",
        [&](const json& p) {
          if (!p.contains("constraints")) return std::string("-");
          const json& pc = p["constraints"][i];
          return CellText(pc["value"]) + (pc["satisfied"].get<bool>() ? "" : " (violated)");
        });
  }
  std::set<std::string> metrics;
  for (const json& p : points) {
    const json m = p.value("metrics", json::object());  // items() must not outlive its json
    for (const auto& [k, v] : m.items()) metrics.insert(k);
  }
  for (const auto& m : metrics) {
    add(WithUnit(m), [&](const json& p) { return CellText(p.value("metrics", json::object()).value(m, json())); });
  }
  return rows;
}

// Objective by evaluation, per run, with the best feasible value so far.
void HistoryPlot(Html& h, const StudyResults& s) {
  const int run = s.Col("run"), probe = s.Col("finite_difference_probe"), idx = s.Col("index"),
            feas = s.Col("feasible"), backend = s.Col("backend");
  const std::string objective = "objective:" + s.summary["objective"]["metric"].get<std::string>();
  const int obj = s.Col(objective);
  if (run < 0 || obj < 0 || s.history.rows.empty()) return;
  const bool maximize = s.summary["objective"]["sense"] == "maximize";
  SvgPlot plot("Objective history", "evaluation", WithUnit(s.summary["objective"]["metric"]));
  std::map<std::int64_t, std::pair<std::string, std::array<Points, 3>>> by_run;  // feasible, infeasible, best so far
  std::map<std::int64_t, double> best, last;  // per run: best feasible so far, last evaluation
  for (const auto& row : s.history.rows) {
    if (row[probe].get<int>() != 0) continue;
    const std::int64_t r = row[run];
    auto& [name, series] = by_run[r];
    name = row[backend];
    const double x = row[idx].get<double>(), y = s.Value(row, obj);
    if (!std::isfinite(y)) continue;
    const bool f = row[feas].get<int>() != 0;
    series[f ? 0 : 1].push_back({x, y});
    last[r] = x;
    if (f && (!best.count(r) || (maximize ? y > best[r] : y < best[r]))) {
      // The best so far as a step line: its corners only.
      if (best.count(r)) series[2].push_back({x, best[r]});
      best[r] = y;
      series[2].push_back({x, y});
    }
  }
  std::size_t k = 0;
  for (auto& [r, named] : by_run) {
    auto& [name, series] = named;
    if (best.count(r)) series[2].push_back({last[r], best[r]});
    const std::string colour = kPalette[k++ % std::size(kPalette)];
    plot.Add(name + ": feasible", Thin(series[0], kMaxCloudPoints), {Marker::kDot, colour, 1.8, 0, false, 0.6});
    if (!series[1].empty()) {
      plot.Add(name + ": infeasible", Thin(series[1], kMaxCloudPoints), {Marker::kCircle, colour, 2.2, 0, false, 0.35});
    }
    plot.Add(name + ": best feasible so far", series[2], {Marker::kNone, colour, 1, 1.6});
  }
  h.Figure(plot, (s.history.stride > 1 ? "Every " + std::to_string(s.history.stride) + "th evaluation of " +
                                              std::to_string(s.history.total_rows) + ", of every run"
                                        : std::string("Every evaluation of every run")) +
                     " (finite-difference probes left out); the line is the best feasible objective found so far" +
                     (s.history.stride > 1 ? " among them." : "."));
}

// The design space, one plot per pair of design variables (up to four variables), or the
// objective along the one variable: feasible, infeasible and failed evaluations, the optimum
// of each run and the reference.
void DesignMaps(Html& h, const StudyResults& s) {
  const json& vars = s.summary["design_variables"];
  const int feas = s.Col("feasible"), status = s.Col("status"), probe = s.Col("finite_difference_probe");
  if (vars.empty() || vars.size() > 4 || feas < 0 || s.history.rows.empty()) return;
  std::vector<std::string> names;
  for (const json& d : vars) names.push_back(d["name"]);
  const std::string objective = "objective:" + s.summary["objective"]["metric"].get<std::string>();
  auto plot_pair = [&](const std::string& xn, const std::string& yn, bool y_is_objective) {
    const int xc = s.Col(xn), yc = s.Col(y_is_objective ? objective : yn);
    const std::string y_label = y_is_objective ? WithUnit(s.summary["objective"]["metric"]) : WithUnit(yn);
    SvgPlot plot("Design space: " + (y_is_objective ? "objective" : yn) + " against " + xn, WithUnit(xn), y_label);
    Points feasible, infeasible, failed;
    for (const auto& row : s.history.rows) {
      if (row[probe].get<int>() != 0) continue;
      const std::pair<double, double> pt{s.Value(row, xc), s.Value(row, yc)};
      if (row[status] != "ok") {
        if (!y_is_objective) failed.push_back(pt);
      } else {
        (row[feas].get<int>() != 0 ? feasible : infeasible).push_back(pt);
      }
    }
    plot.Add("infeasible", Thin(infeasible, kMaxCloudPoints), {Marker::kCircle, kInfeasible, 2.2, 0, false, 0.6});
    plot.Add("feasible", Thin(feasible, kMaxCloudPoints), {Marker::kDot, kFeasible, 2.2, 0, false, 0.75});
    if (!failed.empty()) plot.Add("evaluation failed", failed, {Marker::kCross, kFailed, 3, 0, false, 0.9});
    for (const json& p : s.summary["points"]) {
      const bool ref = p.value("reference", false);
      const double x = p["design"].value(xn, NAN);
      const double y = y_is_objective ? p.value("objective", NAN) : p["design"].value(yn, NAN);
      plot.Add(p["label"], {{x, y}}, {ref ? Marker::kDiamond : Marker::kStar, ref ? kReference : kOptimum, ref ? 7.0 : 9.0});
    }
    // The bounds, and 3 % beyond them so that an optimum on a bound stays visible.
    for (const json& d : vars) {
      const double lo = d["lower"], hi = d["upper"], pad = 0.03 * (hi - lo);
      if (d["name"] == xn) plot.XRange(lo - pad, hi + pad);
      if (!y_is_objective && d["name"] == yn) plot.YRange(lo - pad, hi + pad);
    }
    h.Figure(plot, y_is_objective ? "The objective at every evaluated design; stars: each run's best, diamond: the "
                                    "reference."
                                  : "Every evaluated design (probes left out): the feasible ones show the feasible "
                                    "region; stars: each run's best, diamond: the reference (the paper's choice).");
  };
  if (names.size() == 1) {
    plot_pair(names[0], "", true);
    return;
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    for (std::size_t j = i + 1; j < names.size(); ++j) plot_pair(names[i], names[j], false);
  }
}

// The first two objectives: every feasible evaluation, the infeasible ones, the front.
void ParetoPlot(Html& h, const StudyResults& s) {
  if (!s.summary.contains("pareto")) return;
  const json& p = s.summary["pareto"];
  if (p["objectives"].size() < 2) return;
  const std::string a = p["objectives"][0]["metric"], b = p["objectives"][1]["metric"];
  const int ca = s.Col(a), cb = s.Col(b), feas = s.Col("feasible"), status = s.Col("status");
  SvgPlot plot("Pareto front", WithUnit(a) + " (" + p["objectives"][0]["sense"].get<std::string>() + ")",
               WithUnit(b) + " (" + p["objectives"][1]["sense"].get<std::string>() + ")");
  Points feasible, infeasible;
  for (const auto& row : s.history.rows) {
    if (row[status] != "ok") continue;
    (row[feas].get<int>() != 0 ? feasible : infeasible).push_back({s.Value(row, ca), s.Value(row, cb)});
  }
  Points front;
  for (const json& m : p["front"]) front.push_back({m["objectives"][a], m["objectives"][b]});
  plot.Add("infeasible", Thin(infeasible, kMaxCloudPoints), {Marker::kCross, kInfeasible, 2, 0, false, 0.5});
  plot.Add("feasible, dominated", Thin(feasible, kMaxCloudPoints), {Marker::kDot, "#9ecae1", 2, 0, false, 0.7});
  plot.Add("Pareto front (" + std::to_string(front.size()) + " designs)", front, {Marker::kDot, kFailed, 2.6, 1.2});
  for (const json& pt : s.summary["points"]) {
    if (!pt.value("reference", false) || !pt.contains("metrics")) continue;
    plot.Add(pt["label"], {{pt["metrics"].value(a, NAN), pt["metrics"].value(b, NAN)}},
             {Marker::kDiamond, kReference, 7});
  }
  h.Figure(plot, "Every evaluation in the space of the first two objectives: the front (non-dominated feasible "
                 "designs) joined, dominated feasible designs light, infeasible ones as crosses.");
}

// An analysis table as plots, by what its columns are.
void AnalysisPlots(Html& h, const fs::path& dir, const std::string& file, const std::string& title) {
  const Csv t = ReadCsv(dir / file);
  if (t.rows.empty()) return;
  const int x = t.Col("x_mm"), y = t.Col("y_mm"), z = t.Col("z_mm"), time = t.Col("t_s");
  auto column = [&](int cx, int cy, int only_col = -1, double only = 0) {
    Points p;
    for (const auto& r : t.rows) {
      if (only_col >= 0 && r[only_col] != only) continue;
      p.push_back({r[cx], r[cy]});
    }
    return p;
  };
  if (x >= 0 && y >= 0 && z >= 0) {
    // A point cloud: three projections; split by a group column (e.g. offset) when there is one.
    const int group = t.Col("offset");
    std::set<double> groups;
    if (group >= 0) {
      for (const auto& r : t.rows) groups.insert(r[group]);
    }
    const std::pair<int, int> views[] = {{x, y}, {x, z}, {y, z}};
    for (const auto& [a, b] : views) {
      SvgPlot plot(title + ": " + t.columns[b].substr(0, 1) + " against " + t.columns[a].substr(0, 1),
                   WithUnit(t.columns[a]), WithUnit(t.columns[b]), 420, 380);
      plot.EqualAspect();
      if (groups.size() > 1) {
        std::size_t k = 0;
        for (double g : groups) {
          plot.Add("offset = " + CellText(g), Thin(column(a, b, group, g), kMaxCloudPoints / 2),
                   {Marker::kDot, kPalette[k++ % std::size(kPalette)], 1.2, 0, false, 0.45});
        }
      } else {
        plot.Add("", Thin(column(a, b), kMaxCloudPoints), {Marker::kDot, kFeasible, 1.2, 0, false, 0.45});
      }
      h.Figure(plot, file + ": projection of " + std::to_string(t.rows.size()) + " points (at most " +
                         std::to_string(kMaxCloudPoints) + " drawn).");
    }
    return;
  }
  if (x >= 0 && y >= 0 && time < 0) {
    // A planar workspace slice: the samples inside, and the boundary of each workspace.
    std::vector<int> members;
    for (const char* m : {"paper", "closure", "feasible"}) {
      if (t.Col(m) >= 0) members.push_back(t.Col(m));
    }
    if (members.empty()) return;
    SvgPlot plot(title, "x (mm)", "y (mm)", 460, 420);
    plot.EqualAspect();
    std::size_t k = 0;
    for (int m : members) {
      const Points inside = column(x, y, m, 1.0);
      const std::string colour = kPalette[k++ % std::size(kPalette)];
      plot.Add("", Thin(inside, kMaxCloudPoints / members.size()), {Marker::kDot, colour, 1.0, 0, false, 0.25});
      plot.Add(t.columns[m] + " workspace (" + std::to_string(inside.size()) + " samples)", RadialBoundary(inside),
               {Marker::kNone, colour, 1, 1.8, true});
    }
    h.Figure(plot, file + ": the Monte-Carlo samples inside each workspace and its boundary (the farthest sample "
                          "in each 5-degree sector around the centre).");
    return;
  }
  if (time == 0) {
    // A trajectory: one plot per unit (angles, speeds, accelerations; lengths, ...).
    std::map<std::string, std::vector<int>> by_unit;
    std::vector<std::string> order;
    for (std::size_t c = 1; c < t.columns.size(); ++c) {
      const std::string u = UnitOf(t.columns[c]);
      if (u.empty()) continue;
      if (!by_unit.count(u)) order.push_back(u);
      by_unit[u].push_back(static_cast<int>(c));
    }
    for (const auto& u : order) {
      const auto& cols = by_unit[u];
      SvgPlot plot(title + ": " + QuantityOf(u), "t (s)", QuantityOf(u));
      std::size_t k = 0;
      for (int c : cols) {
        const std::string n = t.columns[c].substr(0, t.columns[c].size() - u.size() - 1);
        plot.Add(n, column(time, c), {Marker::kNone, kPalette[k++ % std::size(kPalette)], 1, 1.4});
      }
      h.Figure(plot, file + ": " + std::to_string(cols.size()) + " columns of " + QuantityOf(u) + ".");
    }
  }
}

void Analyses(Html& h, const StudyResults& s) {
  if (!s.summary.contains("analyses")) return;
  h.Tag("h3", "Analyses");
  for (const json& a : s.summary["analyses"]) {
    const std::string kind = a["kind"];
    h.Tag("h4", a.value("name", kind) + " at " + a["at"].get<std::string>());
    if (const AnalysisSpec* spec = FindAnalysis(kind)) h.Tag("p", spec->description, "class=\"note\"");
    if (a.contains("error")) {
      h.Tag("p", "failed: " + a["error"].get<std::string>(), "class=\"error\"");
      continue;
    }
    std::vector<std::vector<std::string>> rows;
    for (const auto& [k, v] : a["values"].items()) rows.push_back({WithUnit(k), CellText(v)});
    if (!rows.empty()) h.Table(rows, "kv");
    for (const json& f : a["files"]) AnalysisPlots(h, s.dir, f, kind);
  }
}

// Across studies: each study's best feasible point and its reference, side by side.
std::vector<std::vector<std::string>> Comparison(const std::vector<StudyResults>& studies) {
  struct Column {
    std::string title;
    const json* point;
    const StudyResults* study;
  };
  std::vector<Column> cols;
  for (const StudyResults& s : studies) {
    const bool maximize = s.summary["objective"]["sense"] == "maximize";
    const json* best = nullptr;
    for (const json& p : s.summary["points"]) {
      if (p.value("reference", false) || !p.value("feasible", false)) continue;
      if (!best || (maximize ? p["objective"] > (*best)["objective"] : p["objective"] < (*best)["objective"])) best = &p;
    }
    const std::string name = s.summary["study"]["name"];
    if (best) cols.push_back({name + ": " + (*best)["label"].get<std::string>(), best, &s});
    for (const json& p : s.summary["points"]) {
      if (p.value("reference", false)) cols.push_back({name + ": " + p["label"].get<std::string>(), &p, &s});
    }
  }
  std::vector<std::vector<std::string>> rows{{"quantity"}};
  for (const auto& c : cols) rows[0].push_back(c.title);
  std::vector<std::string> design, metrics;
  std::set<std::string> seen;
  for (const auto& c : cols) {
    for (const auto& [k, v] : (*c.point)["design"].items()) {
      if (seen.insert("d:" + k).second) design.push_back(k);
    }
    const json m = c.point->value("metrics", json::object());
    for (const auto& [k, v] : m.items()) {
      if (seen.insert("m:" + k).second) metrics.push_back(k);
    }
  }
  for (const auto& d : design) {
    std::vector<std::string> row{WithUnit(d)};
    for (const auto& c : cols) row.push_back(CellText((*c.point)["design"].value(d, json())));
    rows.push_back(row);
  }
  std::vector<std::string> obj{"objective"}, feasible{"feasible"};
  for (const auto& c : cols) {
    obj.push_back(CellText(c.point->value("objective", json())) + " (" + c.study->summary["objective"]["sense"].get<std::string>() +
                  " " + c.study->summary["objective"]["metric"].get<std::string>() + ")");
    feasible.push_back(CellText(c.point->value("feasible", json())));
  }
  rows.push_back(obj);
  rows.push_back(feasible);
  for (const auto& m : metrics) {
    std::vector<std::string> row{WithUnit(m)};
    for (const auto& c : cols) row.push_back(CellText(c.point->value("metrics", json::object()).value(m, json())));
    rows.push_back(row);
  }
  return rows;
}

constexpr const char* kStyle = R"(
body { font-family: sans-serif; margin: 24px auto; max-width: 1240px; color: #222; line-height: 1.35; }
h1 { margin-bottom: 4px; } h2 { border-bottom: 2px solid #1f77b4; padding-bottom: 4px; margin-top: 40px; }
table { border-collapse: collapse; margin: 8px 0 16px; font-size: 13px; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: left; vertical-align: top; }
th { background: #f0f4f8; } table.kv td:first-child { color: #555; }
figure { display: inline-block; margin: 8px 12px 16px 0; vertical-align: top; max-width: 580px; }
figcaption { font-size: 12px; color: #555; } .note { color: #555; font-size: 13px; } .error { color: #d62728; }
nav a { margin-right: 14px; }
)";

// Marks the page as rendered (or not) for the headless-browser check (scripts/check_report.sh).
constexpr const char* kCheckScript = R"(<script>
window.addEventListener('error', function (e) { document.body.setAttribute('data-script-error', String(e.message)); });
document.addEventListener('DOMContentLoaded', function () {
  var plots = document.querySelectorAll('svg.plot'), blank = 0;
  for (var i = 0; i < plots.length; ++i) {
    var box = plots[i].getBoundingClientRect();
    if (box.width < 10 || box.height < 10 || plots[i].querySelectorAll('path, circle').length === 0) ++blank;
  }
  document.body.setAttribute('data-plots', String(plots.length));
  document.body.setAttribute('data-rendered', blank === 0 && document.body.innerText.length > 200 ? 'ok' : 'blank: ' + blank);
});
</script>
)";


// The results folders a folder stands for: itself, or a batch folder's finished studies.
std::vector<fs::path> Expand(const std::vector<fs::path>& dirs) {
  std::vector<fs::path> out;
  for (const auto& d : dirs) {
    if (!fs::exists(d / "batch.json")) {
      out.push_back(d);
      continue;
    }
    const json manifest = ReadJsonFile(d / "batch.json");
    for (const json& e : manifest.value("entries", json::array())) {
      const fs::path results = e.value("results_dir", std::string());
      if (fs::exists(results / "summary.json")) out.push_back(results);
    }
  }
  return out;
}

}  // namespace

Report MakeReport(const std::vector<fs::path>& requested) {
  const std::vector<fs::path> dirs = Expand(requested);
  if (dirs.empty()) throw RecordError("no finished study in the folders given");
  std::vector<StudyResults> studies;
  for (const auto& d : dirs) studies.push_back(Load(d));
  Html h;
  std::string title = "rehabopt report";
  if (studies.size() == 1) title += ": " + studies[0].summary["study"]["name"].get<std::string>();
  h.Raw("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" + Escape(title) +
        "</title>\n<style>" + kStyle + "</style></head>\n<body>\n");
  h.Tag("h1", title);
  h.Raw("<nav>");
  for (const auto& s : studies) h.Raw("<a href=\"#" + Escape(StudyId(s)) + "\">" + Escape(s.summary["study"]["name"]) + "</a>");
  h.Raw("</nav>\n");
  std::ostringstream md;
  md << "# " << title << "\n\n";
  const auto comparison = Comparison(studies);
  if (studies.size() > 1 && comparison[0].size() > 1) {
    h.Tag("h2", "Optimal geometries compared with the published ones");
    h.Tag("p", "Each study's best feasible design next to its reference (the paper's choice), with every metric.",
          "class=\"note\"");
    h.Table(comparison);
    md << "## Optimal geometries compared with the published ones\n\n" << RenderTable(comparison, true) << '\n';
  }
  for (const auto& s : studies) {
    Header(h, s);
    DesignAgainstBounds(h, s);
    if (!s.summary["points"].empty()) {
      h.Tag("h3", "Designs compared");
      h.Table(PointTable(s));
    }
    if (!s.history.rows.empty()) {
      h.Tag("h3", "Plots");
      HistoryPlot(h, s);
      DesignMaps(h, s);
      ParetoPlot(h, s);
    }
    Analyses(h, s);
    md << SummaryMarkdown(s.summary) << '\n';
  }
  h.Raw(kCheckScript);
  h.Raw("</body></html>\n");
  return {h.str(), md.str()};
}

void WriteReport(const std::vector<fs::path>& dirs, const fs::path& html_file, bool markdown) {
  const Report r = MakeReport(dirs);
  WriteAtomically(html_file, r.html);
  if (markdown) WriteAtomically(fs::path(html_file).replace_extension(".md"), r.markdown);
}

}  // namespace rehabopt
