// The command line's definition: every subcommand and option with its help, and the values
// they set. main.cpp acts on it; cli_docs.cpp writes the man page and the bash completion
// from it, so that the three never disagree.
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "engine/batch.hpp"
#include "engine/run.hpp"

namespace rehabopt {

struct CommandLine {
  CLI::App app{"rehabopt: design optimisation of rehabilitation robots", "rehabopt"};
  CLI::App* run = nullptr;
  CLI::App* check = nullptr;
  CLI::App* list = nullptr;
  CLI::App* batch = nullptr;
  CLI::App* report = nullptr;
  CLI::App* export_cmd = nullptr;

  // run
  std::string study_path, resume_dir, results_dir, progress = "auto";
  RunOptions run_options;
  int sweep_point = -1;
  CLI::Option* resume = nullptr;
  CLI::Option* run_seed = nullptr;
  CLI::Option* run_output_dir = nullptr;
  CLI::Option* run_sweep_point = nullptr;
  int stop_with_parent = 0;  // a pid
  // shared by run and batch
  std::string output_dir = "results", format = "table";
  std::string seed_text;  // checked by the seed validator, read by ParseSeed
  // check
  std::vector<std::string> check_paths;
  bool check_resolved = false;
  // batch
  BatchOptions batch_options;
  std::string batch_resume;
  std::vector<std::string> batch_studies;
  CLI::Option* batch_seed = nullptr;
  CLI::Option* batch_output_dir = nullptr;
  CLI::Option* jobs_per_rank = nullptr;
  // report
  std::vector<std::string> report_dirs;
  std::string report_output;
  // export
  std::string export_dir, export_format = "csv", export_table = "history", export_output;

  CommandLine();
  CommandLine(const CommandLine&) = delete;
  CommandLine& operator=(const CommandLine&) = delete;
};

// A seed is a whole number in [0, 2^63 - 1] (the record keeps it as a signed 64-bit integer),
// written in decimal digits only; nullopt otherwise.
std::optional<std::uint64_t> ParseSeed(const std::string& text);

// For a first argument that is not a subcommand: the nearest subcommand's name (fewest
// letters to add, drop or change, at most half the word), or "".
std::string NearestSubcommand(const CommandLine& cl, const std::string& word);

// The exit codes as the help, the man page and the README state them.
struct ExitCodeText {
  int code;
  const char* meaning;
};
const std::vector<ExitCodeText>& ExitCodeTexts();

}  // namespace rehabopt
