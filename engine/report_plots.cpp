#include "engine/report_plots.hpp"

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <map>
#include <set>

#include "engine/run.hpp"
#include "evaluators/analysis.hpp"

namespace rehabopt::report {
namespace {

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
                   WithUnitSymbol(t.columns[a]), WithUnitSymbol(t.columns[b]), 420, 380);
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

// "slice_m5deg" -> "θ = −5°", "total_m5_5deg" -> "θ from −5° to 5°" (the cable workspace's
// table names: 'm' for a minus sign, 'p' for a decimal point).
std::string SliceTitle(const std::string& table) {
  auto degrees = [](std::string t) {
    for (char& c : t) c = c == 'p' ? '.' : c;
    return (t.rfind('m', 0) == 0 ? "\u2212" + t.substr(1) : t) + "\u00b0";
  };
  if (table.rfind("slice_", 0) == 0) return "\u03b8 = " + degrees(table.substr(6, table.size() - 9));
  if (table.rfind("total_", 0) == 0) {
    const std::string range = table.substr(6, table.size() - 9);
    const auto cut = range.find('_');
    return "\u03b8 from " + degrees(range.substr(0, cut)) + " to " + degrees(range.substr(cut + 1));
  }
  return table;
}

// The cable workspace analysis at each design: per slice, the samples, the boundary of each
// workspace (the paper's region exactly, the others as the contour of their tests), the
// frame and the required region, on equal axes; with several designs, their feasible and
// interference-free workspaces and frames on the same axes.
void CableWorkspacePlots(Html& h, const StudyResults& s, const std::vector<const SummaryAnalysis*>& entries) {
  // The samples' columns, numbered in the boundaries' table from 1 in this order.
  static const char* kWorkspaces[] = {"paper", "closure", "feasible", "free", "free_feasible"};
  static const char* kNames[] = {"the paper's test", "wrench closure", "wrench feasible", "interference-free",
                                 "feasible and interference-free"};
  auto table_file = [](const SummaryAnalysis& entry, const std::string& suffix) {
    for (const std::string& name : entry.files) {
      if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0) return name;
    }
    return std::string();
  };
  auto closed = [](const Csv& t) {
    Points p;
    for (const auto& r : t.rows) p.push_back({r[0], r[1]});
    return p;
  };
  // The slices, from the first design's files: "<...>_<slice>_boundaries.csv".
  std::vector<std::string> slices;
  for (const std::string& name : entries.front()->files) {
    const std::string tail = "_boundaries.csv";
    if (name.size() <= tail.size() || name.compare(name.size() - tail.size(), tail.size(), tail) != 0) continue;
    const std::string stem = name.substr(0, name.size() - tail.size());
    const auto slice = stem.rfind("_slice_"), total = stem.rfind("_total_");
    slices.push_back(stem.substr((slice != std::string::npos ? slice : total) + 1));
  }
  std::map<std::string, std::vector<std::pair<std::string, Points>>> overlay;  // slice -> (design, feasible boundary)
  std::vector<std::pair<std::string, Points>> frames;
  for (const SummaryAnalysis* e : entries) {
    const std::string& at = e->at;
    const Csv frame = ReadCsv(s.dir / table_file(*e, "_frame.csv"));
    const Csv region = ReadCsv(s.dir / table_file(*e, "_required_region.csv"));
    frames.push_back({at, closed(frame)});
    for (const std::string& slice : slices) {
      const Csv samples = ReadCsv(s.dir / table_file(*e, "_" + slice + ".csv"));
      const Csv bounds = ReadCsv(s.dir / table_file(*e, "_" + slice + "_boundaries.csv"));
      SvgPlot plot("Workspace at " + SliceTitle(slice) + ": " + at, "x (mm)", "y (mm)", 460, 440);
      plot.EqualAspect();
      plot.Add("frame (the anchors)", closed(frame), {Marker::kNone, "#444444", 1, 1.4, true});
      plot.Add("required region", closed(region), {Marker::kNone, kFailed, 1, 1, true, 1.0, 0.35});
      bool paper = false;
      for (int w = 0; w < static_cast<int>(std::size(kWorkspaces)); ++w) {
        const int member = samples.Col(kWorkspaces[w]);
        if (member < 0) continue;  // the paper's test only for the paper's robot
        paper = paper || w == 0;
        const std::string colour = kPalette[w];
        Points inside, boundary;
        for (const auto& r : samples.rows) {
          if (r[member] == 1.0) inside.push_back({r[0], r[1]});
        }
        for (const auto& r : bounds.rows) {
          if (r[0] != w + 1) continue;
          boundary.push_back({r[1], r[2]});
          boundary.push_back({r[3], r[4]});
          boundary.push_back({NAN, NAN});  // segments, not one line
        }
        plot.Add("", Thin(inside, kMaxCloudPoints / 5), {Marker::kDot, colour, 1.0, 0, false, 0.2});
        plot.Add(std::string(kNames[w]) + " (" + std::to_string(inside.size()) + " samples)", boundary,
                 {Marker::kNone, colour, 1, w == 4 ? 2.6 : 1.6});
        if (w == 4) overlay[slice].push_back({at, boundary});
      }
      h.Figure(plot, std::string("The Monte-Carlo samples inside each workspace (light) and its boundary: ") +
                         (paper ? "the paper's test region exactly (a convex polygon), the others" : "each") +
                         " as the contour of its test on an 81 x 81 grid over the frame; the frame and the required "
                         "region. Interference-free: no two cables of a layer within min_clearance, no cable through "
                         "the platform, no cable or the platform on an obstacle, at every orientation.");
    }
  }
  if (entries.size() < 2) return;
  for (const std::string& slice : slices) {
    SvgPlot plot("Feasible and interference-free workspace at " + SliceTitle(slice) + ": every design", "x (mm)", "y (mm)",
                 460, 440);
    plot.EqualAspect();
    for (std::size_t k = 0; k < entries.size(); ++k) {
      const std::string colour = k == 0 && s.summary.Reference() ? kReference : kPalette[k % std::size(kPalette)];
      plot.Add("", frames[k].second, {Marker::kNone, colour, 1, 0.8, true, 0.6});
      plot.Add(overlay[slice][k].first + ": workspace and frame", overlay[slice][k].second, {Marker::kNone, colour, 1, 1.8});
    }
    h.Figure(plot, "Each design's feasible and interference-free workspace (thick) and frame (thin) on the same axes.");
  }
}

