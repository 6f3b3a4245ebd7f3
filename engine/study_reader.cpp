#include "engine/study_reader.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "engine/study.hpp"

namespace rehabopt::study_loading {

std::string Join(const std::vector<std::string>& items) {
  std::string s;
  for (const auto& i : items) s += (s.empty() ? "" : ", ") + i;
  return s;
}

namespace {
std::string At(const std::string& file, const toml::source_region& at, const std::string& message) {
  std::ostringstream os;
  os << file;
  if (at.begin.line > 0) os << ':' << at.begin.line << ':' << at.begin.column;  // 0: a value rehabopt set
  os << ": " << message;
  return os.str();
}
}  // namespace

void Reader::Error(const toml::source_region& at, const std::string& message, bool unavailable) {
  if (unavailable) ++unavailable_;
  issues_.push_back(At(file_, at, message));
}

void Reader::Warning(const toml::source_region& at, const std::string& message) {
  std::string w = At(file_, at, message);
  if (std::find(warnings_.begin(), warnings_.end(), w) == warnings_.end()) warnings_.push_back(std::move(w));
}

void Reader::CheckKeys(const toml::table& t, const std::string& what, const std::vector<std::string>& allowed) {
  for (auto&& [key, node] : t) {
    if (std::find(allowed.begin(), allowed.end(), key.str()) == allowed.end()) {
      Error(key.source(), "unknown key '" + std::string(key.str()) + "' in " + what +
                              "; valid keys: " + Join(allowed));
    }
  }
}

const toml::table* Reader::Table(const toml::table& root, const std::string& key, bool required) {
  const toml::node* n = root.get(key);
  if (!n) {
    if (required) Error(root.source(), "missing table [" + key + "]");
    return nullptr;
  }
  if (!n->is_table()) {
    Error(n->source(), "'" + key + "' must be a table [" + key + "]");
    return nullptr;
  }
  return n->as_table();
}

std::vector<const toml::table*> Reader::Tables(const toml::table& root, const std::string& key) {
  std::vector<const toml::table*> out;
  const toml::node* n = root.get(key);
  if (!n) return out;
  if (n->is_table()) {
    out.push_back(n->as_table());
  } else if (n->is_array_of_tables()) {
    for (const toml::node& e : *n->as_array()) out.push_back(e.as_table());
  } else {
    Error(n->source(), "'" + key + "' must be a table [" + key + "] or tables [[" + key + "]]");
  }
  return out;
}

std::optional<std::string> Reader::String(const toml::table& t, const std::string& key, const std::string& what,
                                  bool required) {
  const toml::node* n = t.get(key);
  if (!n) {
    if (required) Error(t.source(), "missing key '" + key + "' in " + what);
    return std::nullopt;
  }
  if (!n->is_string()) {
    Error(n->source(), "key '" + key + "' in " + what + " must be a string");
    return std::nullopt;
  }
  return std::string(*n->value<std::string_view>());
}

std::optional<double> Reader::NumberNode(const toml::node& n, const std::string& key, const std::string& what) {
  if (!n.is_number()) {
    Error(n.source(), "key '" + key + "' in " + what + " must be a number");
    return std::nullopt;
  }
  const double v = *n.value<double>();
  if (!std::isfinite(v)) {
    Error(n.source(), "key '" + key + "' in " + what + " must be a finite number, got " + Num(v));
    return std::nullopt;
  }
  return v;
}

std::optional<double> Reader::Number(const toml::table& t, const std::string& key, const std::string& what,
                             bool required) {
  const toml::node* n = t.get(key);
  if (!n) {
    if (required) Error(t.source(), "missing key '" + key + "' in " + what);
    return std::nullopt;
  }
  return NumberNode(*n, key, what);
}

std::optional<std::int64_t> Reader::Integer(const toml::table& t, const std::string& key, const std::string& what,
                                    std::int64_t min_value, std::int64_t max_value) {
  const toml::node* n = t.get(key);
  if (!n) return std::nullopt;
  if (!n->is_integer()) {
    Error(n->source(), "key '" + key + "' in " + what + " must be an integer");
    return std::nullopt;
  }
  const std::int64_t v = *n->value<std::int64_t>();
  if (v < min_value || v > max_value) {
    Error(n->source(), "key '" + key + "' in " + what + " must be in [" + std::to_string(min_value) + ", " +
                           std::to_string(max_value) + "], got " + std::to_string(v));
    return std::nullopt;
  }
  return v;
}

std::optional<std::vector<double>> Reader::Numbers(const toml::node& n, const std::string& key,
                                           const std::string& what, std::size_t size) {
  std::vector<double> out;
  if (size <= 1 && n.is_number()) {
    auto v = NumberNode(n, key, what);
    if (!v) return std::nullopt;
    return std::vector<double>{*v};
  }
  const toml::array* a = n.as_array();
  if (!a || (size > 0 && a->size() != size) || (size == 0 && a->empty())) {
    Error(n.source(), "key '" + key + "' in " + what + " must be " +
                          (size == 1   ? std::string("a number")
                           : size == 0 ? std::string("a number or an array of numbers")
                                       : "an array of " + std::to_string(size) + " numbers"));
    return std::nullopt;
  }
  for (const toml::node& e : *a) {
    auto v = NumberNode(e, key, what);
    if (!v) return std::nullopt;
    out.push_back(*v);
  }
  return out;
}

// The shape of the text, before the TOML parser sees it: a parser that recurses per dotted
// key part or nesting level must not meet a key of 50,000 parts. Strings and comments are
// skipped; a "key run" is a stretch of bare-key characters, blanks, dots and quoted parts.
void CheckTomlShape(std::string_view text, const std::string& file) {
  int line = 1, column = 1, depth = 0, keys = 0, dots = 0;
  auto refuse = [&](const std::string& what) {
    throw StudyError({file + ":" + std::to_string(line) + ":" + std::to_string(column) + ": " + what +
                      "; refused before parsing (limits: docs/study-format.md)"});
  };
  bool line_start = true;
  for (std::size_t i = 0; i < text.size(); ++i, ++column) {
    const char c = text[i];
    if (c == '\n') {
      ++line, column = 0, dots = 0, line_start = true;
      continue;
    }
    if (c == '#') {
      while (i + 1 < text.size() && text[i + 1] != '\n') ++i;
      continue;
    }
    if (c == '"' || c == '\'') {
      const bool multi = text.substr(i, 3) == std::string(3, c);
      const std::size_t open = i;
      i += multi ? 3 : 1;
      for (; i < text.size(); ++i) {
        if (text[i] == '\n') ++line, column = 0;
        if (c == '"' && text[i] == '\\') {
          ++i;
          continue;
        }
        if (text[i] != c) continue;
        if (!multi) break;
        if (text.substr(i, 3) == std::string(3, c)) {
          i += 2;
          while (i + 1 < text.size() && text[i + 1] == c) ++i;  // up to two quotes end the content
          break;
        }
      }
      column += static_cast<int>(i - open);
      line_start = false;
      continue;
    }
    if (c == '[' || c == '{') {
      if (c == '[' && line_start && depth == 0 && ++keys > StudyLimits::kKeys) {
        refuse("more than " + std::to_string(StudyLimits::kKeys) + " keys and tables");
      }
      if (++depth > StudyLimits::kNesting) {
        refuse("arrays or inline tables nested more than " + std::to_string(StudyLimits::kNesting) + " deep");
      }
      dots = 0;
    } else if (c == ']' || c == '}') {
      depth = std::max(0, depth - 1);
      dots = 0;
    } else if (c == '=') {
      if (++keys > StudyLimits::kKeys) refuse("more than " + std::to_string(StudyLimits::kKeys) + " keys and tables");
      dots = 0;
    } else if (c == '.') {
      if (++dots >= StudyLimits::kKeyParts) {
        refuse("a key or table name of more than " + std::to_string(StudyLimits::kKeyParts) + " dotted parts");
      }
    } else if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '+' || c == ' ' ||
                 c == '\t' || c == '\r')) {
      dots = 0;
    }
    if (c != ' ' && c != '\t') line_start = false;
  }
}

toml::array ToArray(const std::vector<double>& v) {
  toml::array a;
  for (double x : v) a.push_back(x);
  return a;
}

}  // namespace rehabopt::study_loading
