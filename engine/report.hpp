#pragma once
// `rehabopt report`: one self-contained HTML page (inline CSS and SVG, one small inline
// script that only checks the page; works offline) and a Markdown summary for one or
// more results folders:
//  - per study: the run header, design variables against their bounds, objective,
//    constraints and metrics at every reported point; plots of the objective history, the
//    design space (feasible region, the paper's choice and the optimum marked), Pareto
//    fronts, and the analyses' tables (workspace clouds as projections, workspace slices
//    with their boundaries, trajectories), axes labelled with units;
//  - across studies: the optimal geometries side by side with the published ones.
#include <filesystem>
#include <string>
#include <vector>

namespace rehabopt {

struct Report {
  std::string html;
  std::string markdown;
};

// A batch folder (with batch.json) stands for its finished studies. Throws RecordError when
// a folder has no summary.json (a run that did not finish).
Report MakeReport(const std::vector<std::filesystem::path>& results_dirs);

// Writes `html_file` and, with `markdown`, the Markdown next to it (same name, .md).
void WriteReport(const std::vector<std::filesystem::path>& results_dirs, const std::filesystem::path& html_file,
                 bool markdown = true);

}  // namespace rehabopt
