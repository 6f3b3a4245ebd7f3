// StudySpec's values, and its text: TOML written in the order of the file it came from,
// numbers in their shortest round-trip form.
#include "engine/study_spec.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <functional>
#include <utility>

namespace rehabopt {

SpecValue SpecValue::Float(double v) {
  SpecValue s;
  s.type = Type::kFloat;
  s.number = v;
  return s;
}

SpecValue SpecValue::Integer(std::int64_t v) {
  SpecValue s;
  s.type = Type::kInteger;
  s.integer = v;
  s.number = static_cast<double>(v);
  return s;
}

SpecValue SpecValue::String(std::string text) {
  SpecValue s;
  s.type = Type::kString;
  s.text = std::move(text);
  return s;
}

SpecValue SpecValue::Numbers(const std::vector<double>& v, bool array) {
  if (!array && v.size() == 1) return Float(v[0]);
  SpecValue s;
  s.type = Type::kArray;
  for (double x : v) s.items.push_back(Float(x));
  return s;
}

// Positions are not compared: two specifications are equal when what they say is.
bool operator==(const SpecValue& a, const SpecValue& b) {
  if (a.type != b.type) return false;
  switch (a.type) {
    case SpecValue::Type::kInteger: return a.integer == b.integer;
    case SpecValue::Type::kFloat: return a.number == b.number || (std::isnan(a.number) && std::isnan(b.number));
    case SpecValue::Type::kString: return a.text == b.text;
    case SpecValue::Type::kBoolean: return a.boolean == b.boolean;
    case SpecValue::Type::kArray: return a.items == b.items;
    case SpecValue::Type::kTable: return a.entries == b.entries;
    case SpecValue::Type::kOther: return true;
  }
  return false;
}

const SpecEntry* FindEntry(const std::vector<SpecEntry>& entries, const std::string& key) {
  const auto it = std::find_if(entries.begin(), entries.end(), [&](const SpecEntry& e) { return e.key == key; });
  return it == entries.end() ? nullptr : &*it;
}

SpecEntry* FindEntry(std::vector<SpecEntry>& entries, const std::string& key) {
  return const_cast<SpecEntry*>(FindEntry(std::as_const(entries), key));
}

void SetEntry(std::vector<SpecEntry>& entries, const std::string& key, SpecValue value) {
  if (SpecEntry* e = FindEntry(entries, key)) {
    value.at = e->value.at;
    e->value = std::move(value);
  } else {
    // After the file's entries, among those added in name order: as the text writes them.
    const auto at = std::find_if(entries.begin(), entries.end(),
                                 [&](const SpecEntry& e) { return !e.key_at.in_file() && e.key > key; });
    entries.insert(at, {key, Where{}, std::move(value)});
  }
}

namespace {

std::string Quoted(std::string_view s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      case '\b': out += "\\b"; break;
      case '\f': out += "\\f"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", static_cast<unsigned>(static_cast<unsigned char>(c)));
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string Key(std::string_view k) {
  const bool bare = !k.empty() && std::all_of(k.begin(), k.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-';
  });
  return bare ? std::string(k) : Quoted(k);
}

// The shortest text that reads back as the same double, and stays a float.
std::string Float(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".e") == std::string::npos) s += ".0";
  return s;
}

std::string Text(const SpecValue& v);

std::string InlineTable(const std::vector<SpecEntry>& entries) {
  std::string out = "{";
  for (std::size_t i = 0; i < entries.size(); ++i) {
    out += i ? ", " : " ";
    out += Key(entries[i].key);
    out += " = ";
    out += Text(entries[i].value);
  }
  return out + (entries.empty() ? "}" : " }");
}

