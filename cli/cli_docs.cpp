// Writes the man page (rehabopt.1) and the bash completion (rehabopt.bash) from the command
// line's definition (cli/app.hpp), at build time: usage: rehabopt_cli_docs OUTPUT_DIR
#include <fstream>
#include <iostream>
#include <sstream>

#include "cli/app.hpp"
#include "engine/version.hpp"

namespace {
using rehabopt::CommandLine;

// roff: a backslash is written \e, a leading dot or quote is protected, and a hyphen that
// is part of an option name is \- so that it is a real minus (searchable, copy-pastable).
std::string Roff(const std::string& text) {
  std::string out;
  for (const char c : text) {
    if (c == '\\') {
      out += "\\e";
    } else if (c == '-') {
      out += "\\-";
    } else {
      out += c;
    }
  }
  if (!out.empty() && (out[0] == '.' || out[0] == '\'')) out = "\\&" + out;
  return out;
}

std::vector<const CLI::Option*> VisibleOptions(const CLI::App& app) {
  return app.get_options([](const CLI::Option* o) { return !o->get_group().empty(); });
}

// The values an option accepts, when they are a fixed set: CLI::IsMember describes itself
// as "{a,b,c}" in the type name.
std::vector<std::string> Choices(const CLI::Option& o) {
  const std::string type = o.get_type_name();
  const auto open = type.find('{'), close = type.find('}');
  std::vector<std::string> out;
  if (open == std::string::npos || close == std::string::npos) return out;
  std::istringstream items(type.substr(open + 1, close - open - 1));
  for (std::string item; std::getline(items, item, ',');) out.push_back(item);
  return out;
}

bool TakesNumber(const CLI::Option& o) {
  const std::string type = o.get_type_name();
  return type.rfind("INT", 0) == 0 || type.rfind("UINT", 0) == 0 || type.find("0..2^63") != std::string::npos;
}

// What the synopsis shows for an option's value.
std::string Placeholder(const CLI::Option& o) {
  if (const auto choices = Choices(o); !choices.empty()) {
    std::string out;
    for (const auto& c : choices) out += (out.empty() ? "" : "|") + c;
    return out;
  }
  return TakesNumber(o) ? "N" : "PATH";
}

std::string ManPage(CommandLine& cl) {
  const std::string title = cl.app.get_description();  // "rehabopt: what it does"
  std::ostringstream m;
  m << ".TH REHABOPT 1 \"\" \"rehabopt " << rehabopt::kVersion << "\" \"User Commands\"\n"
    << ".SH NAME\nrehabopt \\- " << Roff(title.substr(title.find(": ") + 2)) << "\n"
    << ".SH SYNOPSIS\n";
  for (const CLI::App* sub : cl.app.get_subcommands([](const CLI::App*) { return true; })) {
    m << ".B rehabopt " << sub->get_name() << "\n";
    for (const CLI::Option* o : VisibleOptions(*sub)) {
      if (o->get_name() == "--help") continue;
      if (o->get_positional()) {
        m << ".I " << o->get_name(true) << (o->get_expected_max() > 1 ? "..." : "") << "\n";
      } else {
        const bool optional_value = o->get_expected_min() == 0;
        m << "[\\fB" << Roff(o->get_name()) << "\\fR"
          << (o->get_items_expected_max() > 0 ? std::string(optional_value ? " [" : " ") + "\\fI" + Placeholder(*o) +
                                                    "\\fR" + (optional_value ? "]" : "")
                                              : "")
          << "]\n";
      }
    }
    m << ".br\n";
  }
  m << ".B rehabopt\n[\\fB\\-\\-help\\fR] [\\fB\\-\\-version\\fR]\n"
    << ".SH DESCRIPTION\nrehabopt states the design problem of a rehabilitation robot in a study file (TOML), "
       "runs it with grid, sampling, NLopt, Ipopt and Ceres back-ends, records every evaluation, and reports how the "
       "optimal geometry compares with the published one. Every subcommand has \\fB\\-\\-help\\fR.\n"
    << ".SH COMMANDS\n";
  for (const CLI::App* sub : cl.app.get_subcommands([](const CLI::App*) { return true; })) {
    m << ".SS " << sub->get_name() << "\n" << Roff(sub->get_description()) << "\n";
    for (const CLI::Option* o : VisibleOptions(*sub)) {
      if (o->get_name() == "--help") continue;
      m << ".TP\n"
        << (o->get_positional() ? ".I " + o->get_name(true) : ".B " + Roff(o->get_name(false, true))) << "\n"
        << Roff(o->get_description());
      if (const auto choices = Choices(*o); !choices.empty()) {
        m << " (one of:";
        for (const auto& c : choices) m << " " << Roff(c);
        m << ")";
      }
      if (!o->get_default_str().empty()) m << " [default: " << Roff(o->get_default_str()) << "]";
      m << "\n";
    }
  }
  m << ".SH EXIT STATUS\n";
  for (const auto& e : rehabopt::ExitCodeTexts()) m << ".TP\n.B " << e.code << "\n" << Roff(e.meaning) << "\n";
  m << ".SH FILES\n.TP\n.I results/<study>/<run-id>/\nA run's folder: study.resolved.toml, record.sqlite, summary.json, "
       "summary.md, evaluations.csv, analysis tables and report.html.\n"
       ".TP\n.I results/batch/<batch-id>/\nA batch's folder: batch.json, batch.md, report.html and logs/.\n"
    << ".SH SEE ALSO\nThe study format and the results folders are described in the documentation installed with "
       "rehabopt (share/doc/rehabopt: study-format.md, results.md); example studies are in share/rehabopt/studies.\n";
  return m.str();
}

std::string Words(const std::vector<std::string>& words, const char* separator = " ") {
  std::string out;
  for (const auto& w : words) out += (out.empty() ? "" : separator) + w;
  return out;
}

std::string BashCompletion(CommandLine& cl) {
  std::ostringstream b;
  std::vector<std::string> subcommands;
  for (const CLI::App* sub : cl.app.get_subcommands([](const CLI::App*) { return true; })) {
    subcommands.push_back(sub->get_name());
  }
  b << "# bash completion for rehabopt " << rehabopt::kVersion << ", generated from its command-line definition\n"
    << "_rehabopt() {\n"
    << "  local cur=\"${COMP_WORDS[COMP_CWORD]}\" prev=\"${COMP_WORDS[COMP_CWORD-1]}\" sub=\"\" i\n"
    << "  for ((i = 1; i < COMP_CWORD; i++)); do\n"
    << "    case \"${COMP_WORDS[i]}\" in " << Words(subcommands, "|") << ") sub=\"${COMP_WORDS[i]}\"; break ;; esac\n"
    << "  done\n"
    << "  if [[ -z \"$sub\" ]]; then\n"
    << "    COMPREPLY=($(compgen -W \"" << Words(subcommands) << " --help --version\" -- \"$cur\"))\n"
    << "    return\n"
    << "  fi\n"
    << "  case \"$sub $prev\" in\n";
  std::ostringstream options;
  for (const CLI::App* sub : cl.app.get_subcommands([](const CLI::App*) { return true; })) {
    std::vector<std::string> names;
    for (const CLI::Option* o : VisibleOptions(*sub)) {
      if (o->get_positional()) continue;
      for (const auto& l : o->get_lnames()) names.push_back("--" + l);
      if (o->get_items_expected_max() == 0) continue;  // a flag takes no value
      const std::string pattern = "\"" + sub->get_name() + " " + o->get_name() + "\")";
      if (const auto choices = Choices(*o); !choices.empty()) {
        b << "    " << pattern << " COMPREPLY=($(compgen -W \"" << Words(choices) << "\" -- \"$cur\")); return ;;\n";
      } else if (TakesNumber(*o)) {
        b << "    " << pattern << " return ;;\n";  // a number: nothing to offer
      } else {
        b << "    " << pattern << " COMPREPLY=($(compgen -f -- \"$cur\")); return ;;\n";
      }
    }
    options << "    " << sub->get_name() << ") words=\"" << Words(names) << "\" ;;\n";
  }
  b << "  esac\n"
    << "  local words=\"\"\n"
    << "  case \"$sub\" in\n"
    << options.str() << "  esac\n"
    << "  if [[ \"$cur\" == -* ]]; then\n"
    << "    COMPREPLY=($(compgen -W \"$words\" -- \"$cur\"))\n"
    << "  else\n"
    << "    COMPREPLY=($(compgen -f -- \"$cur\"))  # study files and results folders\n"
    << "  fi\n"
    << "}\n"
    << "complete -o filenames -F _rehabopt rehabopt\n";
  return b.str();
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::cerr << "usage: rehabopt_cli_docs OUTPUT_DIR\n";
    return 2;
  }
  CommandLine cl;
  const std::string dir = argv[1];
  std::ofstream man(dir + "/rehabopt.1"), bash(dir + "/rehabopt.bash");
  man << ManPage(cl);
  bash << BashCompletion(cl);
  if (!man.flush() || !bash.flush()) {
    std::cerr << "rehabopt_cli_docs: cannot write into " << dir << '\n';
    return 1;
  }
  return 0;
}