// The record's column of the objective's Monte-Carlo standard error, or -1.
int ObjectiveErrorColumn(const StudyResults& s) {
  NamedValues columns;
  for (const auto& c : s.history.columns) columns[c] = 0;
  const std::string key = StandardErrorKey(s.summary.objective.metric, columns);
  return key.empty() ? -1 : s.Col(key);
}

}  // namespace

// Objective by evaluation, one panel per run on its own axes (a 30-evaluation Ipopt run is
// not squeezed next to a 2,000-node grid), with the best feasible value so far.
void HistoryPlots(Html& h, const StudyResults& s) {
  const int run = s.Col("run"), probe = s.Col("finite_difference_probe"), idx = s.Col("index"),
            feas = s.Col("feasible"), backend = s.Col("backend");
  const std::string objective = "objective:" + s.summary.objective.metric;
  const int obj = s.Col(objective);
  if (run < 0 || obj < 0 || s.history.rows.empty()) return;
  const bool maximize = s.summary.objective.maximize;
  const int se = ObjectiveErrorColumn(s);
  struct Run {
    std::string backend;
    Points feasible, infeasible, best_so_far;
    std::vector<double> best_error;  // of each corner of best_so_far
    double best = NAN, last = NAN, error = NAN;
  };
  std::map<std::int64_t, Run> runs;
  for (const auto& row : s.history.rows) {
    if (row[probe].get<int>() != 0) continue;
    Run& r = runs[row[run].get<std::int64_t>()];
    r.backend = row[backend];
    const double x = row[idx].get<double>(), y = s.Value(row, obj);
    if (!std::isfinite(y)) continue;
    const bool f = row[feas].get<int>() != 0;
    (f ? r.feasible : r.infeasible).push_back({x, y});
    r.last = x;
    if (f && (std::isnan(r.best) || (maximize ? y > r.best : y < r.best))) {
      // The best so far as a step line: its corners only.
      if (!std::isnan(r.best)) r.best_so_far.push_back({x, r.best}), r.best_error.push_back(r.error);
      r.best = y;
      r.error = s.Value(row, se);
      r.best_so_far.push_back({x, y});
      r.best_error.push_back(r.error);
    }
  }
  for (auto& [k, r] : runs) {
    if (!std::isnan(r.best)) r.best_so_far.push_back({r.last, r.best}), r.best_error.push_back(r.error);
    const std::string colour = RunColour(static_cast<std::size_t>(k));
    const std::size_t n = r.feasible.size() + r.infeasible.size();
    SvgPlot plot("Run " + std::to_string(k + 1) + ": " + r.backend, "evaluation", Label(objective), 440, 300);
    plot.Add("feasible", Thin(r.feasible, kMaxCloudPoints), {Marker::kDot, colour, 1.8, 0, false, 0.6});
    if (!r.infeasible.empty()) {
      plot.Add("infeasible", Thin(r.infeasible, kMaxCloudPoints), {Marker::kCircle, kInfeasible, 2.2, 0, false, 0.5});
    }
    plot.Add("best feasible so far", r.best_so_far, {Marker::kNone, colour, 1, 1.6});
    if (se >= 0) {  // a Monte-Carlo objective: the band of one standard error around the best
      Points lower, upper;
      for (std::size_t i = 0; i < r.best_so_far.size(); ++i) {
        const auto [x, y] = r.best_so_far[i];
        lower.push_back({x, y - r.best_error[i]}), upper.push_back({x, y + r.best_error[i]});
      }
      plot.Add("± one standard error", lower, {Marker::kNone, colour, 1, 0.8, false, 0.5});
      plot.Add("", upper, {Marker::kNone, colour, 1, 0.8, false, 0.5});
    }
    h.Figure(plot, std::to_string(n) + " evaluations" +
                       (s.history.stride > 1 ? " (every " + std::to_string(s.history.stride) + "th of the record drawn)"
                                             : std::string()) +
                       ", finite-difference probes left out; the line is the best feasible objective so far.");
  }
}