std::string Text(const SpecValue& v) {
  switch (v.type) {
    case SpecValue::Type::kInteger: return std::to_string(v.integer);
    case SpecValue::Type::kFloat: return Float(v.number);
    case SpecValue::Type::kString: return Quoted(v.text);
    case SpecValue::Type::kBoolean: return v.boolean ? "true" : "false";
    case SpecValue::Type::kArray: {
      std::string out = "[";
      for (std::size_t i = 0; i < v.items.size(); ++i) {
        if (i) out += ", ";
        out += Text(v.items[i]);
      }
      return out + "]";
    }
    case SpecValue::Type::kTable: return InlineTable(v.entries);
    case SpecValue::Type::kOther: break;  // a date or time, which no valid study holds
  }
  return "\"\"";
}

std::string Text(const std::string& s) { return Quoted(s); }
std::string Text(double v) { return Float(v); }
std::string Text(std::int64_t v) { return std::to_string(v); }
std::string Text(bool v) { return v ? "true" : "false"; }

// The lines of one table: the file's by position, those rehabopt added after, by name.
class Lines {
 public:
  template <typename T>
  Lines& Add(const char* key, const std::optional<Written<T>>& field) {
    if (field) lines_.push_back({field->at, Key(key) + " = " + Text(field->value), key});
    return *this;
  }
  Lines& Add(const std::vector<SpecEntry>& entries) {
    for (const SpecEntry& e : entries) lines_.push_back({e.key_at, Key(e.key) + " = " + Text(e.value), e.key});
    return *this;
  }
  // `prefix`: a dotted key's first parts ("solver.").
  Lines& Add(Where at, const std::string& key, const std::string& text, const std::string& prefix = "") {
    lines_.push_back({at, prefix + Key(key) + " = " + text, prefix + key});
    return *this;
  }
  std::string Body() {
    std::stable_sort(lines_.begin(), lines_.end(), Before);
    std::string out;
    for (const Line& l : lines_) out += l.text + "\n";
    return out;
  }

  struct Line {
    Where at;
    std::string text, key;
  };
  static bool Before(const Line& x, const Line& y) {
    if (x.at.in_file() != y.at.in_file()) return x.at.in_file();
    if (!x.at.in_file()) return x.key < y.key;
    return std::pair(x.at.line, x.at.column) < std::pair(y.at.line, y.at.column);
  }

 private:
  std::vector<Line> lines_;
};

Lines EvaluatorLines(const EvaluatorSection& e) {
  Lines l;
  l.Add("evaluator", e.evaluator).Add("output", e.output).Add(e.settings);
  return l;
}

}  // namespace

