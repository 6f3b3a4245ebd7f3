// The resolved study's text: TOML written in the order of the file it came from (toml++'s
// own formatter sorts every table by key), numbers in their shortest round-trip form.
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

#include "engine/study.hpp"

namespace rehabopt {
namespace {

using Entry = std::pair<const toml::key*, const toml::node*>;

// Keys as the file wrote them first, by position; keys rehabopt added (no position) after,
// by name.
std::vector<Entry> Ordered(const toml::table& t) {
  std::vector<Entry> entries;
  for (auto&& [key, node] : t) entries.emplace_back(&key, &node);
  std::stable_sort(entries.begin(), entries.end(), [](const Entry& x, const Entry& y) {
    const auto& a = x.first->source().begin;
    const auto& b = y.first->source().begin;
    if ((a.line == 0) != (b.line == 0)) return b.line == 0;
    return std::pair(a.line, a.column) < std::pair(b.line, b.column);
  });
  return entries;
}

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

bool IsSection(const toml::node& n) {
  return (n.is_table() && !n.as_table()->is_inline()) || n.is_array_of_tables();
}

std::string Value(const toml::node& n) {
  if (const auto* s = n.as_string()) return Quoted(s->get());
  if (const auto* i = n.as_integer()) return std::to_string(i->get());
  if (const auto* f = n.as_floating_point()) return Float(f->get());
  if (const auto* b = n.as_boolean()) return b->get() ? "true" : "false";
  if (const auto* a = n.as_array()) {
    std::string out = "[";
    for (std::size_t i = 0; i < a->size(); ++i) {
      if (i) out += ", ";
      out += Value((*a)[i]);
    }
    return out + "]";
  }
  if (const auto* t = n.as_table()) {
    std::string out = "{";
    bool first = true;
    for (const auto& [key, node] : Ordered(*t)) {
      out += first ? " " : ", ";
      out += Key(key->str());
      out += " = ";
      out += Value(*node);
      first = false;
    }
    return out + (first ? "}" : " }");
  }
  std::ostringstream os;  // dates and times, which studies do not use: toml++'s form
  n.visit([&](const auto& v) { os << v; });
  return os.str();
}

void Write(const toml::table& t, const std::string& path, std::string& out) {
  for (const auto& [key, node] : Ordered(t)) {
    if (!IsSection(*node)) out += Key(key->str()) + " = " + Value(*node) + "\n";
  }
  for (const auto& [key, node] : Ordered(t)) {
    if (!IsSection(*node)) continue;
    const std::string sub = path.empty() ? Key(key->str()) : path + "." + Key(key->str());
    if (const toml::table* table = node->as_table()) {
      out += "\n[" + sub + "]\n";
      Write(*table, sub, out);
    } else {
      for (const toml::node& element : *node->as_array()) {
        out += "\n[[" + sub + "]]\n";
        Write(*element.as_table(), sub, out);
      }
    }
  }
}

}  // namespace

std::string ResolvedText(const toml::table& resolved) {
  std::string out;
  Write(resolved, "", out);
  if (!out.empty() && out.front() == '\n') out.erase(0, 1);
  return out;
}

}  // namespace rehabopt
