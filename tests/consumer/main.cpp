// Runs a study through the installed engine library and prints each run's best design, or
// prints the same from a summary.json that the installed executable wrote, so that the two
// can be compared line by line.
//   consumer STUDY.toml OUTPUT_DIR      consumer --summary summary.json      consumer --version
#include <cstdio>
#include <fstream>
#include <iostream>
#include <string>

#include "engine/run.hpp"
#include "engine/version.hpp"

namespace {
void PrintBest(const rehabopt::RunSummary& summary) {
  for (const auto& run : summary.runs) {
    std::cout << run.backend << ":";
    for (const auto& [name, value] : run.best ? run.best->design : rehabopt::NamedValues{}) {
      char text[64];
      std::snprintf(text, sizeof text, "%.4f", value);
      std::cout << " " << name << "=" << text;
    }
    std::cout << '\n';
  }
}
}  // namespace

int main(int argc, char** argv) {
  const std::string first = argc > 1 ? argv[1] : "";
  if (argc == 2 && first == "--version") {
    // The library's version, the package's and the executable the package names.
    std::cout << rehabopt::kVersion << ' ' << PACKAGE_VERSION << ' ' << PACKAGE_EXECUTABLE << '\n';
    return 0;
  }
  if (argc == 3 && first == "--summary") {
    PrintBest(rehabopt::ReadRunSummary(argv[2]));
    return 0;
  }
  if (argc != 3) {
    std::cerr << "usage: consumer STUDY.toml OUTPUT_DIR | --summary summary.json | --version\n";
    return 2;
  }
  rehabopt::RunOptions options;
  options.output_dir = argv[2];
  options.threads = 1;
  const rehabopt::StudyOutcome outcome = rehabopt::RunStudy(rehabopt::LoadStudy(argv[1]), options);
  PrintBest(outcome.summary);
  return outcome.exit_code;
}