std::string SpecText(const StudySpec& s) {
  // Each table as header and lines, then the tables in the file's order (added ones by name).
  std::vector<Lines::Line> blocks;
  auto block = [&](Where at, const std::string& name, Lines lines) {
    blocks.push_back({at, "[" + name + "]\n" + lines.Body(), name});
  };
  // A list of tables stands where its first table does.
  auto list = [&](const auto& tables, const std::string& name, const std::function<Lines(std::size_t)>& lines) {
    std::string text;
    for (std::size_t k = 0; k < tables.items.size(); ++k) {
      if (k) text += "\n";
      text += tables.array ? "[[" + name + "]]\n" : "[" + name + "]\n";
      text += lines(k).Body();
    }
    if (!tables.empty()) blocks.push_back({tables.items.front().at, text, name});
  };
  if (s.study) {
    block(s.study->at, "study", Lines().Add("name", s.study->name).Add("description", s.study->description)
                                          .Add("seed", s.study->seed));
  }
  if (s.problem) block(s.problem->at, "problem", Lines().Add("kind", s.problem->kind).Add(s.problem->values));
  if (s.sweep) {
    // [sweep.solver]'s keys as dotted keys, which read back into it.
    Lines l;
    for (const SpecEntry& e : s.sweep->keys) {
      const bool solver = e.key.rfind("solver.", 0) == 0;
      l.Add(e.key_at, solver ? e.key.substr(7) : e.key, Text(e.value), solver ? "solver." : "");
    }
    block(s.sweep->at, "sweep", l);
  }
  if (s.requirements) block(s.requirements->at, "requirements", Lines().Add(s.requirements->values));
  list(s.design, "design", [&](std::size_t k) {
    const DesignSection& d = s.design.items[k];
    Lines l;
    l.Add("name", d.name).Add("lower", d.lower).Add("upper", d.upper).Add("initial", d.initial)
        .Add("grid_step", d.grid_step);
    return l;
  });
  list(s.objective, "objective", [&](std::size_t k) {
    Lines l = EvaluatorLines(s.objective.items[k]);
    l.Add("sense", s.objective.items[k].sense);
    return l;
  });
  list(s.residual, "residual", [&](std::size_t k) {
    Lines l = EvaluatorLines(s.residual.items[k]);
    l.Add("target", s.residual.items[k].target).Add("scale", s.residual.items[k].scale);
    return l;
  });
  list(s.constraint, "constraint", [&](std::size_t k) {
    Lines l = EvaluatorLines(s.constraint.items[k]);
    l.Add("lower", s.constraint.items[k].lower).Add("upper", s.constraint.items[k].upper);
    return l;
  });
  list(s.solver, "solver", [&](std::size_t k) {
    const SolverSection& v = s.solver.items[k];
    Lines l;
    l.Add("backend", v.backend).Add("xtol_rel", v.xtol_rel).Add("ftol_rel", v.ftol_rel).Add("ftol_abs", v.ftol_abs)
        .Add("max_evaluations", v.max_evaluations).Add("max_time_s", v.max_time_s)
        .Add("constraint_tolerance", v.constraint_tolerance).Add("finite_difference", v.finite_difference)
        .Add("grid_points", v.grid_points).Add("on_evaluation_failure", v.on_evaluation_failure)
        .Add("failure_penalty", v.failure_penalty).Add("evaluation_retries", v.evaluation_retries)
        .Add("designs", v.designs).Add("samples", v.samples).Add("scramble", v.scramble)
        .Add("points_file", v.points_file).Add("local", v.local).Add("starts", v.starts)
        .Add("merge_tolerance", v.merge_tolerance);
    if (v.options_table) l.Add(v.options_table->at, "options", InlineTable(v.options));
    return l;
  });
  list(s.analysis, "analysis", [&](std::size_t k) {
    Lines l;
    l.Add("kind", s.analysis.items[k].kind).Add(s.analysis.items[k].settings);
    return l;
  });
  if (s.pareto) {
    block(s.pareto->at, "pareto",
          Lines().Add("method", s.pareto->method).Add("points", s.pareto->points)
              .Add("polish_points", s.pareto->polish_points).Add("polish_backend", s.pareto->polish_backend)
              .Add("polish_evaluations", s.pareto->polish_evaluations));
  }
  if (s.reference) block(s.reference->at, "reference", Lines().Add("label", s.reference->label).Add(s.reference->values));
  if (s.comparison) {
    Lines l;
    for (const ComparisonSection::List& list : s.comparison->lists) {
      std::string text = "[";
      for (std::size_t i = 0; i < list.metrics.size(); ++i) {
        if (i) text += ", ";
        text += Quoted(list.metrics[i].value);
      }
      l.Add(list.key_at, list.key, text + "]");
    }
    block(s.comparison->at, "comparison", l);
  }
  if (s.verification) {
    block(s.verification->at, "verification",
          Lines().Add("samples_factor", s.verification->samples_factor).Add("seed_offset", s.verification->seed_offset));
  }
  if (s.run) {
    const RunSection& r = *s.run;
    Lines l;
    l.Add("rehabopt_version", r.rehabopt_version).Add("started_utc", r.started_utc).Add("threads", r.threads)
        .Add("host", r.host).Add("hardware_threads", r.hardware_threads).Add(r.other);
    std::string text = "[run]\n" + l.Body();
    if (!r.sweep.empty()) text += "\n[run.sweep]\n" + Lines().Add(r.sweep).Body();
    blocks.push_back({r.at, text, "run"});
  }
  std::stable_sort(blocks.begin(), blocks.end(), Lines::Before);
  std::string out;
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    if (i) out += "\n";
    out += blocks[i].text;
  }
  return out;
}

}  // namespace rehabopt
