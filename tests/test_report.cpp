// `rehabopt report` (issue 16): what the pages show, checked in their HTML and against the
// record: a history panel per run, each run's best in its run's colour, design maps
// coloured by the objective over its recorded range, a warning for a design variable that
// does not move the objective, sweeps against the swept value (which a resume keeps),
// comparisons split into shared and other quantities, Monte-Carlo values with their
// standard errors, and cable workspaces with their frame and required region.
#include <gtest/gtest.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>

#include "cli_fixture.hpp"

namespace {
namespace fs = std::filesystem;
using nlohmann::json;
using rehabopt_test::Slurp;

class Report : public rehabopt_test::CliTest {
 protected:
  // Runs a study into exactly `name` under the test folder; returns that folder.
  fs::path RunInto(const std::string& study, const std::string& name, const std::string& extra = "") {
    const fs::path dir = dir_ / name;
    EXPECT_EQ(Exit("run " + study + " --progress off --threads 2 --results-dir " + dir.string() + " " + extra), 0)
        << LastErr();
    return dir;
  }
  // The colour of the legend entry named `text` in an SVG plot (`<g fill="#..." ...>marker</g><text ...>text</text>`).
  static std::string LegendColour(const std::string& svg, const std::string& text) {
    const std::regex entry("<g fill=\"(#[0-9a-f]{6})\"[^>]*>(?:(?!</g>).)*</g><text[^>]*>" + text + "</text>");
    std::smatch m;
    return std::regex_search(svg, m, entry) ? m[1].str() : "";
  }
  // The SVG of the figure whose title is `title`.
  static std::string Figure(const std::string& html, const std::string& title) {
    const auto at = html.find(">" + title + "</text>");
    if (at == std::string::npos) return "";
    const auto start = html.rfind("<figure>", at), end = html.find("</figure>", at);
    return html.substr(start, end - start);
  }
};

constexpr const char* kCableThreeVariables = R"([study]
name = "no_effect"
[problem]
kind = "cable_robot.planar_rectangle"
t_min_N = 10.0
t_max_N = 500.0
f_mm = 250.0
[[design]]
name = "a_mm"
lower = 400.0
upper = 1500.0
[[design]]
name = "b_mm"
lower = 400.0
upper = 1500.0
[[design]]
name = "e_mm"
lower = 50.0
upper = 150.0
[objective]
evaluator = "cable_geometry"
output = "footprint_m2"
sense = "minimize"
[[solver]]
backend = "sobol"
designs = 64
)";

TEST_F(Report, EachRunHasItsHistoryPanelAndItsBestInItsColour) {
  const fs::path dir = RunInto(Study("exo_gh_target.toml"), "target");
  const json summary = json::parse(Slurp(dir / "summary.json"));
  const std::string html = Slurp(dir / "report.html");
  const std::string map = Figure(html, "Design space: beta (deg) against alpha (deg)");
  ASSERT_FALSE(map.empty());
  ASSERT_GE(summary["runs"].size(), 3u);
  for (std::size_t k = 0; k < summary["runs"].size(); ++k) {
    const std::string backend = summary["runs"][k]["backend"];
    const std::string panel = Figure(html, "Run " + std::to_string(k + 1) + ": " + backend);
    ASSERT_FALSE(panel.empty()) << backend;
    const std::string colour = LegendColour(panel, "best feasible so far");
    EXPECT_FALSE(colour.empty()) << backend;
    EXPECT_EQ(LegendColour(map, backend + " best"), colour) << backend;  // the same colour on the map
  }
  // Three runs, three colours.
  EXPECT_NE(LegendColour(map, summary["runs"][0]["backend"].get<std::string>() + " best"),
            LegendColour(map, summary["runs"][1]["backend"].get<std::string>() + " best"));
}