// The design space, one plot per pair of design variables (up to four variables), or the
// objective along the one variable: feasible, infeasible and failed evaluations, the optimum
// of each run and the reference.
void DesignMaps(Html& h, const StudyResults& s) {
  const auto& vars = s.summary.design_variables;
  const int feas = s.Col("feasible"), status = s.Col("status"), probe = s.Col("finite_difference_probe");
  if (vars.empty() || vars.size() > 4 || feas < 0 || s.history.rows.empty()) return;
  std::vector<std::string> names;
  for (const SummaryDesignVariable& d : vars) names.push_back(d.name);
  const std::string objective = "objective:" + s.summary.objective.metric;
  const int obj = s.Col(objective), se = ObjectiveErrorColumn(s);
  auto plot_pair = [&](const std::string& xn, const std::string& yn, bool y_is_objective) {
    const int xc = s.Col(xn), yc = s.Col(y_is_objective ? objective : yn);
    const std::string y_label = y_is_objective ? Label(objective) : Label(yn);
    SvgPlot plot("Design space: " + y_label + " against " + Label(xn), Label(xn), y_label);
    Points feasible, infeasible, failed;
    std::vector<double> value, errors;  // the objective of each feasible design and its standard error
    for (const auto& row : s.history.rows) {
      if (row[probe].get<int>() != 0) continue;
      const std::pair<double, double> pt{s.Value(row, xc), s.Value(row, yc)};
      if (row[status] != "ok") {
        if (!y_is_objective) failed.push_back(pt);
      } else if (row[feas].get<int>() != 0) {
        feasible.push_back(pt);
        value.push_back(s.Value(row, obj));
        errors.push_back(s.Value(row, se));
      } else {
        infeasible.push_back(pt);
      }
    }
    plot.Add("infeasible", Thin(infeasible, kMaxCloudPoints), {Marker::kCircle, kInfeasible, 2.2, 0, false, 0.6});
    if (y_is_objective) {
      // With a Monte-Carlo objective each design gets its error bar (one standard error).
      const std::size_t step = std::max<std::size_t>(1, (feasible.size() + kMaxCloudPoints - 1) / kMaxCloudPoints);
      Points drawn;
      std::vector<double> bars;
      for (std::size_t k = 0; k < feasible.size(); k += step) drawn.push_back(feasible[k]), bars.push_back(errors[k]);
      plot.AddWithErrors(se >= 0 ? "feasible (± one standard error)" : "feasible", drawn, bars,
                         {Marker::kDot, kFeasible, 2.2, 0, false, 0.75});
    } else {
      // Thinned together: every k-th point and its value.
      const std::size_t step = std::max<std::size_t>(1, (feasible.size() + kMaxCloudPoints - 1) / kMaxCloudPoints);
      Points drawn;
      std::vector<double> drawn_value;
      for (std::size_t k = 0; k < feasible.size(); k += step) drawn.push_back(feasible[k]), drawn_value.push_back(value[k]);
      plot.AddColoured("feasible, coloured by the objective", drawn, drawn_value, {Marker::kDot, kFeasible, 2.4, 0, false, 0.85},
                       Label(objective));
    }
    if (!failed.empty()) plot.Add("evaluation failed", failed, {Marker::kCross, kFailed, 3, 0, false, 0.9});
    for (const SummaryPoint& p : s.summary.points) {
      const bool ref = p.reference;
      const double x = ValueOr(p.design, xn);
      const double y = y_is_objective ? p.objective : ValueOr(p.design, yn);
      const int k = RunOfPoint(s, p);
      const std::string colour = ref ? kReference : k >= 0 ? RunColour(static_cast<std::size_t>(k)) : kOptimum;
      plot.Add(p.label, {{x, y}}, {ref ? Marker::kDiamond : Marker::kStar, colour, ref ? 7.0 : 9.0});
    }
    // The bounds, and 3 % beyond them so that an optimum on a bound stays visible.
    for (const SummaryDesignVariable& d : vars) {
      const double lo = d.lower, hi = d.upper, pad = 0.03 * (hi - lo);
      if (d.name == xn) plot.XRange(lo - pad, hi + pad);
      if (!y_is_objective && d.name == yn) plot.YRange(lo - pad, hi + pad);
    }
    h.Figure(plot, y_is_objective ? "The objective at every evaluated design; stars: each run's best (in its "
                                    "history's colour), diamond: the reference."
                                  : "Every evaluated design (probes left out): the feasible ones, coloured by their "
                                    "objective, show the feasible region; stars: each run's best (in its history's "
                                    "colour), diamond: the study's reference.");
  };
  if (names.size() == 1) {
    plot_pair(names[0], "", true);
    return;
  }
  for (std::size_t i = 0; i < names.size(); ++i) {
    for (std::size_t j = i + 1; j < names.size(); ++j) plot_pair(names[i], names[j], false);
  }
}

