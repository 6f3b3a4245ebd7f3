#pragma once
// Reading a JSON document that rehabopt wrote (summary.json, batch.json) into its typed
// value: each look-up names the file and the key path ("runs/0/best/objective") when the
// key is missing or of the wrong type, as a RecordError.
#include <cmath>
#include <cstdint>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "engine/files.hpp"

namespace rehabopt {

// A JSON value being read, with its key path for errors ("runs/0/best/objective").
class JsonNode {
 public:
  // `j` must outlive the node; `where`: the file, for errors.
  JsonNode(const nlohmann::json& j, std::string path, std::string where)
      : j_(j), path_(std::move(path)), where_(std::move(where)) {}

  bool Has(const char* key) const { return j_.is_object() && j_.contains(key); }
  bool IsNull() const { return j_.is_null(); }
  bool IsArray() const { return j_.is_array(); }
  bool IsInteger() const { return j_.is_number_integer(); }
  JsonNode operator[](const char* key) const {
    if (!j_.is_object()) Fail("is not an object");
    if (!j_.contains(key)) JsonNode(j_, Child(key), where_).Fail("is missing");
    return JsonNode(j_[key], Child(key), where_);
  }
  double Num() const {
    if (j_.is_null()) return NAN;
    if (!j_.is_number()) Fail("is not a number");
    return j_.get<double>();
  }
  std::int64_t Int() const {
    if (!j_.is_number_integer()) Fail("is not a whole number");
    return j_.get<std::int64_t>();
  }
  std::string Str() const {
    if (!j_.is_string()) Fail("is not a string");
    return j_.get<std::string>();
  }
  bool Bool() const {
    if (!j_.is_boolean()) Fail("is not true or false");
    return j_.get<bool>();
  }
  bool Maximize() const {
    const std::string s = Str();
    if (s != "maximize" && s != "minimize") Fail("is '" + s + "', not maximize or minimize");
    return s == "maximize";
  }
  std::vector<JsonNode> Items() const {
    if (!j_.is_array()) Fail("is not an array");
    std::vector<JsonNode> out;
    for (std::size_t i = 0; i < j_.size(); ++i) out.emplace_back(j_[i], path_ + "/" + std::to_string(i), where_);
    return out;
  }
  std::vector<std::pair<std::string, JsonNode>> Entries() const {
    if (!j_.is_object()) Fail("is not an object");
    std::vector<std::pair<std::string, JsonNode>> out;
    for (const auto& [k, v] : j_.items()) out.emplace_back(k, JsonNode(v, Child(k), where_));
    return out;
  }
  std::map<std::string, double> Values() const {  // an object of numbers
    std::map<std::string, double> out;
    for (const auto& [k, v] : Entries()) out[k] = v.Num();
    return out;
  }
  template <class F>
  auto Map(F&& from_node) const {
    std::vector<decltype(from_node(*this))> out;
    for (const JsonNode& n : Items()) out.push_back(from_node(n));
    return out;
  }
  [[noreturn]] void Fail(const std::string& what) const {
    throw RecordError(where_ + ": '" + (path_.empty() ? "/" : path_) + "' " + what +
                      " (not written by this version of rehabopt, or damaged)");
  }

 private:
  std::string Child(const std::string& key) const { return path_.empty() ? key : path_ + "/" + key; }
  const nlohmann::json& j_;
  std::string path_;
  std::string where_;
};

}  // namespace rehabopt