TEST_F(Report, TheDesignMapIsColouredOverTheRecordedObjectiveRange) {
  const fs::path dir = RunInto(Study("exo_gh_paper.toml"), "paper");
  ASSERT_EQ(Exit("export " + dir.string() + " --format json"), 0) << LastErr();
  const json rows = json::parse(LastOut());
  const json summary = json::parse(Slurp(dir / "summary.json"));
  const std::string objective = "objective:" + summary["objective"]["metric"].get<std::string>();
  double lo = INFINITY, hi = -INFINITY;
  for (const json& r : rows) {
    if (r["feasible"] != 1 || r["status"] != "ok" || r["finite_difference_probe"] != 0) continue;
    lo = std::min(lo, r[objective].get<double>()), hi = std::max(hi, r[objective].get<double>());
  }
  ASSERT_LT(lo, hi);
  const std::string map = Figure(Slurp(dir / "report.html"), "Design space: beta (deg) against alpha (deg)");
  char low[32], high[32];
  std::snprintf(low, sizeof low, ">%.6g</text>", lo);
  std::snprintf(high, sizeof high, ">%.6g</text>", hi);
  EXPECT_NE(map.find(low), std::string::npos) << low;
  EXPECT_NE(map.find(high), std::string::npos) << high;
  EXPECT_NE(map.find("feasible, coloured by the objective"), std::string::npos);
}

TEST_F(Report, ADesignVariableWithoutEffectIsNamed) {
  const fs::path dir = RunInto(Write("no_effect.toml", kCableThreeVariables), "no_effect");
  const std::string html = Slurp(dir / "report.html");
  EXPECT_NE(html.find("Warning: e_mm has no measurable effect on the objective over the 64 evaluations of run 1 (sobol)"),
            std::string::npos);
  EXPECT_NE(html.find("Optimising over it finds nothing"), std::string::npos);  // an unconstrained study
  const std::regex warning("Warning: ([a-z_]+) has no measurable effect");
  std::set<std::string> named;
  for (auto it = std::sregex_iterator(html.begin(), html.end(), warning); it != std::sregex_iterator(); ++it) {
    named.insert((*it)[1]);
  }
  EXPECT_EQ(named, std::set<std::string>{"e_mm"});  // the footprint is 4ab: a and b move it
}

TEST_F(Report, ASweepIsShownAgainstItsValueAndAResumeKeepsIt) {
  ASSERT_EQ(Exit("batch " + Study("cable_attachment_sweep.toml") + " --jobs 2 --threads 1 --output-dir " +
                 (dir_ / "results").string()),
            0)
      << LastErr();
  const std::string table = LastOut();
  EXPECT_NE(table.find("swept b_mm"), std::string::npos) << table;
  const auto folder = LastErr().substr(LastErr().find("batch folder: ") + 14);
  const fs::path batch = folder.substr(0, folder.find('\n'));
  const std::string html = Slurp(batch / "report.html");
  EXPECT_NE(html.find("Sweep of cable_attachment_sweep over b_mm"), std::string::npos);
  EXPECT_NE(html.find(">Objective against b (mm)</text>"), std::string::npos);
  EXPECT_NE(html.find(">The optimum's design against b (mm)</text>"), std::string::npos);
  // The sweep table: one row per swept value, each with its study's optimum.
  const json manifest = json::parse(Slurp(batch / "batch.json"));
  for (const json& e : manifest["entries"]) {
    const json s = json::parse(Slurp(rehabopt_test::EntryDir(batch, e) / "summary.json"));
    const double b = s["study"]["sweep"]["b_mm"];
    char row[64];
    std::snprintf(row, sizeof row, "<tr><td>%g</td>", b);
    EXPECT_NE(html.find(row), std::string::npos) << row;
  }
  // Monte-Carlo metrics with their standard errors.
  EXPECT_NE(html.find("<td>workspace_area.closure_area (m²)</td><td>"), std::string::npos);
  EXPECT_TRUE(std::regex_search(html, std::regex("<td>[0-9.]+ ± 0\\.0[0-9]+</td>")));
  // One point of the sweep on its own, then resumed: the swept value stays in its summary.
  const fs::path point = RunInto(Study("cable_attachment_sweep.toml"), "point", "--sweep-point 1");
  EXPECT_EQ(json::parse(Slurp(point / "summary.json"))["study"]["sweep"]["b_mm"], 800.0);
  // Its objective is a Monte-Carlo estimate: the best so far has its standard-error band.
  EXPECT_NE(Figure(Slurp(point / "report.html"), "Run 1: grid").find("± one standard error"), std::string::npos);
  // The record keeps the Monte-Carlo evaluator's samples and seed with every evaluation.
  ASSERT_EQ(Exit("export " + point.string() + " --table evaluations --format json"), 0) << LastErr();
  for (const json& row : json::parse(LastOut())) {
    EXPECT_EQ(row["mc_samples"], 4000);
    EXPECT_EQ(row["mc_seed"], 1);
  }
  ASSERT_EQ(Exit("run --resume " + point.string() + " --progress off"), 0) << LastErr();
  EXPECT_EQ(json::parse(Slurp(point / "summary.json"))["study"]["sweep"]["b_mm"], 800.0);
}