// Each run's front against the others: its own front's hypervolume (all up to one reference
// point), how many members of the combined front it found, and along which stretch of the
// first objective it is the one that dominates.
void FrontComparison(Html& h, const StudyResults& s) {
  const ParetoSummary& p = *s.summary.pareto;
  if (!p.hypervolume || p.front.empty()) return;
  const std::string first = p.objectives[0].metric;
  const bool first_max = p.objectives[0].maximize;
  constexpr int kStretches = ParetoSummary::kFrontStretches;
  double lo = INFINITY, hi = -INFINITY;
  for (const FrontMember& m : p.front) lo = std::min(lo, ValueOr(m.objectives, first)), hi = std::max(hi, ValueOr(m.objectives, first));
  // Stretch b in the objective's own terms: from its best end.
  const auto ends = [&](int b) {
    const double from = first_max ? hi - (hi - lo) * b / kStretches : lo + (hi - lo) * b / kStretches;
    const double to = first_max ? hi - (hi - lo) * (b + 1) / kStretches : lo + (hi - lo) * (b + 1) / kStretches;
    return CellText(from) + " to " + CellText(to);
  };
  std::vector<std::vector<std::string>> rows{{"run", "own front's hypervolume", "members of the combined front",
                                              "stretches of " + first + " where its front is the best"}};
  for (const SummaryRun& r : s.summary.runs) {
    const auto hv = p.hypervolume->runs.find(r.backend);
    if (hv == p.hypervolume->runs.end()) continue;
    const int members = static_cast<int>(
        std::count_if(p.front.begin(), p.front.end(), [&](const FrontMember& m) { return m.run == r.backend; }));
    std::string where;
    const auto mine = p.hypervolume->stretches.find(r.backend);
    for (int b = 0; mine != p.hypervolume->stretches.end() && b < kStretches; ++b) {
      bool best = true;
      for (const auto& [run, v] : p.hypervolume->stretches) best = best && (run == r.backend || v[b] < mine->second[b]);
      if (best) where += (where.empty() ? "" : ", ") + ends(b);
    }
    rows.push_back({r.backend, CellText(hv->second), std::to_string(members), where.empty() ? "none" : where});
  }
  std::string reference;
  for (const auto& [name, v] : p.hypervolume->reference) reference += (reference.empty() ? "" : ", ") + name + " = " + CellText(v);
  h.Tag("p", "Fronts compared: the combined front's hypervolume is " + CellText(p.hypervolume->value) +
                 ", each run's own front's below, all up to (" + reference +
                 ") (each objective's worst value on the combined front, a tenth of its span further out).");
  h.Table(rows);
}

