// Checks one results folder (a run's, or a batch's): summary.json read into the typed
// summary and written again is the same JSON, and the Markdown rendered from what was read
// is the run's summary.md; a batch folder's batch.json reads back as written. Exit 0, or 1
// with what differs. Run on every shipped study by tests/reports_in_browser.sh.
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "engine/batch.hpp"
#include "engine/files.hpp"
#include "engine/run.hpp"

int main(int argc, char** argv) {
  namespace fs = std::filesystem;
  if (argc != 2) {
    std::cerr << "usage: summary_round_trip RESULTS_DIR\n";
    return 2;
  }
  const fs::path dir = argv[1];
  try {
    if (fs::exists(dir / "batch.json")) {
      const nlohmann::json j = rehabopt::ReadJsonFile(dir / "batch.json");
      if (rehabopt::ToJson(rehabopt::BatchManifestFromJson(j, (dir / "batch.json").string())) != j) {
        std::cerr << dir.string() << "/batch.json does not read back as written\n";
        return 1;
      }
      return 0;
    }
    const nlohmann::json j = rehabopt::ReadJsonFile(dir / "summary.json");
    const rehabopt::RunSummary s = rehabopt::RunSummaryFromJson(j, (dir / "summary.json").string());
    if (const nlohmann::json again = rehabopt::ToJson(s); again != j) {
      std::cerr << dir.string() << "/summary.json does not read back as written: "
                << nlohmann::json::diff(j, again).dump() << '\n';
      return 1;
    }
    std::ifstream in(dir / "summary.md", std::ios::binary);
    std::stringstream md;
    md << in.rdbuf();
    if (rehabopt::SummaryMarkdown(s) != md.str()) {
      std::cerr << dir.string() << "/summary.md is not the Markdown of its summary.json\n";
      return 1;
    }
  } catch (const std::exception& e) {
    std::cerr << e.what() << '\n';
    return 1;
  }
  return 0;
}
