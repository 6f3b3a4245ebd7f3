#pragma once
// The plots of `rehabopt report`: each run's objective history, the design space, Pareto
// fronts and the analyses' tables and plots.
#include "engine/report_parts.hpp"

namespace rehabopt::report {

// One panel per run on its own axes, with the best feasible value so far.
void HistoryPlots(Html& h, const StudyResults& s);
// One plot per pair of design variables (up to four), or the objective along the one.
void DesignMaps(Html& h, const StudyResults& s);
// The first two objectives of a multi-objective study.
void ParetoPlot(Html& h, const StudyResults& s);
// "Robot layout": every drawing table of the analyses (evaluators/analysis.hpp), one top
// view per design and pose, on equal axes, what interferes in red.
void RobotLayouts(Html& h, const StudyResults& s);
// Every analysis at every design: its values and its tables as plots.
void Analyses(Html& h, const StudyResults& s);

}  // namespace rehabopt::report
