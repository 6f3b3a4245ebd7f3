// The numbers the docs quote are what the shipped runs print: tests/doc_claims.tsv ties each
// to its text in the doc and to a field of a shipped study's summary.json, and every study
// named there is run here once.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_fixture.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;

struct Claim {
  int line;
  std::string doc, text, study, pointer, value;
  double tolerance;
};

std::vector<Claim> ReadClaims() {
  std::ifstream in(fs::path(REHABOPT_SOURCE_DIR) / "tests" / "doc_claims.tsv");
  std::vector<Claim> claims;
  std::string row;
  for (int line = 1; std::getline(in, row); ++line) {
    if (row.empty() || row[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(row);
    for (std::string cell; std::getline(ss, cell, '\t');) cells.push_back(cell);
    EXPECT_EQ(cells.size(), 6u) << "doc_claims.tsv:" << line;
    if (cells.size() != 6) continue;
    claims.push_back({line, cells[0], cells[1], cells[2], cells[3], cells[4], std::stod(cells[5])});
  }
  return claims;
}

class DocClaims : public rehabopt_test::CliTest {};

TEST_F(DocClaims, EveryQuotedNumberIsWhatTheShippedRunPrints) {
  const std::vector<Claim> claims = ReadClaims();
  ASSERT_GE(claims.size(), 30u);
  std::map<std::string, json> summaries;
  for (const Claim& c : claims) {
    SCOPED_TRACE("doc_claims.tsv:" + std::to_string(c.line) + " (" + c.doc + ": " + c.value + ")");
    const std::string doc = rehabopt_test::Slurp(fs::path(REHABOPT_SOURCE_DIR) / c.doc);
    EXPECT_NE(doc.find(c.text), std::string::npos) << "the doc no longer says: " << c.text;
    EXPECT_NE(c.text.find(c.value), std::string::npos) << "the quoted text does not hold " << c.value;
    if (!summaries.count(c.study)) {
      // "study#K": point K of the study's [sweep].
      const std::size_t hash = c.study.find('#');
      const std::string file = c.study.substr(0, hash);
      const std::string k = hash == std::string::npos ? "" : c.study.substr(hash + 1);
      const std::string point = k.empty() ? "" : " --sweep-point " + k;
      const fs::path dir = dir_ / (k.empty() ? file : file + '.' + k);
      ASSERT_EQ(Exit("run " + Study(file + ".toml") + point + " --progress off --results-dir " + dir.string()), 0)
          << LastErr();
      summaries[c.study] = json::parse(rehabopt_test::Slurp(dir / "summary.json"));
    }
    const json& s = summaries[c.study];
    const json::json_pointer pointer(c.pointer);
    ASSERT_TRUE(s.contains(pointer)) << c.study << " has no " << c.pointer;
    EXPECT_NEAR(s[pointer].get<double>(), std::stod(c.value), c.tolerance) << c.study << c.pointer;
  }
}

}  // namespace