// The first two objectives: every feasible evaluation, the infeasible ones, the front.
void ParetoPlot(Html& h, const StudyResults& s) {
  if (!s.summary.pareto) return;
  const ParetoSummary& p = *s.summary.pareto;
  if (p.objectives.size() < 2) return;
  const std::string a = p.objectives[0].metric, b = p.objectives[1].metric;
  const int ca = s.Col(a), cb = s.Col(b), feas = s.Col("feasible"), status = s.Col("status");
  SvgPlot plot("Pareto front", WithUnitSymbol(a) + " (" + p.objectives[0].sense() + ")",
               WithUnitSymbol(b) + " (" + p.objectives[1].sense() + ")");
  Points feasible, infeasible;
  for (const auto& row : s.history.rows) {
    if (row[status] != "ok") continue;
    (row[feas].get<int>() != 0 ? feasible : infeasible).push_back({s.Value(row, ca), s.Value(row, cb)});
  }
  Points front;
  for (const FrontMember& m : p.front) front.push_back({ValueOr(m.objectives, a), ValueOr(m.objectives, b)});
  plot.Add("infeasible", Thin(infeasible, kMaxCloudPoints), {Marker::kCross, kInfeasible, 2, 0, false, 0.5});
  plot.Add("feasible, dominated", Thin(feasible, kMaxCloudPoints), {Marker::kDot, "#9ecae1", 2, 0, false, 0.7});
  plot.Add("Pareto front (" + std::to_string(front.size()) + " designs)", front, {Marker::kNone, "#333333", 0, 1.2});
  // Which run found each stretch of the front: its members in the run's colour.
  for (std::size_t k = 0; k < s.summary.runs.size(); ++k) {
    Points mine;
    for (const FrontMember& m : p.front) {
      if (m.run == s.summary.runs[k].backend) mine.push_back({ValueOr(m.objectives, a), ValueOr(m.objectives, b)});
    }
    if (!mine.empty()) {
      plot.Add(s.summary.runs[k].backend + " (" + std::to_string(mine.size()) + ")", mine,
               {Marker::kDot, RunColour(k), 2.6, 0});
    }
  }
  for (const SummaryPoint& pt : s.summary.points) {
    if (!pt.reference || !pt.ok) continue;
    plot.Add(pt.label, {{ValueOr(pt.metrics, a), ValueOr(pt.metrics, b)}}, {Marker::kDiamond, kReference, 7});
  }
  h.Figure(plot, "Every evaluation in the space of the first two objectives: the front (non-dominated feasible "
                 "designs) joined, its members in the colour of the run that found them, dominated feasible designs "
                 "light, infeasible ones as crosses.");
  FrontComparison(h, s);
}

// A drawing table's columns (cable_robot.layout's "layout"): each row a segment of a part at
// a pose, with a radius (a disc when its ends coincide) and whether it interferes; a spatial
// robot's (cable_robot.spatial_layout's) with z after each end's y.
const std::vector<std::string> kDrawingColumns = {"pose", "part", "item", "x0_mm", "y0_mm", "x1_mm",
                                                  "y1_mm", "radius_mm", "interfering"};