TEST_F(Report, AComparisonSeparatesWhatTheStudiesShare) {
  const fs::path gh = RunInto(Study("exo_gh_target.toml"), "gh");
  const fs::path cable = RunInto(Write("no_effect.toml", kCableThreeVariables), "cable");
  ASSERT_EQ(Exit("report " + gh.string() + " " + cable.string() + " --output " + (dir_ / "both.html").string()), 0)
      << LastErr();
  const std::string html = Slurp(dir_ / "both.html");
  const auto shared = html.find("Optimal geometries compared with the published ones");
  const auto rest = html.find("Quantities only some of the studies have");
  ASSERT_NE(shared, std::string::npos);
  ASSERT_NE(rest, std::string::npos);
  const auto row = [&](const std::string& label) { return html.find("<tr><td>" + label + "</td>"); };
  EXPECT_GT(row("objective"), shared);  // every column has an objective
  EXPECT_LT(row("objective"), rest);
  EXPECT_GT(row("alpha (deg)"), rest);  // only the GH study has alpha and a
  EXPECT_GT(row("a (mm)"), rest);
  EXPECT_NE(html.find("<div class=\"scroll\">"), std::string::npos);
}

TEST_F(Report, CableWorkspacesShowTheFrameTheRequiredRegionAndExactBoundaries) {
  const fs::path dir = RunInto(Study("cable_paper.toml"), "cable_paper");
  const std::string html = Slurp(dir / "report.html");
  for (const char* slice : {"θ = 0°", "θ = 5°", "θ = 15°", "θ from −5° to 5°"}) {
    const std::string plot = Figure(html, std::string("Workspace at ") + slice + ": fixed parameters");
    ASSERT_FALSE(plot.empty()) << slice;
    for (const char* legend : {"frame (the anchors)", "required region"}) {
      EXPECT_NE(plot.find(legend), std::string::npos) << slice << " " << legend;
    }
  }
  // The paper's boundary is the exact polygon: its segments close up, vertex to vertex.
  const std::string csv = Slurp(dir / "analysis_cable_robot_workspace_fixed_parameters_slice_0deg_boundaries.csv");
  std::istringstream lines(csv);
  std::string line;
  std::getline(lines, line);
  EXPECT_EQ(line, "workspace,x0_mm,y0_mm,x1_mm,y1_mm");
  int paper = 0, closure = 0, feasible = 0;
  while (std::getline(lines, line)) {
    paper += line.rfind("1,", 0) == 0, closure += line.rfind("2,", 0) == 0, feasible += line.rfind("3,", 0) == 0;
  }
  EXPECT_EQ(paper, 6);  // a hexagon at theta = 0
  EXPECT_GT(closure, 50);
  EXPECT_GT(feasible, 50);
}

}  // namespace
