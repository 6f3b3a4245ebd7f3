#pragma once
// The study loader's reading: every problem of a file collected as "file:line:column:
// message" instead of stopping at the first. ReadStudySpec turns the TOML text into a
// StudySpec, checking the keys and types the schema fixes; the builder reads the values
// whose type depends on the study (parameters, settings) with the look-ups here.
// Internal to engine/study*.
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "engine/number_text.hpp"
#include "engine/study_spec.hpp"

namespace rehabopt::study_loading {

inline constexpr double kInf = std::numeric_limits<double>::infinity();

std::string Join(const std::vector<std::string>& items);  // "a, b, c"

class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  std::vector<std::string>& issues() { return issues_; }
  const std::vector<std::string>& warnings() const { return warnings_; }
  int unavailable() const { return unavailable_; }

  void Error(const Where& at, const std::string& message, bool unavailable = false);
  // What the file may say but should not (an old name): reported, and the study still runs.
  void Warning(const Where& at, const std::string& message);

  // A finite number.
  std::optional<double> Number(const SpecValue& v, const std::string& key, const std::string& what);
  // An integer in [min_value, max_value].
  std::optional<std::int64_t> Integer(const SpecValue& v, const std::string& key, const std::string& what,
                                      std::int64_t min_value, std::int64_t max_value);
  // A number (size 1) or an array of exactly `size` numbers (size 0: one or more).
  std::optional<std::vector<double>> Numbers(const SpecValue& v, const std::string& key, const std::string& what,
                                             std::size_t size);

 private:
  std::string file_;
  std::vector<std::string> issues_, warnings_;
  int unavailable_ = 0;  // issues that only name a back-end this build lacks
};

// The study of a TOML text, every key and type the schema fixes checked (unknown keys,
// required keys, wrong types, fixed integer ranges); nullopt when the text is not TOML.
std::optional<StudySpec> ReadStudySpec(Reader& r, std::string_view text, const std::string& file_name);

// The numbers of a value: one number, or an array of numbers; nothing for anything else.
std::optional<std::vector<double>> NumbersOf(const SpecValue& v);

// The shape of the text, before the TOML parser sees it: a parser that recurses per dotted
// key part or nesting level must not meet a key of 50,000 parts (StudyLimits). Throws StudyError.
void CheckTomlShape(std::string_view text, const std::string& file);

}  // namespace rehabopt::study_loading
