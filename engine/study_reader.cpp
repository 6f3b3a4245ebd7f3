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
std::string At(const std::string& file, const Where& at, const std::string& message) {
  std::ostringstream os;
  os << file;
  if (at.in_file()) os << ':' << at.line << ':' << at.column;
  os << ": " << message;
  return os.str();
}
}  // namespace

void Reader::Error(const Where& at, const std::string& message, bool unavailable) {
  if (unavailable) ++unavailable_;
  // Once: a [requirements] key read by several tables fails the same way in each.
  std::string issue = At(file_, at, message);
  if (std::find(issues_.begin(), issues_.end(), issue) == issues_.end()) issues_.push_back(std::move(issue));
}

void Reader::Warning(const Where& at, const std::string& message) {
  std::string w = At(file_, at, message);
  if (std::find(warnings_.begin(), warnings_.end(), w) == warnings_.end()) warnings_.push_back(std::move(w));
}

std::optional<double> Reader::Number(const SpecValue& v, const std::string& key, const std::string& what) {
  if (!v.is_number()) {
    Error(v.at, "key '" + key + "' in " + what + " must be a number");
    return std::nullopt;
  }
  if (!std::isfinite(v.number)) {
    Error(v.at, "key '" + key + "' in " + what + " must be a finite number, got " + Num(v.number));
    return std::nullopt;
  }
  return v.number;
}

std::optional<std::int64_t> Reader::Integer(const SpecValue& v, const std::string& key, const std::string& what,
                                            std::int64_t min_value, std::int64_t max_value) {
  if (v.type != SpecValue::Type::kInteger) {
    Error(v.at, "key '" + key + "' in " + what + " must be an integer");
    return std::nullopt;
  }
  if (v.integer < min_value || v.integer > max_value) {
    Error(v.at, "key '" + key + "' in " + what + " must be in [" + std::to_string(min_value) + ", " +
                    std::to_string(max_value) + "], got " + std::to_string(v.integer));
    return std::nullopt;
  }
  return v.integer;
}

std::optional<std::vector<double>> Reader::Numbers(const SpecValue& v, const std::string& key, const std::string& what,
                                                   std::size_t size) {
  if (size <= 1 && v.is_number()) {
    auto x = Number(v, key, what);
    if (!x) return std::nullopt;
    return std::vector<double>{*x};
  }
  if (v.type != SpecValue::Type::kArray || (size > 0 && v.items.size() != size) || (size == 0 && v.items.empty())) {
    Error(v.at, "key '" + key + "' in " + what + " must be " +
                    (size == 1   ? std::string("a number")
                     : size == 0 ? std::string("a number or an array of numbers")
                                 : "an array of " + std::to_string(size) + " numbers"));
    return std::nullopt;
  }
  std::vector<double> out;
  for (const SpecValue& e : v.items) {
    auto x = Number(e, key, what);
    if (!x) return std::nullopt;
    out.push_back(*x);
  }
  return out;
}

std::optional<std::vector<double>> NumbersOf(const SpecValue& v) {
  if (v.is_number()) return std::vector<double>{v.number};
  if (v.type != SpecValue::Type::kArray || v.items.empty()) return std::nullopt;
  std::vector<double> out;
  for (const SpecValue& e : v.items) {
    if (!e.is_number()) return std::nullopt;
    out.push_back(e.number);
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

}  // namespace rehabopt::study_loading