const std::vector<std::string> kSpatialDrawingColumns = {"pose",  "part",  "item",  "x0_mm",     "y0_mm",      "z0_mm",
                                                         "x1_mm", "y1_mm", "z1_mm", "radius_mm", "interfering"};

// One view of a drawing table's pose: each row's ends in 3-D (z = 0 for a planar robot)
// projected to the plot's two axes.
struct LayoutView {
  std::string title, x_label, y_label, caption;
  std::function<std::pair<double, double>(const Eigen::Vector3d&)> project;
};

void DrawLayoutView(Html& h, const Csv& t, bool spatial, double pose, const LayoutView& view) {
  struct Part {
    const char* name;
    const char* colour;
    double width;
  };
  static const Part kParts[] = {{"frame", "#444444", 1.2}, {"cables", "#1f77b4", 1.4}, {"platform", "#000000", 1.8},
                                {"obstacles", "#8c564b", 1.4}};
  static const char* kInterfering = "#d62728";
  const int z0 = spatial ? 5 : -1, x1 = spatial ? 6 : 5, y1 = spatial ? 7 : 6, z1 = spatial ? 8 : -1;
  const int radius = spatial ? 9 : 7, flag = spatial ? 10 : 8;
  SvgPlot plot(view.title, view.x_label, view.y_label, 460, 440);
  plot.EqualAspect();
  int interfering = 0;
  for (int part = 1; part <= 4; ++part) {
    for (const bool flagged : {false, true}) {
      Points lines;
      for (const auto& r : t.rows) {
        if (r[0] != pose || r[1] != part || (r[flag] != 0) != flagged) continue;
        const Eigen::Vector3d a(r[3], r[4], z0 < 0 ? 0.0 : r[z0]), b(r[x1], r[y1], z1 < 0 ? 0.0 : r[z1]);
        const auto [ax, ay] = view.project(a);
        const auto [bx, by] = view.project(b);
        if (a == b && r[radius] > 0) {  // a disc, or a sphere seen from anywhere
          for (int k = 0; k <= 32; ++k) {
            const double phi = 2 * M_PI * k / 32;
            lines.push_back({ax + r[radius] * std::cos(phi), ay + r[radius] * std::sin(phi)});
          }
        } else {
          lines.push_back({ax, ay});
          lines.push_back({bx, by});
        }
        lines.push_back({NAN, NAN});
        interfering += flagged && part == 2;
      }
      if (lines.empty()) continue;
      const Part& p = kParts[part - 1];
      plot.Add(std::string(flagged ? "interfering " : "") + p.name, lines,
               {Marker::kNone, flagged ? kInterfering : p.colour, 1, flagged ? p.width + 1.2 : p.width});
    }
  }
  h.Figure(plot, view.caption + std::to_string(interfering) + " cables interfere (red), by the analysis's interference "
                                                           "settings.");
}

