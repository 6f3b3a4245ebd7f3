#pragma once
// The study loader's reading of TOML: typed look-ups that collect every problem of a file
// as "file:line:column: message" instead of stopping at the first. Internal to engine/study*.
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <toml++/toml.h>

#include "engine/number_text.hpp"

namespace rehabopt::study_loading {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Join(const std::vector<std::string>& items);  // "a, b, c"
toml::array ToArray(const std::vector<double>& v);

// Reads one study file and collects every problem it finds.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  std::vector<std::string>& issues() { return issues_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  int unavailable() const { return unavailable_; }

  void Error(const toml::source_region& at, const std::string& message, bool unavailable = false);
  // What the file may say but should not (an old name): reported, and the study still runs.
  void Warning(const toml::source_region& at, const std::string& message);

  // Every key of `t` must be in `allowed`; `what` names the table in messages.
  void CheckKeys(const toml::table& t, const std::string& what, const std::vector<std::string>& allowed);

  const toml::table* Table(const toml::table& root, const std::string& key, bool required);

  // A table or an array of tables ([[key]]), as a list.
  std::vector<const toml::table*> Tables(const toml::table& root, const std::string& key);

  std::optional<std::string> String(const toml::table& t, const std::string& key, const std::string& what,
                                    bool required);

  std::optional<double> NumberNode(const toml::node& n, const std::string& key, const std::string& what);

  std::optional<double> Number(const toml::table& t, const std::string& key, const std::string& what,
                               bool required);

  // An integer in [min_value, max_value]: settings are range-checked here, at their line,
  // before anything narrows them.
  std::optional<std::int64_t> Integer(const toml::table& t, const std::string& key, const std::string& what,
                                      std::int64_t min_value, std::int64_t max_value);

  // A number (size 1) or an array of exactly `size` numbers (size 0: one or more).
  std::optional<std::vector<double>> Numbers(const toml::node& n, const std::string& key,
                                             const std::string& what, std::size_t size);

 private:
  std::string file_;
  std::vector<std::string> issues_, warnings_;
  int unavailable_ = 0;  // issues that only name a back-end this build lacks
};

// The shape of the text, before the TOML parser sees it: a parser that recurses per dotted
// key part or nesting level must not meet a key of 50,000 parts (StudyLimits). Throws StudyError.
void CheckTomlShape(std::string_view text, const std::string& file);

}  // namespace rehabopt::study_loading
