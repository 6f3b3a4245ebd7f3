// The man page and the bash completion, generated from the command line's definition at
// build time: the completion offers what `--help` lists (run in bash), the man page renders
// without warnings and documents every option and exit code the README states.
#include <gtest/gtest.h>

#include <regex>
#include <set>
#include <sstream>

#include "cli_fixture.hpp"

namespace {
namespace fs = std::filesystem;

class CliPages : public rehabopt_test::CliTest {
 protected:
  // What the completion offers for a command line whose last word is being typed.
  std::set<std::string> Complete(const std::string& words) {
    const std::string script = (dir_ / "complete.sh").string();
    std::ofstream(script) << "source '" REHABOPT_CLI_PAGES "/rehabopt.bash'\n"
                          << "COMP_WORDS=(" << words << ")\n"
                          << "COMP_CWORD=$((${#COMP_WORDS[@]} - 1))\n"
                          << "_rehabopt\nprintf '%s\\n' \"${COMPREPLY[@]}\"\n";
    const std::string cmd = "cd '" + dir_.string() + "' && bash '" + script + "' >" + (dir_ / "words").string() + " 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << rehabopt_test::Slurp(dir_ / "words");
    std::set<std::string> out;
    std::istringstream lines(rehabopt_test::Slurp(dir_ / "words"));
    for (std::string l; std::getline(lines, l);) {
      if (!l.empty()) out.insert(l);
    }
    return out;
  }
  // The long options a subcommand's --help lists.
  std::set<std::string> HelpOptions(const std::string& sub) {
    const rehabopt_test::Result help = Run(sub + " --help");
    EXPECT_EQ(help.exit_code, 0);
    std::set<std::string> out;
    const std::regex option("\n +(?:-[a-z],)?(--[a-z][a-z-]*)");  // an option's own line of the list
    for (auto it = std::sregex_iterator(help.out.begin(), help.out.end(), option); it != std::sregex_iterator(); ++it) {
      out.insert((*it)[1]);
    }
    return out;
  }
};

TEST_F(CliPages, TheCompletionOffersSubcommandsOptionsAndChoices) {
  EXPECT_EQ(Complete("rehabopt ru"), std::set<std::string>{"run"});
  EXPECT_EQ(Complete("rehabopt b"), std::set<std::string>{"batch"});
  EXPECT_EQ(Complete("rehabopt run --th"), std::set<std::string>{"--threads"});
  EXPECT_EQ(Complete("rehabopt run --format ''"), (std::set<std::string>{"table", "json"}));
  EXPECT_EQ(Complete("rehabopt export x --table e"), std::set<std::string>{"evaluations"});
  EXPECT_TRUE(Complete("rehabopt run --threads ''").empty());  // a number: nothing to offer
  // A study file is offered where a path goes.
  Write("my_study.toml", "");
  EXPECT_EQ(Complete("rehabopt check my_"), std::set<std::string>{"my_study.toml"});
  EXPECT_EQ(Complete("rehabopt run --output-dir my_"), std::set<std::string>{"my_study.toml"});
  // Every option that a subcommand's --help lists (--help itself included) is offered.
  for (const std::string sub : {"run", "check", "list", "batch", "report", "export"}) {
    EXPECT_EQ(Complete("rehabopt " + sub + " --"), HelpOptions(sub)) << sub;
  }
}

TEST_F(CliPages, TheManPageRendersAndDocumentsEveryOptionAndExitCode) {
  const fs::path page = fs::path(REHABOPT_CLI_PAGES) / "rehabopt.1";
  // groff's own warnings (-ww) about the page's markup fail the test.
  const std::string render = "groff -man -Tutf8 -ww '" + page.string() + "' 2>" + (dir_ / "warnings").string() +
                             " | col -bx >" + (dir_ / "page").string();
  ASSERT_EQ(std::system(render.c_str()), 0);
  EXPECT_EQ(rehabopt_test::Slurp(dir_ / "warnings"), "");
  const std::string text = rehabopt_test::Slurp(dir_ / "page");
  // groff may hyphenate long words at the end of a line and justifies lines with extra
  // spaces; join them back.
  const std::string joined = std::regex_replace(std::regex_replace(text, std::regex("(\u2010|-)\\n\\s*"), "-"),
                                                std::regex("[ ]+"), " ");
  for (const std::string sub : {"run", "check", "list", "batch", "report", "export"}) {
    EXPECT_NE(joined.find("rehabopt " + sub), std::string::npos) << sub;
    for (const std::string& option : HelpOptions(sub)) EXPECT_NE(joined.find(option), std::string::npos) << sub << " " << option;
  }
  // The exit codes of the README's table, each with a line of the page's EXIT STATUS.
  const std::string readme = rehabopt_test::Slurp(fs::path(REHABOPT_SOURCE_DIR) / "README.md");
  const std::string status = joined.substr(joined.find("EXIT STATUS"));
  const std::regex row("\\n\\| ([0-9]+) \\|");
  int codes = 0;
  for (auto it = std::sregex_iterator(readme.begin(), readme.end(), row); it != std::sregex_iterator(); ++it, ++codes) {
    EXPECT_TRUE(std::regex_search(status, std::regex("\\n\\s+" + (*it)[1].str() + "\\s"))) << (*it)[1] << "\n" << status;
  }
  EXPECT_EQ(codes, 7);
}

}  // namespace
