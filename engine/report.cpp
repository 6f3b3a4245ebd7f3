#include "engine/report.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <set>
#include <sstream>

#include "engine/batch.hpp"
#include "engine/files.hpp"
#include "engine/report_parts.hpp"
#include "engine/report_plots.hpp"
#include "engine/run.hpp"
#include "solvers/registry.hpp"

namespace rehabopt {
namespace {
using namespace report;

// Design variables that do not move the objective (as the handle length does not move the
// exoskeleton's coverage), tested on each sampling run (grid, LHS, Sobol, points: designs
// spread independently of the objective; an optimiser's path would confound a variable
// with the others that change along it). The evaluations, ranked by the variable, are cut
// into five equal bins (equal values kept together); the spread of the bins' mean
// objectives (their between-bin sum of squares) is compared with that of 199 random
// groupings of the same values (a permutation test of the variable's main effect, with a
// fixed seed). When the variable's grouping is not among the top 5 %, it has no measurable
// effect, and the report says so. The p-value of that test, NaN when it cannot be made
// (too few evaluations, a variable that never changed).
double MainEffectPValue(std::vector<std::pair<double, double>> xf) {
  constexpr std::size_t kBins = 5, kMaxValues = 20000;
  constexpr int kPermutations = 199;
  if (xf.size() < 4 * kBins) return NAN;
  if (xf.size() > kMaxValues) {  // every k-th: the test's cost stays bounded
    std::vector<std::pair<double, double>> kept;
    for (std::size_t k = 0; k < xf.size(); k += xf.size() / kMaxValues + 1) kept.push_back(xf[k]);
    xf = std::move(kept);
  }
  std::stable_sort(xf.begin(), xf.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  if (!(xf.back().first > xf.front().first)) return NAN;  // never varied: nothing to say
  std::vector<double> f;
  for (const auto& [x, v] : xf) f.push_back(v);
  // Bin ends at every fifth of the ranks, moved to the end of a run of equal values: equal
  // designs share a bin (a grid's three values of a variable make three bins).
  std::vector<std::size_t> ends;
  for (std::size_t b = 1; b <= kBins; ++b) {
    std::size_t end = b * xf.size() / kBins;
    while (end < xf.size() && end > 0 && xf[end].first == xf[end - 1].first) ++end;
    if (ends.empty() || end > ends.back()) ends.push_back(end);
  }
  if (ends.size() < 2) return NAN;
  double mean = 0;
  for (const double v : f) mean += v;
  mean /= static_cast<double>(f.size());
  auto spread = [&](const std::vector<double>& values) {  // the between-bin sum of squares
    double ss = 0;
    std::size_t first = 0;
    for (const std::size_t last : ends) {
      double sum = 0;
      for (std::size_t k = first; k < last; ++k) sum += values[k];
      const double m = sum / static_cast<double>(last - first);
      ss += static_cast<double>(last - first) * (m - mean) * (m - mean);
      first = last;
    }
    return ss;
  };
  const double actual = spread(f);
  std::mt19937 rng(1);
  int as_large = 0;
  for (int k = 0; k < kPermutations; ++k) {
    std::shuffle(f.begin(), f.end(), rng);
    as_large += spread(f) >= actual ? 1 : 0;
  }
  return (as_large + 1.0) / (kPermutations + 1.0);
}

void NoEffectWarnings(Html& h, const StudyResults& s) {
  const int probe = s.Col("finite_difference_probe"), status = s.Col("status"), run = s.Col("run");
  const int obj = s.Col("objective:" + s.summary.objective.metric);
  if (obj < 0 || probe < 0 || status < 0 || run < 0) return;
  const bool constrained = !s.summary.constraints.empty();
  for (std::size_t r = 0; r < s.summary.runs.size(); ++r) {
    const std::string& backend = s.summary.runs[r].backend;
    if (!IsSamplingBackend(backend)) continue;
    for (const SummaryDesignVariable& d : s.summary.design_variables) {
      const std::string& name = d.name;
      const int x = s.Col(name);
      std::vector<std::pair<double, double>> xf;
      for (const auto& row : s.history.rows) {
        if (row[run].get<std::size_t>() != r || row[probe].get<int>() != 0 || row[status] != "ok") continue;
        const double xv = s.Value(row, x), fv = s.Value(row, obj);
        if (std::isfinite(xv) && std::isfinite(fv)) xf.push_back({xv, fv});
      }
      const std::size_t n = xf.size();
      const double p = MainEffectPValue(std::move(xf));
      if (!(p > 0.05)) continue;
      h.Tag("p",
            "Warning: " + name + " has no measurable effect on the objective over the " + std::to_string(n) +
                " evaluations of run " + std::to_string(r + 1) + " (" + backend + "): ranked by " + name +
                " into up to five bins, the objective spreads no more than in random groupings (permutation test, p = " +
                CellText(p) + ")." +
                (constrained ? " It can matter through the constraints only."
                             : " Optimising over it finds nothing: fix it, or choose an objective it moves."),
            "class=\"warning\"");
    }
  }
}

void Header(Html& h, const StudyResults& s) {
  const SummaryStudy& st = s.summary.study;
  h.Tag("h2", st.name, "id=\"" + Escape(StudyId(s)) + "\"");
  if (!st.description.empty()) h.Tag("p", st.description);
  std::vector<std::vector<std::string>> rows{{"problem", st.problem}};
  rows.push_back({"study file", st.file});
  rows.push_back({"results folder", s.dir.string()});
  rows.push_back({"rehabopt", st.rehabopt_version});
  rows.push_back({"seed", std::to_string(st.seed)});
  rows.push_back({"threads", std::to_string(st.threads)});
  rows.push_back({"started (UTC)", st.started_utc});
  if (const auto& r = s.summary.record) {
    rows.push_back({"evaluations computed / served from the record",
                    std::to_string(r->computed) + " / " + std::to_string(r->served_from_record)});
  }
  if (s.summary.interrupted) rows.push_back({"status", "interrupted: resume it to finish"});
  h.Table(rows, "kv");
  if (s.summary.runs.empty()) return;
  std::vector<std::vector<std::string>> runs{
      {"back-end", "termination", "message", "evaluations", "failed", "wall time (s)", "best objective", "feasible"}};
  for (const SummaryRun& r : s.summary.runs) {
    const bool ok = r.best && r.best->ok;
    runs.push_back({r.backend, r.termination_text, r.message, std::to_string(r.evaluations),
                    std::to_string(r.failed_evaluations), CellText(r.wall_time_s), ok ? CellText(r.best->objective) : "-",
                    r.best ? YesNo(r.best->feasible) : "-"});
  }
  h.Tag("h3", "Runs");
  h.Table(runs);
  NoEffectWarnings(h, s);
}

// Where each reported point lies within each design variable's bounds.
void DesignAgainstBounds(Html& h, const StudyResults& s) {
  const auto& vars = s.summary.design_variables;
  if (vars.empty() || s.summary.points.empty()) return;
  h.Tag("h3", "Design variables against their bounds");
  h.Raw("<table class=\"bounds\"><tr><th>variable</th><th>lower</th><th>upper</th>");
  for (const SummaryPoint& p : s.summary.points) h.Raw("<th>" + Escape(p.label) + "</th>");
  h.Raw("</tr>\n");
  for (const SummaryDesignVariable& d : vars) {
    const std::string& name = d.name;
    const double lo = d.lower, hi = d.upper;
    h.Raw("<tr><td>" + Escape(WithUnitSymbol(name)) + "</td><td>" + CellText(lo) + "</td><td>" + CellText(hi) + "</td>");
    for (const SummaryPoint& p : s.summary.points) {
      const double v = ValueOr(p.design, name);
      const double share = hi > lo ? std::clamp((v - lo) / (hi - lo), 0.0, 1.0) : 0.5;
      const bool at_bound = hi > lo && (share < 1e-6 || share > 1 - 1e-6);
      char bar[400];
      std::snprintf(bar, sizeof bar,
                    "<svg width=\"90\" height=\"10\"><rect x=\"0\" y=\"3\" width=\"90\" height=\"4\" fill=\"#ddd\"/>"
                    "<rect x=\"%.1f\" y=\"0\" width=\"3\" height=\"10\" fill=\"%s\"/></svg>",
                    share * 87, p.reference ? kReference : kOptimum);
      h.Raw("<td>" + CellText(v) + (at_bound ? " (at bound)" : "") + "<br>" + bar + "</td>");
    }
    h.Raw("</tr>\n");
  }
  h.Raw("</table>\n");
}

std::vector<std::vector<std::string>> PointTable(const StudyResults& s) {
  std::vector<std::vector<std::string>> rows{{"quantity"}};
  const auto& points = s.summary.points;
  for (const SummaryPoint& p : points) rows[0].push_back(p.label);
  auto add = [&](const std::string& name, auto cell) {
    std::vector<std::string> row{name};
    for (const SummaryPoint& p : points) row.push_back(cell(p));
    rows.push_back(row);
  };
  for (const SummaryDesignVariable& d : s.summary.design_variables) {
    add(WithUnitSymbol(d.name), [&](const SummaryPoint& p) { return CellText(ValueOr(p.design, d.name)); });
  }
  for (const SummaryDerived& d : s.summary.derived_parameters) {
    add(WithUnitSymbol(d.name) + " = " + d.expression, [&](const SummaryPoint& p) { return CellText(ValueOr(p.derived, d.name)); });
  }
  add("objective: " + s.summary.objective.sense() + " " + WithUnitSymbol(s.summary.objective.metric),
      [](const SummaryPoint& p) { return CellText(p.objective); });
  add("feasible", [](const SummaryPoint& p) { return YesNo(p.feasible); });
  for (std::size_t i = 0; i < s.summary.constraints.size(); ++i) {
    const SummaryBounds& c = s.summary.constraints[i];
    add("constraint " + WithUnitSymbol(c.metric) + " in [" + CellText(c.lower) + ", " + CellText(c.upper) + "]",
        [&](const SummaryPoint& p) {
          if (i >= p.constraints.size()) return std::string("-");
          const SummaryConstraintValue& pc = p.constraints[i];
          return CellText(pc.value) + (pc.satisfied ? "" : " (violated)");
        });
  }
  std::set<std::string> metrics;  // standard errors go with their estimates
  for (const SummaryPoint& p : points) {
    for (const auto& [k, v] : p.metrics) {
      if (!IsStandardError(k, p.metrics)) metrics.insert(k);
    }
  }
  for (const auto& m : metrics) {
    add(WithUnitSymbol(m), [&](const SummaryPoint& p) { return MetricCell(p.metrics, m); });
  }
  return rows;
}

// Across studies: each study's best feasible point and its reference, side by side; the
// quantities every column has first, then (a second table) those only some have.
std::pair<std::vector<std::vector<std::string>>, std::vector<std::vector<std::string>>> Comparison(
    const std::vector<StudyResults>& studies) {
  struct Column {
    std::string title;
    const SummaryPoint* point;
    const StudyResults* study;
  };
  std::vector<Column> cols;
  for (const StudyResults& s : studies) {
    const std::string& name = s.summary.study.name;
    if (const SummaryPoint* best = s.summary.BestFeasible()) cols.push_back({name + ": " + best->label, best, &s});
    for (const SummaryPoint& p : s.summary.points) {
      if (p.reference) cols.push_back({name + ": " + p.label, &p, &s});
    }
  }
  std::vector<std::vector<std::string>> shared{{"quantity"}}, rest{{"quantity"}};
  for (const auto& c : cols) shared[0].push_back(c.title), rest[0].push_back(c.title);
  // Every row as (label, cell per column, how many columns have it).
  std::vector<std::pair<std::vector<std::string>, std::size_t>> rows;
  std::vector<std::string> design, metrics;
  std::set<std::string> seen;
  for (const auto& c : cols) {
    for (const auto& [k, v] : c.point->design) {
      if (seen.insert("d:" + k).second) design.push_back(k);
    }
    for (const auto& [k, v] : c.point->metrics) {
      if (!IsStandardError(k, c.point->metrics) && seen.insert("m:" + k).second) metrics.push_back(k);
    }
  }
  auto add = [&](const std::string& label, auto has, auto cell) {
    std::vector<std::string> row{label};
    std::size_t present = 0;
    for (const auto& c : cols) {
      const bool here = has(c);
      present += here;
      row.push_back(here ? cell(c) : "-");
    }
    rows.push_back({row, present});
  };
  for (const auto& d : design) {
    add(WithUnitSymbol(d), [&](const Column& c) { return c.point->design.count(d) > 0; },
        [&](const Column& c) { return CellText(c.point->design.at(d)); });
  }
  add("objective", [](const Column&) { return true; }, [](const Column& c) {
    const SummaryGoal& goal = c.study->summary.objective;
    return CellText(c.point->objective) + " (" + goal.sense() + " " + goal.metric + ")";
  });
  add("feasible", [](const Column&) { return true; }, [](const Column& c) { return YesNo(c.point->feasible); });
  for (const auto& m : metrics) {
    add(WithUnitSymbol(m), [&](const Column& c) { return c.point->metrics.count(m) > 0; },
        [&](const Column& c) { return MetricCell(c.point->metrics, m); });
  }
  for (auto& [row, present] : rows) (present == cols.size() ? shared : rest).push_back(row);
  return {shared, rest};
}

// The studies of one [sweep] (those whose summary names the swept values), in the order
// given; empty unless at least two share one base name and one swept key.
struct SweepGroup {
  std::string base, key;
  std::vector<const StudyResults*> studies;
};
std::vector<SweepGroup> SweepGroups(const std::vector<StudyResults>& studies) {
  std::vector<SweepGroup> groups;
  for (const StudyResults& s : studies) {
    const SummaryStudy& st = s.summary.study;
    // One swept number: a value on an axis (a swept load box is a table of studies only).
    if (st.sweep.size() != 1 || st.sweep.begin()->second.values.size() != 1) continue;
    const std::string base = st.name.substr(0, st.name.find('.')), key = st.sweep.begin()->first;
    auto it = std::find_if(groups.begin(), groups.end(), [&](const SweepGroup& g) { return g.base == base && g.key == key; });
    if (it == groups.end()) it = groups.insert(groups.end(), {base, key, {}});
    it->studies.push_back(&s);
  }
  std::erase_if(groups, [](const SweepGroup& g) { return g.studies.size() < 2; });
  return groups;
}

// A sweep: the swept value as a column, each study's optimum and reference beside it; the
// optimum's design variables, the objective and every metric plotted against it.
void SweepGroupSection(Html& h, std::ostringstream& md, const SweepGroup& g) {
  h.Tag("h2", "Sweep of " + g.base + " over " + g.key);
  std::vector<std::vector<std::string>> rows{{WithUnitSymbol(g.key), "best", "objective", "reference objective"}};
  std::vector<std::string> design;
  for (const SummaryDesignVariable& d : g.studies.front()->summary.design_variables) design.push_back(d.name);
  for (const auto& d : design) rows[0].push_back(WithUnitSymbol(d));
  std::map<std::string, std::pair<Points, std::vector<double>>> series;  // label -> points and errors
  std::vector<std::string> order;
  auto point = [&](const std::string& label, double x, double y, double se) {
    if (!series.count(label)) order.push_back(label);
    series[label].first.push_back({x, y});
    series[label].second.push_back(se);
  };
  for (const StudyResults* s : g.studies) {
    const double x = s->summary.study.sweep.at(g.key).values.at(0);
    const SummaryPoint* best = s->summary.BestFeasible();
    const SummaryPoint* reference = s->summary.Reference();
    std::vector<std::string> row{CellText(x), best ? best->label : "-", best ? CellText(best->objective) : "-",
                                 reference ? CellText(reference->objective) : "-"};
    for (const auto& d : design) row.push_back(best ? CellText(ValueOr(best->design, d)) : "-");
    rows.push_back(row);
    const std::string& objective = s->summary.objective.metric;
    for (const auto& [which, p] : {std::pair<std::string, const SummaryPoint*>{"optimum", best}, {"reference", reference}}) {
      if (!p) continue;
      const std::string se = StandardErrorKey(objective, p->metrics);
      point("objective: " + which, x, p->objective, se.empty() ? NAN : p->metrics.at(se));
      if (which == "optimum") {
        for (const auto& d : design) point("design: " + d, x, ValueOr(p->design, d), NAN);
      }
    }
  }
  h.Raw("<div class=\"scroll\">");
  h.Table(rows);
  h.Raw("</div>\n");
  md << "## Sweep of " << g.base << " over " << g.key << "\n\n" << RenderTable(rows, true) << '\n';
  // One plot for the objective (optimum and reference, with standard errors when
  // Monte-Carlo), one for the optimum's design variables.
  const std::string objective = g.studies.front()->summary.objective.metric;
  SvgPlot obj("Objective against " + Label(g.key), Label(g.key), Label(objective), 440, 300);
  SvgPlot dv("The optimum's design against " + Label(g.key), Label(g.key), "design variable", 440, 300);
  std::size_t k = 0;
  for (const auto& label : order) {
    const auto& [pts, err] = series[label];
    const bool is_design = label.rfind("design: ", 0) == 0;
    const std::string colour = label == "objective: reference" ? kReference : kPalette[k++ % std::size(kPalette)];
    (is_design ? dv : obj).AddWithErrors(is_design ? Label(label.substr(8)) : label, pts, err,
                                         {Marker::kDot, colour, 3.5, 1.4});
  }
  h.Figure(obj, "The best objective of each study of the sweep and the reference's, against the swept value (error "
                "bars: one Monte-Carlo standard error, when the objective has one).");
  h.Figure(dv, "Each design variable of the optimum against the swept value.");
}

constexpr const char* kStyle = R"(
body { font-family: sans-serif; margin: 24px auto; max-width: 1240px; color: #222; line-height: 1.35; }
h1 { margin-bottom: 4px; } h2 { border-bottom: 2px solid #1f77b4; padding-bottom: 4px; margin-top: 40px; }
table { border-collapse: collapse; margin: 8px 0 16px; font-size: 13px; }
th, td { border: 1px solid #ccc; padding: 3px 8px; text-align: left; vertical-align: top; }
th { background: #f0f4f8; } table.kv td:first-child { color: #555; }
figure { display: inline-block; margin: 8px 12px 16px 0; vertical-align: top; max-width: 580px; }
figcaption { font-size: 12px; color: #555; } .note { color: #555; font-size: 13px; } .error { color: #d62728; }
nav a { margin-right: 14px; } div.scroll { overflow-x: auto; max-width: 100%; } .warning { color: #8a5300; }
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
  document.body.setAttribute('data-height', String(Math.ceil(document.documentElement.scrollHeight)));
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
    const BatchManifest manifest = BatchManifestFromJson(ReadJsonFile(d / "batch.json"), (d / "batch.json").string());
    for (const BatchEntry& e : manifest.entries) {
      if (fs::exists(EntryFolder(d, e) / "summary.json")) out.push_back(EntryFolder(d, e));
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
  if (studies.size() == 1) title += ": " + studies[0].summary.study.name;
  h.Raw("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" + Escape(title) +
        "</title>\n<style>" + kStyle + "</style></head>\n<body>\n");
  h.Tag("h1", title);
  h.Raw("<nav>");
  for (const auto& s : studies) h.Raw("<a href=\"#" + Escape(StudyId(s)) + "\">" + Escape(s.summary.study.name) + "</a>");
  h.Raw("</nav>\n");
  std::ostringstream md;
  md << "# " << title << "\n\n";
  const auto [shared, rest] = Comparison(studies);
  if (studies.size() > 1 && shared[0].size() > 1) {
    h.Tag("h2", "Optimal geometries compared with the published ones");
    h.Tag("p", "Each study's best feasible design next to its reference: first what every column "
               "has, then what only some have. Monte-Carlo estimates are given ± one standard error.",
          "class=\"note\"");
    h.Raw("<div class=\"scroll\">");
    h.Table(shared);
    h.Raw("</div>\n");
    md << "## Optimal geometries compared with the published ones\n\n" << RenderTable(shared, true) << '\n';
    if (rest.size() > 1) {
      h.Tag("h3", "Quantities only some of the studies have");
      h.Raw("<div class=\"scroll\">");
      h.Table(rest);
      h.Raw("</div>\n");
      md << "### Quantities only some of the studies have\n\n" << RenderTable(rest, true) << '\n';
    }
  }
  for (const SweepGroup& g : SweepGroups(studies)) SweepGroupSection(h, md, g);
  for (const auto& s : studies) {
    Header(h, s);
    DesignAgainstBounds(h, s);
    if (!s.summary.points.empty()) {
      h.Tag("h3", "Designs compared");
      h.Table(PointTable(s));
    }
    if (!s.history.rows.empty()) {
      h.Tag("h3", "Plots");
      h.Tag("h4", "Objective history, one panel per run");
      HistoryPlots(h, s);
      DesignMaps(h, s);
      ParetoPlot(h, s);
    }
    RobotLayouts(h, s);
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
