#include "engine/run_summary.hpp"

#include <cmath>

#include "engine/files.hpp"
#include "engine/json_reader.hpp"

namespace rehabopt {
namespace {
using nlohmann::json;

json Number(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }



json Values(const NamedValues& v) {
  json j = json::object();
  for (const auto& [name, value] : v) j[name] = Number(value);
  return j;
}

template <class T, class F>
json Array(const std::vector<T>& items, F&& to_json) {
  json j = json::array();
  for (const T& item : items) j.push_back(to_json(item));
  return j;
}

json GoalJson(const SummaryGoal& g) { return ToJson(g); }

json Member(const FrontMember& m) {
  json j{{"run", m.run}, {"design", Values(m.design)}};
  if (!m.objectives.empty()) j["objectives"] = Values(m.objectives);
  return j;
}

json Region(const FeasibleRegion& f) {
  json extents = json::object();
  for (const auto& [name, e] : f.extents) extents[name] = {e.first, e.second};
  json j{{"nodes", f.nodes}, {"feasible_nodes", f.feasible_nodes}, {"feasible_fraction", f.feasible_fraction},
         {"measure_unit", f.measure_unit}, {"cell", Values(f.cell)}, {"extents", extents}};
  if (f.measure) j["feasible_measure"] = *f.measure;
  if (f.measure_uncertainty) j["feasible_measure_uncertainty"] = *f.measure_uncertainty;
  return j;
}

json Run(const SummaryRun& r) {
  json j{{"backend", r.backend}, {"termination", r.termination}, {"termination_text", r.termination_text},
         {"message", r.message}, {"evaluations", r.evaluations}, {"failed_evaluations", r.failed_evaluations},
         {"wall_time_s", r.wall_time_s}};
  if (r.best) j["best"] = ToJson(*r.best);
  if (r.feasible_region) j["feasible_region"] = Region(*r.feasible_region);
  if (r.multistart) {
    j["distinct_optima"] = Array(r.distinct_optima, [](const SummaryPoint& p) { return ToJson(p); });
    j["starts"] = Array(r.starts, [](const MultiStartStart& s) {
      json sj{{"start", Values(s.start)}, {"termination", s.termination}, {"evaluations", s.evaluations}};
      if (s.objective) sj["objective"] = Number(*s.objective);
      if (s.feasible) sj["feasible"] = *s.feasible;
      return sj;
    });
  }
  if (r.pareto_front_size) j["pareto_front_size"] = *r.pareto_front_size;
  return j;
}

json Study(const SummaryStudy& s) {
  json j{{"name", s.name}, {"description", s.description}, {"file", s.file}, {"problem", s.problem},
         {"seed", s.seed}, {"threads", s.threads}, {"rehabopt_version", s.rehabopt_version},
         {"started_utc", s.started_utc}, {"results_dir", s.results_dir}};
  if (!s.sweep.empty()) j["sweep"] = ToJson(s.sweep);
  if (s.resumed) j["resumed"] = true;
  return j;
}

double Bound(const JsonNode& n, double none) {
  const double v = n.Num();
  return std::isnan(v) ? none : v;
}

FrontMember ReadMember(const JsonNode& n) {
  return {n["run"].Str(), n["design"].Values(), n.Has("objectives") ? n["objectives"].Values() : NamedValues{}};
}

}  // namespace

SummaryPoint ReadSummaryPoint(const JsonNode& n) {
  SummaryPoint p;
  p.label = n["label"].Str();
  p.design = n["design"].Values();
  if (n.Has("derived")) p.derived = n["derived"].Values();
  const std::string status = n["status"].Str();
  if (status != "ok" && status != "failed") n["status"].Fail("is '" + status + "', not ok or failed");
  p.ok = status == "ok";
  p.feasible = n["feasible"].Bool();
  if (!p.ok) {
    p.message = n["message"].Str();
  } else {
    p.objective = n["objective"].Num();
    p.violation = n["violation"].Num();
    p.constraints = n["constraints"].Map([](const JsonNode& c) {
      return SummaryConstraintValue{c["metric"].Str(), c["value"].Num(), Bound(c["lower"], -INFINITY),
                                    Bound(c["upper"], INFINITY), c["satisfied"].Bool()};
    });
    p.metrics = n["metrics"].Values();
  }
  if (n.Has("reference")) p.reference = n["reference"].Bool();
  if (n.Has("starts")) p.starts = static_cast<int>(n["starts"].Int());
  if (n.Has("samples_factor")) p.samples_factor = static_cast<int>(n["samples_factor"].Int());
  return p;
}

namespace {

FeasibleRegion ReadRegion(const JsonNode& n) {
  FeasibleRegion f;
  f.nodes = n["nodes"].Int();
  f.feasible_nodes = n["feasible_nodes"].Int();
  f.feasible_fraction = n["feasible_fraction"].Num();
  f.measure_unit = n["measure_unit"].Str();
  f.cell = n["cell"].Values();
  for (const auto& [name, e] : n["extents"].Entries()) {
    const std::vector<JsonNode> ends = e.Items();
    if (ends.size() != 2) e.Fail("is not a [lower, upper] pair");
    f.extents[name] = {ends[0].Num(), ends[1].Num()};
  }
  if (n.Has("feasible_measure")) f.measure = n["feasible_measure"].Num();
  if (n.Has("feasible_measure_uncertainty")) f.measure_uncertainty = n["feasible_measure_uncertainty"].Num();
  return f;
}

SummaryRun ReadRun(const JsonNode& n) {
  SummaryRun r;
  r.backend = n["backend"].Str();
  r.termination = n["termination"].Str();
  r.termination_text = n["termination_text"].Str();
  r.message = n["message"].Str();
  r.evaluations = n["evaluations"].Int();
  r.failed_evaluations = n["failed_evaluations"].Int();
  r.wall_time_s = n["wall_time_s"].Num();
  if (n.Has("best")) r.best = ReadSummaryPoint(n["best"]);
  if (n.Has("feasible_region")) r.feasible_region = ReadRegion(n["feasible_region"]);
  r.multistart = n.Has("distinct_optima");
  if (r.multistart) {
    r.distinct_optima = n["distinct_optima"].Map(ReadSummaryPoint);
    r.starts = n["starts"].Map([](const JsonNode& s) {
      MultiStartStart out{s["start"].Values(), s["termination"].Str(), s["evaluations"].Int(), {}, {}};
      if (s.Has("objective")) out.objective = s["objective"].Num();
      if (s.Has("feasible")) out.feasible = s["feasible"].Bool();
      return out;
    });
  }
  if (n.Has("pareto_front_size")) r.pareto_front_size = n["pareto_front_size"].Int();
  return r;
}

SummaryStudy ReadStudy(const JsonNode& n) {
  SummaryStudy s;
  s.name = n["name"].Str();
  s.description = n["description"].Str();
  s.file = n["file"].Str();
  s.problem = n["problem"].Str();
  const std::int64_t seed = n["seed"].Int();
  if (seed < 0) n["seed"].Fail("is negative");
  s.seed = static_cast<std::uint64_t>(seed);
  s.threads = static_cast<int>(n["threads"].Int());
  s.rehabopt_version = n["rehabopt_version"].Str();
  s.started_utc = n["started_utc"].Str();
  s.results_dir = n["results_dir"].Str();
  if (n.Has("sweep")) s.sweep = ReadSweep(n["sweep"]);
  if (n.Has("resumed")) s.resumed = n["resumed"].Bool();
  return s;
}

}  // namespace

const SummaryPoint* RunSummary::BestFeasible() const {
  const SummaryPoint* best = nullptr;
  for (const SummaryPoint& p : points) {
    if (p.reference || !p.feasible || p.samples_factor) continue;  // the search's own estimates only
    if (!best || (objective.maximize ? p.objective > best->objective : p.objective < best->objective)) best = &p;
  }
  return best;
}

const SummaryPoint* RunSummary::Reference() const {
  for (const SummaryPoint& p : points) {
    if (p.reference && !p.samples_factor) return &p;
  }
  return nullptr;
}

json ToJson(const SummaryPoint& p) {
  json j{{"label", p.label}, {"design", Values(p.design)}, {"status", p.ok ? "ok" : "failed"}, {"feasible", p.feasible}};
  if (!p.derived.empty()) j["derived"] = Values(p.derived);
  if (!p.ok) {
    j["message"] = p.message;
  } else {
    j["objective"] = Number(p.objective);
    j["violation"] = Number(p.violation);
    j["constraints"] = Array(p.constraints, [](const SummaryConstraintValue& c) {
      return json{{"metric", c.metric}, {"value", Number(c.value)}, {"lower", Number(c.lower)},
                  {"upper", Number(c.upper)}, {"satisfied", c.satisfied}};
    });
    j["metrics"] = Values(p.metrics);
  }
  if (p.reference) j["reference"] = true;
  if (p.starts) j["starts"] = *p.starts;
  if (p.samples_factor) j["samples_factor"] = *p.samples_factor;
  return j;
}

json ToJson(const RunSummary& s) {
  json j{{"study", Study(s.study)}, {"objective", ToJson(s.objective)}, {"exit_code", s.exit_code}};
  j["design_variables"] = Array(s.design_variables, [](const SummaryDesignVariable& d) {
    return json{{"name", d.name}, {"lower", d.lower}, {"upper", d.upper}, {"initial", d.initial}};
  });
  if (!s.derived_parameters.empty()) {
    j["derived_parameters"] = Array(s.derived_parameters, [](const SummaryDerived& d) {
      return json{{"name", d.name}, {"expression", d.expression}};
    });
  }
  j["constraints"] = Array(s.constraints, [](const SummaryBounds& c) {
    return json{{"metric", c.metric}, {"lower", Number(c.lower)}, {"upper", Number(c.upper)}};
  });
  j["metrics"] = Array(s.metrics, [](const SummaryMetric& m) {
    return json{{"name", m.name}, {"quantity", m.quantity}, {"unit", m.unit}};
  });
  j["runs"] = Array(s.runs, Run);
  if (s.record) {
    j["record"] = {{"file", s.record->file}, {"computed", s.record->computed},
                   {"served_from_record", s.record->served_from_record}, {"history_rows", s.record->history_rows},
                   {"csv", s.record->csv ? json(*s.record->csv) : json(nullptr)}};
  }
  j["points"] = Array(s.points, [](const SummaryPoint& p) { return ToJson(p); });
  if (s.pareto) {
    j["pareto"] = {{"method", s.pareto->method}, {"points", s.pareto->points},
                   {"objectives", Array(s.pareto->objectives, GoalJson)},
                   {"feasible_evaluations", s.pareto->feasible_evaluations},
                   {"front", Array(s.pareto->front, Member)}};
    if (const auto& hv = s.pareto->hypervolume) {
      json stretches = json::object();
      for (const auto& [run, v] : hv->stretches) stretches[run] = Array(v, Number);
      j["pareto"]["hypervolume"] = {{"value", hv->value}, {"reference", Values(hv->reference)}, {"runs", Values(hv->runs)},
                                    {"stretches", stretches}};
    }
  }
  if (const auto& d = s.reference_dominance) {
    json dj{{"reference", d->reference}, {"metrics", Array(d->metrics, GoalJson)}, {"dominated", d->dominated},
            {"dominating_evaluations", d->dominating_evaluations}, {"feasible_evaluations", d->feasible_evaluations},
            {"dominated_by_reported_points", d->dominated_by_reported_points}};
    if (d->dominating_front_points) dj["dominating_front_points"] = Array(*d->dominating_front_points, Member);
    j["reference_dominance"] = dj;
  }
  if (!s.analyses.empty()) {
    j["analyses"] = Array(s.analyses, [](const SummaryAnalysis& a) {
      json aj{{"kind", a.kind}, {"name", a.name}, {"at", a.at}};
      if (a.error) {
        aj["error"] = *a.error;
      } else {
        aj["values"] = Values(a.values);
        aj["files"] = a.files;
      }
      return aj;
    });
  }
  if (s.interrupted) j["interrupted"] = true;
  return j;
}

json ToJson(const SummaryGoal& g) { return {{"metric", g.metric}, {"sense", g.sense()}}; }

SummaryGoal ReadSummaryGoal(const JsonNode& n) { return {n["metric"].Str(), n["sense"].Maximize()}; }

json ToJson(const std::map<std::string, SweptValue>& sweep) {
  json j = json::object();
  for (const auto& [key, v] : sweep) {
    j[key] = v.whole ? json(static_cast<std::int64_t>(v.values.at(0)))
             : v.values.size() == 1 ? json(v.values[0])
                                    : json(v.values);
  }
  return j;
}

std::map<std::string, SweptValue> ReadSweep(const JsonNode& n) {
  std::map<std::string, SweptValue> sweep;
  for (const auto& [key, v] : n.Entries()) {
    SweptValue& sv = sweep[key];
    if (v.IsArray()) {
      for (const JsonNode& x : v.Items()) sv.values.push_back(x.Num());
    } else {
      sv.whole = v.IsInteger();
      sv.values.push_back(v.Num());
    }
  }
  return sweep;
}

RunSummary RunSummaryFromJson(const json& j, const std::string& where) {
  const JsonNode n(j, "", where);
  RunSummary s;
  s.study = ReadStudy(n["study"]);
  s.design_variables = n["design_variables"].Map([](const JsonNode& d) {
    return SummaryDesignVariable{d["name"].Str(), d["lower"].Num(), d["upper"].Num(), d["initial"].Num()};
  });
  if (n.Has("derived_parameters")) {
    s.derived_parameters = n["derived_parameters"].Map([](const JsonNode& d) {
      return SummaryDerived{d["name"].Str(), d["expression"].Str()};
    });
  }
  s.objective = ReadSummaryGoal(n["objective"]);
  s.constraints = n["constraints"].Map([](const JsonNode& c) {
    return SummaryBounds{c["metric"].Str(), Bound(c["lower"], -INFINITY), Bound(c["upper"], INFINITY)};
  });
  s.metrics = n["metrics"].Map([](const JsonNode& m) {
    return SummaryMetric{m["name"].Str(), m["quantity"].Str(), m["unit"].Str()};
  });
  s.runs = n["runs"].Map(ReadRun);
  if (n.Has("record")) {
    const JsonNode r = n["record"];
    s.record = SummaryRecord{r["file"].Str(), r["computed"].Int(), r["served_from_record"].Int(),
                             r["history_rows"].Int(), {}};
    if (const JsonNode csv = r["csv"]; !csv.IsNull()) s.record->csv = csv.Str();
  }
  s.points = n["points"].Map(ReadSummaryPoint);
  if (n.Has("pareto")) {
    const JsonNode p = n["pareto"];
    s.pareto = ParetoSummary{p["method"].Str(), static_cast<int>(p["points"].Int()), p["objectives"].Map(ReadSummaryGoal),
                             p["feasible_evaluations"].Int(), p["front"].Map(ReadMember), {}};
    if (p.Has("hypervolume")) {
      const JsonNode hv = p["hypervolume"];
      s.pareto->hypervolume = ParetoSummary::Hypervolume{hv["value"].Num(), hv["reference"].Values(), hv["runs"].Values(), {}};
      for (const auto& [run, v] : hv["stretches"].Entries()) {
        s.pareto->hypervolume->stretches[run] = v.Map([](const JsonNode& x) { return x.Num(); });
      }
    }
  }
  if (n.Has("reference_dominance")) {
    const JsonNode d = n["reference_dominance"];
    ReferenceDominance rd{d["reference"].Str(), d["metrics"].Map(ReadSummaryGoal), d["dominated"].Bool(),
                          d["dominating_evaluations"].Int(), d["feasible_evaluations"].Int(),
                          d["dominated_by_reported_points"].Map([](const JsonNode& b) { return b.Str(); }), {}};
    if (d.Has("dominating_front_points")) rd.dominating_front_points = d["dominating_front_points"].Map(ReadMember);
    s.reference_dominance = rd;
  }
  if (n.Has("analyses")) {
    s.analyses = n["analyses"].Map([](const JsonNode& a) {
      SummaryAnalysis out{a["kind"].Str(), a["name"].Str(), a["at"].Str(), {}, {}, {}};
      if (a.Has("error")) {
        out.error = a["error"].Str();
      } else {
        out.values = a["values"].Values();
        out.files = a["files"].Map([](const JsonNode& f) { return f.Str(); });
      }
      return out;
    });
  }
  if (n.Has("interrupted")) s.interrupted = n["interrupted"].Bool();
  s.exit_code = static_cast<int>(n["exit_code"].Int());
  return s;
}

RunSummary ReadRunSummary(const std::filesystem::path& file) {
  return RunSummaryFromJson(ReadJsonFile(file), file.string());
}

}  // namespace rehabopt
