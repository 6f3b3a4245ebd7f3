#pragma once
// The [[analysis]] tables of a run: each analysis at each design it is asked at, its values
// for the summary and its tables as CSV files in the results folder. Internal to engine/run.
#include <filesystem>
#include <string>
#include <vector>

#include "engine/run_summary.hpp"
#include "engine/study.hpp"

namespace rehabopt {

struct AnalysedDesign {
  std::string label;      // "fixed parameters", the reference's label, "<run> best"
  std::vector<double> x;  // SI, one per design variable (empty for an analysis study)
};

// Every analysis at every design of `at`; a failure is an entry with its error and sets
// `any_failure`.
std::vector<SummaryAnalysis> RunAnalyses(const Study& study, const std::filesystem::path& dir,
                                         const std::vector<AnalysedDesign>& at, bool& any_failure);

}  // namespace rehabopt
