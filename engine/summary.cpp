// Renders summary.json for people: a terminal table (rehabopt run) and summary.md.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "engine/run.hpp"

namespace rehabopt {
namespace {
using Rows = std::vector<std::vector<std::string>>;


std::string Bounds(double lo, double hi) {
  std::string s(1, '[');
  s += CellText(lo);
  s += ", ";
  s += CellText(hi);
  s += ']';
  return s;
}

Rows RunRows(const RunSummary& s) {
  Rows rows{{"back-end", "termination", "evaluations", "wall time (s)", "best objective", "violation", "feasible"}};
  for (const SummaryRun& r : s.runs) {
    const bool ok = r.best && r.best->ok;
    rows.push_back({r.backend, r.termination, CellText(static_cast<double>(r.evaluations)), CellText(r.wall_time_s),
                    ok ? CellText(r.best->objective) : "-", ok ? CellText(r.best->violation) : "-",
                    r.best ? YesNo(r.best->feasible) : "-"});
  }
  return rows;
}

// One column per reported point: design, objective, constraints, every metric.
Rows PointRows(const RunSummary& s) {
  Rows rows{{"quantity"}};
  for (const SummaryPoint& p : s.points) rows[0].push_back(p.label);
  auto add = [&](const std::string& name, auto cell) {
    std::vector<std::string> row{name};
    for (const SummaryPoint& p : s.points) row.push_back(cell(p));
    rows.push_back(row);
  };
  auto value = [](const NamedValues& v, const std::string& name) {
    const auto it = v.find(name);
    return it == v.end() ? std::string("-") : CellText(it->second);
  };
  for (const SummaryDesignVariable& d : s.design_variables) {
    add(d.name + " " + Bounds(d.lower, d.upper), [&](const SummaryPoint& p) { return value(p.design, d.name); });
  }
  for (const SummaryDerived& d : s.derived_parameters) {
    add(d.name + " = " + d.expression, [&](const SummaryPoint& p) { return value(p.derived, d.name); });
  }
  add("objective: " + std::string(s.objective.maximize ? "maximize " : "minimize ") + s.objective.metric,
      [](const SummaryPoint& p) { return p.ok ? CellText(p.objective) : "-"; });
  for (std::size_t i = 0; i < s.constraints.size(); ++i) {
    const SummaryBounds& c = s.constraints[i];
    add("constraint: " + c.metric + " in " + Bounds(c.lower, c.upper), [&](const SummaryPoint& p) {
      if (i >= p.constraints.size()) return std::string("-");
      const SummaryConstraintValue& pc = p.constraints[i];
      return CellText(pc.value) + (pc.satisfied ? "" : " (violated)");
    });
  }
  add("feasible", [](const SummaryPoint& p) { return YesNo(p.feasible); });
  if (!s.points.empty() && s.points[0].ok) {
    for (const auto& metric : s.points[0].metrics) {
      const std::string& name = metric.first;  // a structured binding cannot be captured (clang 14)
      add(name, [&](const SummaryPoint& p) { return p.ok ? value(p.metrics, name) : "-"; });
    }
  }
  return rows;
}

std::string DesignText(const NamedValues& design) {
  std::string text;
  for (const auto& [name, v] : design) text += ", " + name + " " + CellText(v);
  return text;
}

std::vector<std::string> Notes(const RunSummary& s) {
  std::vector<std::string> notes;
  for (const SummaryRun& r : s.runs) {
    std::string line = r.backend + ": " + r.termination_text;
    if (!r.message.empty()) line += " (" + r.message + ")";
    if (r.failed_evaluations > 0) {
      line += "; " + std::to_string(r.failed_evaluations) +
              " evaluations failed and count as infeasible (see the record: rehabopt export)";
    }
    notes.push_back(line);
    if (r.multistart) {
      std::string line = r.backend + ": " + std::to_string(r.starts.size()) + " starts reached " +
                         std::to_string(r.distinct_optima.size()) + " distinct optima";
      for (std::size_t i = 0; i < r.distinct_optima.size() && i < 5; ++i) {
        const SummaryPoint& o = r.distinct_optima[i];
        line += i == 0 ? ": " : "; ";
        line += "objective " + (o.ok ? CellText(o.objective) : std::string("-")) + " (" +
                std::to_string(o.starts.value_or(0)) + " starts" + DesignText(o.design) + ")";
      }
      notes.push_back(line);
    }
    if (const auto& f = r.feasible_region) {
      std::string region = "grid feasible region: " + std::to_string(f->feasible_nodes) + " of " +
                           std::to_string(f->nodes) + " nodes (" + CellText(f->feasible_fraction * 100) + " %)";
      if (f->measure && !f->measure_unit.empty()) {
        std::string cells;
        for (const auto& [name, step] : f->cell) cells += (cells.empty() ? "" : " x ") + CellText(step);
        region += ", " + CellText(*f->measure) + " +- " + CellText(f->measure_uncertainty) + " " + f->measure_unit +
                  " (trapezoid rule on cells of " + cells + ")";
      }
      for (const auto& [name, ext] : f->extents) region += "; " + name + " " + Bounds(ext.first, ext.second);
      notes.push_back(region);
    }
  }
  if (const auto& d = s.reference_dominance) {
    std::string metrics;
    for (const SummaryGoal& m : d->metrics) {
      metrics += (metrics.empty() ? "" : ", ") + std::string(m.maximize ? "maximize " : "minimize ") + m.metric;
    }
    std::string line = "reference '" + d->reference + "' ";
    if (d->dominated) {
      line += "is dominated (" + metrics + ") by " + std::to_string(d->dominating_evaluations) + " of " +
              std::to_string(d->feasible_evaluations) + " feasible evaluated designs";
      std::string by;
      for (const std::string& b : d->dominated_by_reported_points) by += (by.empty() ? "" : ", ") + b;
      if (!by.empty()) line += ", among them " + by;
      if (d->dominating_front_points) {
        line += "; " + std::to_string(d->dominating_front_points->size()) + " members of the Pareto front dominate it";
      }
    } else {
      line += "is not dominated (" + metrics + ") by any of " + std::to_string(d->feasible_evaluations) +
              " feasible evaluated designs";
    }
    notes.push_back(line);
  }
  return notes;
}

// Multi-objective studies: the front along its first objective (at most `limit` rows).
Rows FrontRows(const RunSummary& s, std::size_t limit) {
  if (!s.pareto) return {};
  Rows rows{{"run"}};
  const ParetoSummary& p = *s.pareto;
  for (const SummaryDesignVariable& d : s.design_variables) rows[0].push_back(d.name);
  for (const SummaryGoal& o : p.objectives) rows[0].push_back((o.maximize ? "maximize " : "minimize ") + o.metric);
  const auto& front = p.front;
  auto value = [](const NamedValues& v, const std::string& name) {
    const auto it = v.find(name);
    return it == v.end() ? std::string("-") : CellText(it->second);
  };
  for (std::size_t i = 0; i < front.size(); ++i) {
    // Evenly spread rows when the front is long.
    const std::size_t k = front.size() <= limit ? i : i * (front.size() - 1) / (limit - 1);
    if (front.size() > limit && i >= limit) break;
    const FrontMember& m = front[k];
    std::vector<std::string> row{m.run};
    for (const SummaryDesignVariable& d : s.design_variables) row.push_back(value(m.design, d.name));
    for (const SummaryGoal& o : p.objectives) row.push_back(value(m.objectives, o.metric));
    rows.push_back(row);
  }
  return rows;
}

// One table per analysis: its values at each design it ran at.
std::vector<std::pair<std::string, Rows>> AnalysisTables(const RunSummary& s) {
  std::vector<std::pair<std::string, Rows>> out;
  for (const SummaryAnalysis& a : s.analyses) {
    std::string title = a.name + " at " + a.at;
    Rows rows{{"value", ""}};
    if (a.error) {
      rows.push_back({"error", *a.error});
    } else {
      for (const auto& [name, v] : a.values) rows.push_back({name, CellText(v)});
      std::string files;
      for (const std::string& f : a.files) files += (files.empty() ? "" : ", ") + f;
      if (!files.empty()) title += " (tables: " + files + ")";
    }
    out.emplace_back(title, rows);
  }
  return out;
}

// "; hypervolume 0.12 up to (a 1.1, b 3.3); each run's own front: nsga2 0.11, ..." or "".
std::string HypervolumeText(const ParetoSummary& p) {
  if (!p.hypervolume) return "";
  std::string reference, runs;
  for (const auto& [name, v] : p.hypervolume->reference) reference += (reference.empty() ? "" : ", ") + name + " " + CellText(v);
  for (const auto& [run, v] : p.hypervolume->runs) runs += (runs.empty() ? "" : ", ") + run + " " + CellText(v);
  return ". Hypervolume " + CellText(p.hypervolume->value) + " up to (" + reference + "); each run's own front: " + runs;
}

// The front's size and where its members come from: each contributing run, with the
// sweep's settings for the runs that swept it ("epsilon_constraint:nlopt:LN_COBYLA").
std::string FrontHeading(const RunSummary& s) {
  const ParetoSummary& p = *s.pareto;
  std::vector<std::pair<std::string, int>> from;
  for (const FrontMember& m : p.front) {
    auto it = std::find_if(from.begin(), from.end(), [&](const auto& f) { return f.first == m.run; });
    if (it == from.end()) it = from.insert(from.end(), {m.run, 0});
    ++it->second;
  }
  std::string sources;
  for (const auto& [run, n] : from) sources += (sources.empty() ? "" : ", ") + std::to_string(n) + " from " + run;
  const bool swept = std::any_of(s.runs.begin(), s.runs.end(), [&](const SummaryRun& r) { return r.backend.starts_with(p.method + ":"); });
  return "Pareto front: " + std::to_string(p.front.size()) + " non-dominated of " +
         std::to_string(p.feasible_evaluations) + " feasible evaluations (" + (sources.empty() ? "none" : sources) +
         (swept ? "; " + p.method + " over " + std::to_string(p.points) + " points per objective axis" : "") +
         "; every member in summary.json)" + HypervolumeText(p);
}

}  // namespace

std::string CellText(double v) {
  if (!std::isfinite(v)) return "-";  // none, or an open bound
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

std::string CellText(const std::optional<double>& v) { return v ? CellText(*v) : "-"; }

std::string YesNo(bool b) { return b ? "yes" : "no"; }

std::string CellText(const SweptValue& v) {
  if (v.values.size() == 1) return CellText(v.values[0]);
  std::string all;
  for (const double x : v.values) all += (all.empty() ? "" : ", ") + CellText(x);
  return "[" + all + "]";
}

std::string CellText(const nlohmann::json& v) {
  if (v.is_null()) return "-";
  if (v.is_boolean()) return YesNo(v.get<bool>());
  if (v.is_string()) return v.get<std::string>();
  if (v.is_array()) {  // a swept load box, [100, 150]
    std::string all;
    for (const auto& e : v) {
      if (!all.empty()) all += ", ";
      all += CellText(e);
    }
    return "[" + all + "]";
  }
  if (!v.is_number()) return v.dump();
  return CellText(v.get<double>());
}

namespace {
// Display width of UTF-8 text: one column per code point (the units and Greek letters of
// our cells are all single-width).
std::size_t DisplayWidth(const std::string& text) {
  std::size_t n = 0;
  for (const unsigned char c : text) n += (c & 0xC0) != 0x80 ? 1 : 0;
  return n;
}

void RenderRows(std::ostringstream& os, const std::vector<std::vector<std::string>>& rows,
                const std::vector<std::size_t>& columns, const std::vector<std::size_t>& width, bool markdown) {
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const auto& r = rows[k];
    for (std::size_t j = 0; j < columns.size(); ++j) {
      const std::size_t i = columns[j];
      const std::string cell = i < r.size() ? r[i] : "";
      os << (markdown ? "| " : (j ? "  " : "")) << cell << std::string(width[i] - DisplayWidth(cell), ' ')
         << (markdown ? " " : "");
    }
    os << (markdown ? "|" : "") << '\n';
    if (k == 0) {
      for (std::size_t j = 0; j < columns.size(); ++j) {
        os << (markdown ? "|" : (j ? "  " : "")) << std::string(width[columns[j]] + (markdown ? 2 : 0), '-');
      }
      os << (markdown ? "|" : "") << '\n';
    }
  }
}
}  // namespace

std::string RenderTable(const std::vector<std::vector<std::string>>& rows, bool markdown) {
  std::vector<std::size_t> width;
  for (const auto& r : rows) {
    width.resize(std::max(width.size(), r.size()));
    for (std::size_t i = 0; i < r.size(); ++i) width[i] = std::max(width[i], DisplayWidth(r[i]));
  }
  std::ostringstream os;
  if (markdown || width.empty()) {
    std::vector<std::size_t> all(width.size());
    for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
    RenderRows(os, rows, all, width, markdown);
    return os.str();
  }
  // A text table wider than the terminal is printed in parts, each repeating the first
  // column (as R prints a wide data frame); a part always takes at least one more column.
  std::size_t next = 1;
  do {
    std::vector<std::size_t> part{0};
    std::size_t used = width[0];
    while (next < width.size() && (part.size() == 1 || used + 2 + width[next] <= kTextTableWidth)) {
      used += 2 + width[next];
      part.push_back(next++);
    }
    if (part.size() > 1 && part[1] > 1) os << '\n';  // the parts after the first are set apart
    RenderRows(os, rows, part, width, false);
  } while (next < width.size());
  return os.str();
}

std::string SummaryText(const RunSummary& s) {
  std::ostringstream os;
  const SummaryStudy& st = s.study;
  os << "study " << st.name << ": " << st.description << "\n"
     << "problem " << st.problem << ", seed " << st.seed << ", threads " << st.threads << ", results in "
     << st.results_dir << "\n\n";
  if (!s.runs.empty()) os << RenderTable(RunRows(s), false) << '\n' << RenderTable(PointRows(s), false) << '\n';
  for (const auto& [title, rows] : AnalysisTables(s)) os << title << "\n" << RenderTable(rows, false) << '\n';
  if (s.pareto) os << FrontHeading(s) << "\n" << RenderTable(FrontRows(s, 15), false) << '\n';
  for (const auto& n : Notes(s)) os << "- " << n << '\n';
  return os.str();
}

std::string SummaryMarkdown(const RunSummary& s) {
  std::ostringstream os;
  const SummaryStudy& st = s.study;
  os << "# " << st.name << "\n\n"
     << st.description << "\n\n"
     << "Problem `" << st.problem << "`, study file `" << st.file << "`, seed " << st.seed << ", " << st.threads
     << " threads, rehabopt " << st.rehabopt_version << ", started " << st.started_utc << ".\n\n";
  if (!s.runs.empty()) {
    os << "## Runs\n\n" << RenderTable(RunRows(s), true) << "\n## Designs compared\n\n" << RenderTable(PointRows(s), true) << '\n';
  }
  for (const auto& [title, rows] : AnalysisTables(s)) os << "## " << title << "\n\n" << RenderTable(rows, true) << '\n';
  if (s.pareto) os << "## " << FrontHeading(s) << "\n\n" << RenderTable(FrontRows(s, 40), true) << '\n';
  os << "## Notes\n\n";
  for (const auto& n : Notes(s)) os << "- " << n << '\n';
  return os.str();
}

}  // namespace rehabopt
