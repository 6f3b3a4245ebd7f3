// Renders summary.json for people: a terminal table (rehabopt run) and summary.md.
#include <cstdio>
#include <sstream>

#include "engine/run.hpp"

namespace rehabopt {
namespace {
using nlohmann::json;
using Rows = std::vector<std::vector<std::string>>;


std::string Bounds(const json& lo, const json& hi) {
  std::string s(1, '[');
  s += CellText(lo);
  s += ", ";
  s += CellText(hi);
  s += ']';
  return s;
}

Rows RunRows(const json& s) {
  Rows rows{{"back-end", "termination", "evaluations", "wall time (s)", "best objective", "violation", "feasible"}};
  for (const json& r : s["runs"]) {
    const json best = r.value("best", json::object());
    rows.push_back({r["backend"].get<std::string>(), r["termination"].get<std::string>(), CellText(r["evaluations"]),
                    CellText(r["wall_time_s"]), best.contains("objective") ? CellText(best["objective"]) : "-",
                    best.contains("violation") ? CellText(best["violation"]) : "-",
                    best.contains("feasible") ? CellText(best["feasible"]) : "-"});
  }
  return rows;
}

// One column per reported point: design, objective, constraints, every metric.
Rows PointRows(const json& s) {
  Rows rows{{"quantity"}};
  for (const json& p : s["points"]) rows[0].push_back(p["label"].get<std::string>());
  auto add = [&](const std::string& name, auto cell) {
    std::vector<std::string> row{name};
    for (const json& p : s["points"]) row.push_back(cell(p));
    rows.push_back(row);
  };
  for (const json& d : s["design_variables"]) {
    const std::string n = d["name"];
    add(n + " " + Bounds(d["lower"], d["upper"]), [&](const json& p) { return CellText(p["design"][n]); });
  }
  for (const json& d : s.value("derived_parameters", json::array())) {
    const std::string n = d["name"];
    add(n + " = " + d["expression"].get<std::string>(),
        [&](const json& p) { return CellText(p.value("derived", json::object()).value(n, json())); });
  }
  add("objective: " + s["objective"]["sense"].get<std::string>() + " " + s["objective"]["metric"].get<std::string>(),
      [](const json& p) { return p.contains("objective") ? CellText(p["objective"]) : "-"; });
  for (std::size_t i = 0; i < s["constraints"].size(); ++i) {
    const json& c = s["constraints"][i];
    add("constraint: " + c["metric"].get<std::string>() + " in " + Bounds(c["lower"], c["upper"]),
        [&](const json& p) {
          if (!p.contains("constraints")) return std::string("-");
          const json& pc = p["constraints"][i];
          return CellText(pc["value"]) + (pc["satisfied"].get<bool>() ? "" : " (violated)");
        });
  }
  add("feasible", [](const json& p) { return CellText(p["feasible"]); });
  if (!s["points"].empty() && s["points"][0].contains("metrics")) {
    for (const auto& item : s["points"][0]["metrics"].items()) {
      const std::string& name = item.key();
      add(name, [&](const json& p) { return p.contains("metrics") ? CellText(p["metrics"][name]) : "-"; });
    }
  }
  return rows;
}

std::vector<std::string> Notes(const json& s) {
  std::vector<std::string> notes;
  for (const json& r : s["runs"]) {
    std::string line = r["backend"].get<std::string>() + ": " + r["termination_text"].get<std::string>();
    if (!r["message"].get<std::string>().empty()) line += " (" + r["message"].get<std::string>() + ")";
    if (r["failed_evaluations"].get<int>() > 0) {
      line += "; " + CellText(r["failed_evaluations"]) + " evaluations failed and count as infeasible (see the record: rehabopt export)";
    }
    notes.push_back(line);
    if (r.contains("distinct_optima")) {
      const json& optima = r["distinct_optima"];
      std::string line = r["backend"].get<std::string>() + ": " + CellText(r["starts"].size()) + " starts reached " +
                         CellText(optima.size()) + " distinct optima";
      for (std::size_t i = 0; i < optima.size() && i < 5; ++i) {
        const json& o = optima[i];
        line += i == 0 ? ": " : "; ";
        line += "objective " + (o.contains("objective") ? CellText(o["objective"]) : std::string("-")) + " (" +
                CellText(o["starts"]) + " starts";
        for (const auto& [name, v] : o["design"].items()) line += ", " + name + " " + CellText(v);
        line += ")";
      }
      notes.push_back(line);
    }
    if (r.contains("feasible_region")) {
      const json& f = r["feasible_region"];
      std::string region = "grid feasible region: " + CellText(f["feasible_nodes"]) + " of " + CellText(f["nodes"]) +
                           " nodes (" + CellText(f["feasible_fraction"].get<double>() * 100) + " %)";
      if (f.contains("feasible_measure") && !f["measure_unit"].get<std::string>().empty()) {
        std::string cells;
        for (const auto& [name, step] : f["cell"].items()) cells += (cells.empty() ? "" : " x ") + CellText(step);
        region += ", " + CellText(f["feasible_measure"]) + " +- " + CellText(f["feasible_measure_uncertainty"]) + " " +
                  f["measure_unit"].get<std::string>() + " (trapezoid rule on cells of " + cells + ")";
      }
      for (const auto& [name, ext] : f["extents"].items()) region += "; " + name + " " + Bounds(ext[0], ext[1]);
      notes.push_back(region);
    }
  }
  if (s.contains("reference_dominance")) {
    const json& d = s["reference_dominance"];
    std::string metrics;
    for (const json& m : d["metrics"]) {
      metrics += (metrics.empty() ? "" : ", ") + m["sense"].get<std::string>() + " " + m["metric"].get<std::string>();
    }
    std::string line = "reference '" + d["reference"].get<std::string>() + "' ";
    if (d["dominated"].get<bool>()) {
      line += "is dominated (" + metrics + ") by " + CellText(d["dominating_evaluations"]) + " of " +
              CellText(d["feasible_evaluations"]) + " feasible evaluated designs";
      std::string by;
      for (const json& b : d["dominated_by_reported_points"]) by += (by.empty() ? "" : ", ") + b.get<std::string>();
      if (!by.empty()) line += ", among them " + by;
      if (d.contains("dominating_front_points")) {
        line += "; " + CellText(d["dominating_front_points"].size()) + " members of the Pareto front dominate it";
      }
    } else {
      line += "is not dominated (" + metrics + ") by any of " + CellText(d["feasible_evaluations"]) +
              " feasible evaluated designs";
    }
    notes.push_back(line);
  }
  return notes;
}

// Multi-objective studies: the front along its first objective (at most `limit` rows).
Rows FrontRows(const json& s, std::size_t limit) {
  Rows rows{{"run"}};
  if (!s.contains("pareto")) return {};
  const json& p = s["pareto"];
  for (const json& d : s["design_variables"]) rows[0].push_back(d["name"].get<std::string>());
  for (const json& o : p["objectives"]) rows[0].push_back(o["sense"].get<std::string>() + " " + o["metric"].get<std::string>());
  const json& front = p["front"];
  for (std::size_t i = 0; i < front.size(); ++i) {
    // Evenly spread rows when the front is long.
    const std::size_t k = front.size() <= limit ? i : i * (front.size() - 1) / (limit - 1);
    if (front.size() > limit && i >= limit) break;
    const json& m = front[k];
    std::vector<std::string> row{m["run"].get<std::string>()};
    for (const json& d : s["design_variables"]) row.push_back(CellText(m["design"][d["name"].get<std::string>()]));
    for (const json& o : p["objectives"]) row.push_back(CellText(m["objectives"][o["metric"].get<std::string>()]));
    rows.push_back(row);
  }
  return rows;
}

// One table per analysis: its values at each design it ran at.
std::vector<std::pair<std::string, Rows>> AnalysisTables(const json& s) {
  std::vector<std::pair<std::string, Rows>> out;
  if (!s.contains("analyses")) return out;
  for (const json& a : s["analyses"]) {
    std::string title = a.value("name", a["kind"].get<std::string>()) + " at " + a["at"].get<std::string>();
    Rows rows{{"value", ""}};
    if (a.contains("error")) {
      rows.push_back({"error", a["error"].get<std::string>()});
    } else {
      for (const auto& [name, v] : a["values"].items()) rows.push_back({name, CellText(v)});
      std::string files;
      for (const json& f : a["files"]) files += (files.empty() ? "" : ", ") + f.get<std::string>();
      if (!files.empty()) title += " (tables: " + files + ")";
    }
    out.emplace_back(title, rows);
  }
  return out;
}

std::string FrontHeading(const json& s) {
  const json& p = s["pareto"];
  return "Pareto front: " + CellText(p["front"].size()) + " non-dominated of " + CellText(p["feasible_evaluations"]) +
         " feasible evaluations (" + p["method"].get<std::string>() + ", " + CellText(p["points"]) +
         " points per objective axis; every member in summary.json)";
}

}  // namespace

std::string CellText(const nlohmann::json& v) {
  if (v.is_null()) return "-";
  if (v.is_boolean()) return v.get<bool>() ? "yes" : "no";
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
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v.get<double>());
  return buf;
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

std::string SummaryText(const json& s) {
  std::ostringstream os;
  const json& st = s["study"];
  os << "study " << st["name"].get<std::string>() << ": " << st["description"].get<std::string>() << "\n"
     << "problem " << st["problem"].get<std::string>() << ", seed " << CellText(st["seed"]) << ", threads "
     << CellText(st["threads"]) << ", results in " << st["results_dir"].get<std::string>() << "\n\n";
  if (!s["runs"].empty()) os << RenderTable(RunRows(s), false) << '\n' << RenderTable(PointRows(s), false) << '\n';
  for (const auto& [title, rows] : AnalysisTables(s)) os << title << "\n" << RenderTable(rows, false) << '\n';
  if (s.contains("pareto")) os << FrontHeading(s) << "\n" << RenderTable(FrontRows(s, 15), false) << '\n';
  for (const auto& n : Notes(s)) os << "- " << n << '\n';
  return os.str();
}

std::string SummaryMarkdown(const json& s) {
  std::ostringstream os;
  const json& st = s["study"];
  os << "# " << st["name"].get<std::string>() << "\n\n"
     << st["description"].get<std::string>() << "\n\n"
     << "Problem `" << st["problem"].get<std::string>() << "`, study file `" << st["file"].get<std::string>()
     << "`, seed " << CellText(st["seed"]) << ", " << CellText(st["threads"]) << " threads, rehabopt "
     << st["rehabopt_version"].get<std::string>() << ", started " << st["started_utc"].get<std::string>()
     << ".\n\n";
  if (!s["runs"].empty()) {
    os << "## Runs\n\n" << RenderTable(RunRows(s), true) << "\n## Designs compared\n\n" << RenderTable(PointRows(s), true) << '\n';
  }
  for (const auto& [title, rows] : AnalysisTables(s)) os << "## " << title << "\n\n" << RenderTable(rows, true) << '\n';
  if (s.contains("pareto")) os << "## " << FrontHeading(s) << "\n\n" << RenderTable(FrontRows(s, 40), true) << '\n';
  os << "## Notes\n\n";
  for (const auto& n : Notes(s)) os << "- " << n << '\n';
  return os.str();
}

}  // namespace rehabopt
