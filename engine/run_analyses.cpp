#include "engine/run_analyses.hpp"

#include <cctype>
#include <cmath>
#include <map>

#include "engine/files.hpp"
#include "engine/number_text.hpp"

namespace rehabopt {
namespace {

// A label as a file-name part: letters, digits and '_' only.
std::string Slug(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return out;
}

// An analysis table as CSV; a NaN (no value at that point) is an empty cell.
std::string TableCsv(const AnalysisTable& t) {
  std::ostringstream os;
  for (std::size_t i = 0; i < t.columns.size(); ++i) os << (i ? "," : "") << t.columns[i];
  os << '\n';
  for (const auto& row : t.rows) {
    for (std::size_t i = 0; i < row.size(); ++i) os << (i ? "," : "") << (std::isfinite(row[i]) ? Num(row[i]) : "");
    os << '\n';
  }
  return os.str();
}

}  // namespace

std::vector<SummaryAnalysis> RunAnalyses(const Study& study, const std::filesystem::path& dir,
                                         const std::vector<AnalysedDesign>& analysed, bool& any_failure) {
  std::vector<SummaryAnalysis> analyses;
  std::map<std::string, int> uses;  // of each kind so far: the second is "<kind>#2", its files "<kind>_2_..."
  for (const AnalysisUse& use : study.analyses) {
    if (InterruptRequested()) break;  // the analyses left are for a rerun
    const int use_number = ++uses[use.spec->name];
    const std::string name = use_number == 1 ? use.spec->name : use.spec->name + "#" + std::to_string(use_number);
    for (const auto& [at, x] : analysed) {
      SummaryAnalysis& a = analyses.emplace_back(SummaryAnalysis{use.spec->name, name, at, {}, {}, {}});
      std::vector<double> params;
      if (const std::string why = ParametersAt(study, x, params); !why.empty()) {
        a.error = why;
        any_failure = true;
        continue;
      }
      try {
        const AnalysisOutput result = use.analysis->Run(params);
        for (const auto& [value_name, v] : result.values) a.values[value_name] = v;
        for (const AnalysisTable& table : result.tables) {
          const std::string file = "analysis_" + Slug(name) + "_" + Slug(at) + "_" + table.name + ".csv";
          WriteAtomically(dir / file, TableCsv(table));
          a.files.push_back(file);
        }
      } catch (const EvaluationInterrupted&) {  // cut short: left for a rerun, like those not started
        analyses.pop_back();
        return analyses;
      } catch (const std::exception& e) {
        a.values.clear();
        a.files.clear();
        a.error = e.what();
        any_failure = true;
      }
    }
  }
  return analyses;
}

}  // namespace rehabopt