void RobotLayouts(Html& h, const StudyResults& s) {
  bool headed = false;
  for (const SummaryAnalysis& a : s.summary.analyses) {
    for (const std::string& file : a.files) {
      if (a.error) continue;
      const Csv t = ReadCsv(s.dir / file);
      const bool spatial = t.columns == kSpatialDrawingColumns;
      if ((!spatial && t.columns != kDrawingColumns) || t.rows.empty()) continue;
      if (!headed) {
        h.Tag("h3", "Robot layout");
        headed = true;
      }
      h.Tag("h4", a.at);
      std::set<double> poses;
      for (const auto& r : t.rows) poses.insert(r[0]);
      for (const double pose : poses) {
        const std::string at = "pose " + CellText(pose) + " of " + a.name;
        if (!spatial) {
          DrawLayoutView(h, t, false, pose,
                         {"Pose " + CellText(pose) + " (top view)", "x (mm)", "y (mm)",
                          "Top view at " + at + ": the frame (the anchors' hull), the cables from their attachments "
                          "to their anchors, the platform's body (the attachments' convex hull) and the obstacles "
                          "(capsules and polygons drawn as their core; grown by their radius in the model); ",
                          [](const Eigen::Vector3d& x) { return std::pair(x.x(), x.y()); }});
          continue;
        }
        const std::string parts = ": the frame (the anchors' bounding box), the cables from their attachments to "
                                  "their anchors, the platform's body (the attachments' convex hull) and the obstacles "
                                  "(spheres, and capsules drawn as their core; grown by their radius in the model); ";
        // Seen from the front right and above: azimuth 60 deg, elevation 25 deg.
        const double az = 60 * M_PI / 180, el = 25 * M_PI / 180;
        const LayoutView views[] = {
            {"Pose " + CellText(pose) + " (top view)", "x (mm)", "y (mm)", "Top view (x, y) at " + at + parts,
             [](const Eigen::Vector3d& x) { return std::pair(x.x(), x.y()); }},
            {"Pose " + CellText(pose) + " (front view)", "x (mm)", "z (mm)", "Front view (x, z) at " + at + parts,
             [](const Eigen::Vector3d& x) { return std::pair(x.x(), x.z()); }},
            {"Pose " + CellText(pose) + " (side view)", "y (mm)", "z (mm)", "Side view (y, z) at " + at + parts,
             [](const Eigen::Vector3d& x) { return std::pair(x.y(), x.z()); }},
            {"Pose " + CellText(pose) + " (oblique view)", "across the view (mm)", "up the view (mm)",
             "Oblique view at " + at + ", seen from the front right and above (azimuth 60\u00b0 from x, elevation "
             "25\u00b0)" + parts,
             [az, el](const Eigen::Vector3d& x) {
               return std::pair(-std::sin(az) * x.x() + std::cos(az) * x.y(),
                                -std::cos(az) * std::sin(el) * x.x() - std::sin(az) * std::sin(el) * x.y() +
                                    std::cos(el) * x.z());
             }}};
        for (const LayoutView& v : views) DrawLayoutView(h, t, true, pose, v);
      }
    }
  }
}

void Analyses(Html& h, const StudyResults& s) {
  if (s.summary.analyses.empty()) return;
  h.Tag("h3", "Analyses");
  // The entries of one analysis (one per design it ran at), in order.
  std::vector<std::pair<std::string, std::vector<const SummaryAnalysis*>>> groups;
  for (const SummaryAnalysis& a : s.summary.analyses) {
    if (groups.empty() || groups.back().first != a.name) groups.push_back({a.name, {}});
    groups.back().second.push_back(&a);
  }
  for (const auto& [name, entries] : groups) {
    const std::string& kind = entries.front()->kind;
    std::vector<const SummaryAnalysis*> done;
    for (const SummaryAnalysis* a : entries) {
      h.Tag("h4", name + " at " + a->at);
      if (const AnalysisSpec* spec = FindAnalysis(kind)) h.Tag("p", spec->description, "class=\"note\"");
      if (a->error) {
        h.Tag("p", "failed: " + *a->error, "class=\"error\"");
        continue;
      }
      std::vector<std::vector<std::string>> rows;
      for (const auto& [k, v] : a->values) {  // standard errors go with their estimates
        if (!IsStandardError(k, a->values)) rows.push_back({WithUnitSymbol(k), MetricCell(a->values, k)});
      }
      if (!rows.empty()) h.Table(rows, "kv");
      if (kind == "cable_robot.workspace") {
        done.push_back(a);
        continue;
      }
      // A table of the same rows as an earlier one (a workspace free of interference where
      // nothing interferes) is said, not drawn again.
      std::vector<std::pair<std::string, std::vector<std::vector<double>>>> drawn;
      for (const std::string& f : a->files) {
        std::vector<std::vector<double>> rows = ReadCsv(s.dir / f).rows;
        const auto same = std::find_if(drawn.begin(), drawn.end(), [&](const auto& d) { return !rows.empty() && d.second == rows; });
        if (same != drawn.end()) {
          h.Tag("p", f + ": the same " + std::to_string(rows.size()) + " rows as " + same->first + " (not drawn again).",
                "class=\"note\"");
          continue;
        }
        AnalysisPlots(h, s.dir, f, kind);
        drawn.emplace_back(f, std::move(rows));
      }
    }
    if (!done.empty()) CableWorkspacePlots(h, s, done);
  }
}


}  // namespace rehabopt::report
