// Study files: the shipped ones load; every kind of bad input gives an error that names
// the file, line, key and what is expected; all errors of a file are reported together.
#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <numbers>
#include <random>
#include <regex>
#include <set>
#include <sstream>

#include "engine/study.hpp"
#include "engine/study_reader.hpp"
#include "problems/common/units.hpp"
#include "evaluators/analysis.hpp"
#include "evaluators/registry.hpp"
#include "study_text.hpp"

namespace rehabopt {
namespace {
constexpr double kDeg = std::numbers::pi / 180.0;

const std::string kValid = R"([study]
name = "t"

[problem]
kind = "exoskeleton.gh_joint"

[[design]]
name = "alpha_deg"
lower = 0.0
upper = 90.0
initial = 30.0

[[design]]
name = "beta_deg"
lower = 0.0
upper = 90.0
grid_step = 1.0

[objective]
evaluator = "manipulability"
output = "min_abs_det"
sense = "maximize"

[[constraint]]
evaluator = "singular_flexion_angle"
output = "angle_deg"
lower = 135.0
upper = 150.0

[solver]
backend = "nlopt:LN_COBYLA"
)";

using study_text::Errors;
using study_text::ExpectError;
using study_text::Replace;

TEST(Study, ValidFileLoadsInSI) {
  const Study s = ParseStudy(kValid, "s.toml");
  ASSERT_EQ(s.design.size(), 2u);
  EXPECT_DOUBLE_EQ(s.design[0].upper, 90 * kDeg);
  EXPECT_DOUBLE_EQ(s.design[0].initial, 30 * kDeg);
  EXPECT_DOUBLE_EQ(s.design[1].initial, 45 * kDeg);  // midpoint by default
  EXPECT_DOUBLE_EQ(*s.design[1].grid_step, 1 * kDeg);
  ASSERT_EQ(s.constraints.size(), 1u);
  EXPECT_DOUBLE_EQ(s.constraints[0].lower, 135 * kDeg);
  EXPECT_TRUE(s.maximize);
  EXPECT_EQ(s.objective.label, "manipulability.min_abs_det");
  ASSERT_EQ(s.evaluators.size(), 2u);
  EXPECT_EQ(s.evaluators[0].settings.at("flexion"), (std::vector<double>{0.0, 135 * kDeg}));  // default
  // Defaults appear in the resolved study.
  EXPECT_EQ(FindEntry(s.resolved.objective.items[0].settings, "flexion_deg")->value.items[1].number, 135.0);
  EXPECT_EQ(s.resolved.solver.items[0].xtol_rel->value, 1e-8);
}

TEST(Study, ShippedStudiesLoad) {
  for (const char* name : {"exo_gh_paper.toml", "exo_gh_optimal.toml"}) {
    const Study s = LoadStudy(std::string(REHABOPT_SOURCE_DIR) + "/studies/" + name);
    EXPECT_EQ(s.problem->kind, "exoskeleton.gh_joint") << name;
    ASSERT_TRUE(s.reference) << name;
    EXPECT_DOUBLE_EQ(s.reference->x[0], 30 * kDeg);
    EXPECT_DOUBLE_EQ(s.reference->x[1], 45 * kDeg);
  }
}

TEST(Study, SharedEvaluatorInstancesForEqualSettings) {
  const std::string text = Replace(kValid, "[solver]", R"([[constraint]]
evaluator = "manipulability"
output = "mu_max"
lower = 0.85

[solver])");
  const Study s = ParseStudy(text, "s.toml");
  EXPECT_EQ(s.evaluators.size(), 2u);  // manipulability used twice with the same settings
  EXPECT_EQ(s.constraints[1].upper, std::numeric_limits<double>::infinity());
}

// Users write British and American spellings alike.
TEST(Study, SensesInEitherSpelling) {
  EXPECT_TRUE(ParseStudy(Replace(kValid, "sense = \"maximize\"", "sense = \"maximise\""), "s.toml").maximize);
  EXPECT_FALSE(ParseStudy(Replace(kValid, "sense = \"maximize\"", "sense = \"minimise\""), "s.toml").maximize);
  EXPECT_FALSE(ParseStudy(Replace(kValid, "sense = \"maximize\"", "sense = \"minimize\""), "s.toml").maximize);
}

// What rehabopt writes in a study's units is the number the user wrote: 30 deg, stored as
// 30 * pi/180, comes back as 30 (the quotient is 29.999999999999996), and so does every
// 0.5-deg grid node and every length written to a tenth of a mm. A computed value shows
// fewer digits only when they convert back to exactly its SI value; else it is the quotient.
TEST(Units, ValuesComeBackAsTheUserWroteThem) {
  const Unit deg = SplitUnitName("alpha_deg").unit, mm = SplitUnitName("a_mm").unit, m = SplitUnitName("a_m").unit;
  EXPECT_NE(30.0 * deg.to_si / deg.to_si, 30.0);  // what there is to mend
  for (int k = 0; k <= 720; ++k) {
    EXPECT_EQ(FromSi(0.5 * k * deg.to_si, deg), 0.5 * k) << 0.5 * k;
    EXPECT_EQ(FromSi(k / 10.0 * mm.to_si, mm), k / 10.0) << k / 10.0;  // k / 10.0: the double "31.7" reads as
  }
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-4, 4);
  for (int k = 0; k < 10000; ++k) {
    const double si = u(rng), quotient = si / deg.to_si;
    if (quotient * deg.to_si == si) {
      EXPECT_EQ(FromSi(si, deg) * deg.to_si, si) << si;
    } else {
      EXPECT_EQ(FromSi(si, deg), quotient) << si;
    }
    EXPECT_EQ(FromSi(si, m), si);
  }
  EXPECT_EQ(FromSi(INFINITY, deg), INFINITY);
  EXPECT_TRUE(std::isnan(FromSi(NAN, mm)));
}

// Every shipped study, written as its resolved text and read again, is the same study:
// the same parameters, design variables (bounds, initial points, grid steps), settings of
// every evaluator and analysis, constraints and solver runs, exactly. The text keeps the
// user's numbers as written (no SI round trip: initial = 30.0, not 29.999999999999996).
TEST(Study, ResolvedStudiesReadBackToTheSameStudy) {
  for (const auto& entry : std::filesystem::directory_iterator(std::string(REHABOPT_SOURCE_DIR) + "/studies")) {
    if (entry.path().extension() != ".toml") continue;  // studies/targets: their CSV inputs
    for (const Study& s : LoadStudies(entry.path())) {
      const std::string text = SpecText(s.resolved);
      EXPECT_FALSE(std::regex_search(text, std::regex("[0-9]\\.[0-9]{12,}"))) << s.name << ": a long number in\n" << text;
      const Study again = ParseStudy(text, "resolved.toml");
      EXPECT_EQ(again.name, s.name);
      // Design-variable slots hold NaN until a design fills them: equal as NaN.
      ASSERT_EQ(again.parameters.size(), s.parameters.size()) << s.name;
      for (std::size_t k = 0; k < s.parameters.size(); ++k) {
        if (!(std::isnan(s.parameters[k]) && std::isnan(again.parameters[k]))) {
          EXPECT_EQ(again.parameters[k], s.parameters[k]) << s.name << " parameter " << k;
        }
      }
      ASSERT_EQ(again.design.size(), s.design.size()) << s.name;
      for (std::size_t k = 0; k < s.design.size(); ++k) {
        EXPECT_EQ(again.design[k].name, s.design[k].name);
        EXPECT_EQ(again.design[k].lower, s.design[k].lower) << s.name << " " << s.design[k].name;
        EXPECT_EQ(again.design[k].upper, s.design[k].upper) << s.name << " " << s.design[k].name;
        EXPECT_EQ(again.design[k].initial, s.design[k].initial) << s.name << " " << s.design[k].name;
        EXPECT_EQ(again.design[k].grid_step, s.design[k].grid_step) << s.name << " " << s.design[k].name;
      }
      ASSERT_EQ(again.evaluators.size(), s.evaluators.size()) << s.name;
      for (std::size_t k = 0; k < s.evaluators.size(); ++k) {
        EXPECT_EQ(again.evaluators[k].settings, s.evaluators[k].settings) << s.name << " " << s.evaluators[k].spec->name;
      }
      ASSERT_EQ(again.analyses.size(), s.analyses.size()) << s.name;
      for (std::size_t k = 0; k < s.analyses.size(); ++k) {
        EXPECT_EQ(again.analyses[k].settings, s.analyses[k].settings) << s.name << " " << s.analyses[k].spec->name;
      }
      ASSERT_EQ(again.constraints.size(), s.constraints.size()) << s.name;
      for (std::size_t k = 0; k < s.constraints.size(); ++k) {
        EXPECT_EQ(again.constraints[k].lower, s.constraints[k].lower) << s.name;
        EXPECT_EQ(again.constraints[k].upper, s.constraints[k].upper) << s.name;
      }
      ASSERT_EQ(again.solvers.size(), s.solvers.size()) << s.name;
      for (std::size_t k = 0; k < s.solvers.size(); ++k) {
        EXPECT_EQ(again.solvers[k].backend, s.solvers[k].backend) << s.name;
        EXPECT_EQ(again.solvers[k].options.max_evaluations, s.solvers[k].options.max_evaluations) << s.name;
        EXPECT_EQ(again.solvers[k].options.xtol_rel, s.solvers[k].options.xtol_rel) << s.name;
      }
      EXPECT_EQ(SpecText(again.resolved), text) << s.name;  // and writes the same text again
      EXPECT_TRUE(again.resolved == s.resolved) << s.name;   // the same specification
    }
  }
  const Study target = LoadStudy(std::string(REHABOPT_SOURCE_DIR) + "/studies/exo_gh_target.toml");
  EXPECT_NE(SpecText(target.resolved).find("initial = 30.0\n"), std::string::npos);
}

// The specification is what the file writes, in its units, each value where it stands;
// the builder's defaults go into the resolved copy only, with no position.
TEST(Study, TheSpecificationHoldsTheFilesOwnValuesWhereTheyStand) {
  const std::string text =
      "[study]\nname = \"s\"\n\n[problem]\nkind = \"exoskeleton.gh_joint\"\n"
      "[[design]]\nname = \"alpha_deg\"\nlower = 0.0\nupper = 60.0\n"
      "[[design]]\nname = \"beta_deg\"\nlower = 10.0\nupper = 80.0\ninitial = 45.0\n"
      "[objective]\nevaluator = \"manipulability\"\noutput = \"mu_max\"\nsense = \"maximise\"\n"
      "[solver]\nbackend = \"nlopt:GN_ISRES\"\noptions = { population = 12 }\n";
  study_loading::Reader reader("s.toml");
  const std::optional<StudySpec> spec = study_loading::ReadStudySpec(reader, text, "s.toml");
  ASSERT_TRUE(spec && reader.issues().empty()) << (reader.issues().empty() ? "" : reader.issues()[0]);
  ASSERT_EQ(spec->design.items.size(), 2u);
  const DesignSection& beta = spec->design.items[1];
  EXPECT_EQ(beta.name->value, "beta_deg");
  EXPECT_EQ(beta.initial->value, 45.0);  // degrees, as written
  EXPECT_EQ(beta.initial->at.line, 14u);
  EXPECT_EQ(beta.initial->at.column, 11u);
  EXPECT_FALSE(spec->design.items[0].initial);  // not written: not in the specification
  EXPECT_TRUE(spec->problem->values.empty());
  EXPECT_EQ(spec->objective.items[0].sense->value, "maximise");
  ASSERT_EQ(spec->solver.items[0].options.size(), 1u);
  EXPECT_EQ(spec->solver.items[0].options[0].value.type, SpecValue::Type::kInteger);
  EXPECT_EQ(spec->solver.items[0].options[0].value.integer, 12);
  EXPECT_FALSE(spec->solver.items[0].xtol_rel);

  const Study s = ParseStudy(text, "s.toml");
  EXPECT_EQ(s.design[1].initial, 45.0 * kDeg);  // SI in the study
  EXPECT_TRUE(s.maximize);
  const StudySpec& resolved = s.resolved;
  ASSERT_TRUE(resolved.design.items[0].initial);
  EXPECT_EQ(resolved.design.items[0].initial->value, 30.0);  // the midpoint, in degrees
  EXPECT_FALSE(resolved.design.items[0].initial->at.in_file());
  EXPECT_EQ(resolved.solver.items[0].xtol_rel->value, 1e-8);
  EXPECT_EQ(resolved.design.items[1], beta);
  EXPECT_FALSE(resolved == *spec);  // the defaults
  // Written and read again: the same specification, defaults and all.
  study_loading::Reader again_reader("again.toml");
  const std::optional<StudySpec> again = study_loading::ReadStudySpec(again_reader, SpecText(resolved), "again.toml");
  ASSERT_TRUE(again && again_reader.issues().empty());
  EXPECT_TRUE(*again == resolved);
}

// Every shipped study file, read, written and read again, is the same specification, and
// the text written holds each number the file writes (key = number) as the same number.
TEST(Study, EveryShippedFileReadWrittenAndReadAgainIsTheSameSpecification) {
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(std::string(REHABOPT_SOURCE_DIR) + "/studies")) {
    if (entry.path().extension() != ".toml") continue;
    std::ifstream in(entry.path());
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    study_loading::Reader reader(entry.path().string()), again_reader("again.toml");
    const std::optional<StudySpec> spec = study_loading::ReadStudySpec(reader, text, entry.path().string());
    ASSERT_TRUE(spec && reader.issues().empty()) << entry.path();
    const std::string written = SpecText(*spec);
    const std::optional<StudySpec> again = study_loading::ReadStudySpec(again_reader, written, "again.toml");
    ASSERT_TRUE(again && again_reader.issues().empty()) << entry.path() << "\n" << written;
    EXPECT_TRUE(*again == *spec) << entry.path() << "\n" << written;
    EXPECT_EQ(SpecText(*again), written) << entry.path();
    const std::regex number_line("^([A-Za-z_0-9]+) = ([-+]?[0-9][-+0-9.eE_]*)$");
    std::multimap<std::string, double> out;
    std::istringstream w(written);
    for (std::string line; std::getline(w, line);) {
      std::smatch m;
      if (std::regex_match(line, m, number_line)) out.emplace(m[1], std::stod(m[2]));
    }
    std::istringstream t(text);
    int numbers = 0;
    for (std::string line; std::getline(t, line);) {
      std::smatch m;
      if (!std::regex_match(line, m, number_line) || m[2].str().find('_') != std::string::npos) continue;
      ++numbers;
      const double v = std::stod(m[2]);
      const auto [lo, hi] = out.equal_range(m[1]);
      EXPECT_TRUE(std::any_of(lo, hi, [&](const auto& kv) { return kv.second == v; }))
          << entry.path() << ": " << line << " is not in the written text";
    }
    EXPECT_GT(numbers, 3) << entry.path();
    ++files;
  }
  EXPECT_GE(files, 15);
}

// The resolved text keeps the user's order of tables and keys, adds the defaults after the
// keys of their table, and writes strings that read back as they were.
TEST(Study, ResolvedTextKeepsTheFilesOrder) {
  const std::string text = Replace(Replace(kValid, "name = \"t\"", "name = \"t\"\ndescription = \"a \\\"quoted\\\" \\\\ path, \u00b0\""),
                                   "[[design]]\nname = \"beta_deg\"\nlower = 0.0\nupper = 90.0",
                                   "[[design]]\nupper = 90.0\nname = \"beta_deg\"\nlower = 0.0");
  const Study s = ParseStudy(text, "s.toml");
  const std::string resolved = SpecText(s.resolved);
  auto at = [&](const std::string& part) {
    const auto p = resolved.find(part);
    EXPECT_NE(p, std::string::npos) << part << " not in\n" << resolved;
    return p;
  };
  EXPECT_LT(at("[study]"), at("[problem]"));
  EXPECT_LT(at("[problem]"), at("[[design]]"));
  EXPECT_LT(at("[[design]]"), at("[objective]"));
  EXPECT_LT(at("[objective]"), at("[[constraint]]"));
  EXPECT_LT(at("[[constraint]]"), at("[solver]"));
  // The second design variable as written (upper, name, lower), its default initial after.
  EXPECT_NE(resolved.find("upper = 90.0\nname = \"beta_deg\"\nlower = 0.0\ngrid_step = 1.0\ninitial = 45.0\n"),
            std::string::npos)
      << resolved;
  EXPECT_LT(at("backend = \"nlopt:LN_COBYLA\""), at("xtol_rel = "));  // a default, after the user's key
  const Study again = ParseStudy(resolved, "resolved.toml");
  EXPECT_EQ(again.description, s.description);
  EXPECT_EQ(s.description, "a \"quoted\" \\ path, \u00b0");
  EXPECT_EQ(SpecText(again.resolved), resolved);
}

// One pass: a back-end that cannot handle the study's constraint is reported together with
// an error in that very constraint (its shape is taken from the file, not from the parsed
// constraints), each at its own line.
TEST(Study, OnePassListsABackEndMismatchWithTheOtherErrors) {
  const auto errors = Errors(Replace(Replace(kValid, "nlopt:LN_COBYLA", "nlopt:LN_BOBYQA"), "lower = 135.0",
                                     "lower = 135.0\nbogus = 1"));
  ASSERT_EQ(errors.size(), 2u) << (errors.empty() ? "" : errors[0]);
  EXPECT_NE(errors[0].find("s.toml:28:1: unknown key 'bogus'"), std::string::npos) << errors[0];
  EXPECT_NE(errors[1].find("s.toml:32:11: [solver]: back-end 'nlopt:LN_BOBYQA' cannot handle inequality constraints"),
            std::string::npos)
      << errors[1];
}

TEST(Study, MalformedToml) {
  ExpectError(Replace(kValid, "upper = 90.0\ninitial", "upper = = 90.0\ninitial"), 10, {"malformed TOML"});
}

TEST(Study, UnknownKeysListTheValidOnes) {
  ExpectError(Replace(kValid, "initial = 30.0", "inital = 30.0"), 11,
              {"unknown key 'inital'", "[[design]] #1", "valid keys: name, lower, upper, initial, grid_step"});
  ExpectError(Replace(kValid, "[solver]", "[solvr]\nx = 1\n[solver]"), 30, {"unknown key 'solvr'", "solver"});
  ExpectError(Replace(kValid, "sense = \"maximize\"", "sense = \"maximize\"\nflex_deg = [0.0, 1.0]"), 23,
              {"unknown key 'flex_deg'", "flexion_deg or flexion_rad"});
  ExpectError(Replace(kValid, "backend = \"nlopt:LN_COBYLA\"", "backend = \"nlopt:LN_COBYLA\"\nmaxeval = 5"), 32,
              {"unknown key 'maxeval'", "max_evaluations"});
}

TEST(Study, UnknownNamesListTheChoices) {
  ExpectError(Replace(kValid, "exoskeleton.gh_joint", "exoskeleton.elbow"), 5,
              {"unknown problem kind 'exoskeleton.elbow'", "exoskeleton.gh_joint"});
  ExpectError(Replace(kValid, "evaluator = \"manipulability\"", "evaluator = \"dexterity\""), 20,
              {"unknown evaluator 'dexterity'", "manipulability, singular_flexion_angle"});
  ExpectError(Replace(kValid, "nlopt:LN_COBYLA", "nlopt:LN_COBYLLA"), 31,
              {"unknown back-end 'nlopt:LN_COBYLLA'", "nlopt:LN_COBYLA", "grid"});
  ExpectError(Replace(kValid, "name = \"alpha_deg\"", "name = \"gamma_deg\""), 8,
              {"'gamma_deg' is not a parameter", "alpha_deg or alpha_rad"});
  ExpectError(Replace(kValid, "output = \"min_abs_det\"", "output = \"mu\""), 21,
              {"no output 'mu'", "mu_max"});
}

TEST(Study, UnitsMustFitTheQuantity) {
  ExpectError(Replace(kValid, "name = \"alpha_deg\"", "name = \"alpha_mm\""), 8,
              {"'alpha_mm'", "angle", "alpha_deg or alpha_rad"});
  ExpectError(Replace(kValid, "output = \"angle_deg\"", "output = \"angle\""), 26, {"no output 'angle'", "angle_deg"});
}

TEST(Study, BadNumbers) {
  ExpectError(Replace(kValid, "lower = 0.0\nupper = 90.0\ninitial", "lower = 95.0\nupper = 90.0\ninitial"), 9,
              {"lower = 95 > upper = 90"});
  ExpectError(Replace(kValid, "initial = 30.0", "initial = 120.0"), 11, {"initial = 120 is outside [0, 90]"});
  ExpectError(Replace(kValid, "initial = 30.0", "initial = nan"), 11, {"'initial'", "finite number", "nan"});
  ExpectError(Replace(kValid, "upper = 150.0", "upper = inf"), 28, {"'upper'", "finite number"});
  ExpectError(Replace(kValid, "grid_step = 1.0", "grid_step = 0.0"), 17, {"grid_step must be > 0"});
  ExpectError(Replace(kValid, "grid_step = 1.0", "grid_step = -1.0"), 17, {"grid_step must be > 0"});
  ExpectError(Replace(kValid, "initial = 30.0", "initial = \"30\""), 11, {"'initial'", "must be a number"});
  ExpectError(Replace(kValid, "upper = 90.0\ninitial", "upper = 400.0\ninitial"), 10,
              {"outside the range of alpha", "[-180, 180]"});
  ExpectError(Replace(kValid, "lower = 135.0", "lower = 155.0"), 27, {"lower = 155 > upper = 150"});
  ExpectError(Replace(kValid, "sense = \"maximize\"", "sense = \"largest\""), 22, {"\"minimize\" or \"maximize\""});
  ExpectError(Replace(kValid, "output = \"min_abs_det\"", "output = \"min_abs_det\"\nflexion_deg = [100.0, 10.0]"), 22,
              {"flexion must be [lower, upper] with lower <= upper"});
  ExpectError(Replace(kValid, "output = \"min_abs_det\"", "output = \"min_abs_det\"\nflexion_deg = [1.0]"), 22,
              {"'flexion_deg'", "array of 2 numbers"});
}

TEST(Study, BackEndMustFitTheProblem) {
  ExpectError(Replace(kValid, "nlopt:LN_COBYLA", "nlopt:LN_BOBYQA"), 31, {"cannot handle inequality constraints (the problem has 1)"});
  ExpectError(Replace(kValid, "backend = \"nlopt:LN_COBYLA\"", "backend = \"grid\"\nmax_evaluations = 100"), 31,
              {"the grid has 1001 nodes", "max_evaluations = 100"});
  ExpectError(Replace(kValid, "backend = \"nlopt:LN_COBYLA\"", "backend = \"nlopt:GN_ISRES\"\nmax_evaluations = 0"), 31,
              {"stops only on a budget"});
  ExpectError(Replace(kValid, "backend = \"nlopt:LN_COBYLA\"",
                      "backend = \"nlopt:LN_COBYLA\"\non_evaluation_failure = \"skip\""), 32,
              {"cannot skip failed evaluations"});
}

TEST(Study, BackEndOptionsAreCheckedByTheBackEnd) {
  const Study s = ParseStudy(Replace(kValid, "backend = \"nlopt:LN_COBYLA\"",
                                     "backend = \"ipopt\"\noptions = { tol = 1e-9, print_level = 0, mu_strategy = \"adaptive\" }"),
                             "s.toml");
  EXPECT_EQ(std::get<double>(s.solvers[0].options.backend_options.at("tol")), 1e-9);
  EXPECT_EQ(std::get<std::int64_t>(s.solvers[0].options.backend_options.at("print_level")), 0);
  ExpectError(Replace(kValid, "backend = \"nlopt:LN_COBYLA\"", "backend = \"ipopt\"\noptions = { tolerance = 1e-9 }"), 32,
              {"Ipopt does not accept option 'tolerance'"});
  ExpectError(Replace(kValid, "backend = \"nlopt:LN_COBYLA\"", "backend = \"nlopt:LN_COBYLA\"\noptions = { tol = 1e-9 }"), 32,
              {"takes no option"});
  ExpectError(Replace(kValid, "backend = \"nlopt:LN_COBYLA\"", "backend = \"ipopt\"\noptions = { tol = [1] }"), 32,
              {"option 'tol' must be a number or a string"});
}

TEST(Study, SamplingAndMultiStartSettings) {
  const auto with = [&](const std::string& solver) {
    return Replace(kValid, "backend = \"nlopt:LN_COBYLA\"", solver);
  };
  const Study s = ParseStudy(with("backend = \"multistart\"\nlocal = \"nlopt:LN_COBYLA\"\nstarts = \"lhs\"\ndesigns = 8"), "s.toml");
  EXPECT_EQ(s.solvers[0].local, "nlopt:LN_COBYLA");
  EXPECT_EQ(s.solvers[0].designs, 8);
  EXPECT_TRUE(s.warnings.empty());
  EXPECT_EQ(s.resolved.solver.items[0].merge_tolerance->value, 1e-4);
  ExpectError(with("backend = \"multistart\""), 31, {"multistart needs local"});
  ExpectError(with("backend = \"multistart\"\nlocal = \"nlopt:LN_BOBYQA\""), 31, {"back-end 'nlopt:LN_BOBYQA' cannot handle inequality"});
  ExpectError(with("backend = \"multistart\"\nlocal = \"ipopt\"\nstarts = \"random\""), 33, {"starts must be"});
  ExpectError(with("backend = \"sobol\"\ndesigns = 0"), 32, {"'designs'", "must be in [1, 1000000], got 0"});
  ExpectError(with("backend = \"sobol\"\nscramble = 1"), 32, {"scramble must be true or false"});
  ExpectError(with("backend = \"points\""), 31, {"needs points_file"});
  ExpectError(with("backend = \"points\"\npoints_file = \"missing.csv\""), 32, {"missing.csv does not exist"});
}

TEST(Study, PointsFileIsReadInTheStudyUnits) {
  const auto dir = std::filesystem::temp_directory_path() / ("rehabopt_points_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "p.csv") << "beta_deg, alpha_deg\n45, 30\n10, 80\n";
  std::ofstream(dir / "bad.csv") << "alpha_deg,beta_deg\n30,45\n30,nan\n";
  const std::string text = Replace(kValid, "backend = \"nlopt:LN_COBYLA\"", "backend = \"points\"\npoints_file = \"p.csv\"");
  const Study s = ParseStudy(text, (dir / "s.toml").string());
  ASSERT_EQ(s.solvers[0].points.rows(), 2);
  EXPECT_DOUBLE_EQ(s.solvers[0].points(0, 0), 30 * kDeg);  // alpha, whatever the column order
  EXPECT_DOUBLE_EQ(s.solvers[0].points(1, 1), 10 * kDeg);
  // The resolved study names the file absolutely: it still loads from the results folder.
  EXPECT_EQ(s.resolved.solver.items[0].points_file->value, (dir / "p.csv").string());
  std::ostringstream resolved;
  resolved << SpecText(s.resolved);
  std::filesystem::create_directories(dir / "results");
  EXPECT_EQ(ParseStudy(resolved.str(), (dir / "results" / "study.resolved.toml").string()).solvers[0].points,
            s.solvers[0].points);
  try {
    ParseStudy(Replace(text, "p.csv", "bad.csv"), (dir / "s.toml").string());
    FAIL();
  } catch (const StudyError& e) {
    EXPECT_NE(std::string(e.what()).find("bad.csv:3: beta_deg must be a finite number in [0, 90]"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(dir);
}

TEST(Study, ResidualsMakeALeastSquaresStudy) {
  const std::string objective = "[objective]\nevaluator = \"manipulability\"\noutput = \"min_abs_det\"\nsense = \"maximize\"\n";
  const std::string residual =
      "[[residual]]\nevaluator = \"singular_flexion_angle\"\noutput = \"angle_deg\"\ntarget = 150.0\nscale = 2.0\n";
  const Study s = ParseStudy(Replace(kValid, objective, residual), "s.toml");
  ASSERT_EQ(s.residuals.size(), 1u);
  EXPECT_DOUBLE_EQ(s.residuals[0].target, 150 * kDeg);
  EXPECT_DOUBLE_EQ(s.residuals[0].scale, 2 * kDeg);
  EXPECT_FALSE(s.maximize);
  ExpectError(Replace(kValid, objective, objective + residual), 19, {"either [objective] or [[residual]]"});
  ExpectError(Replace(kValid, objective, Replace(residual, "scale = 2.0", "scale = 0.0")), 23, {"scale must be > 0"});
  ExpectError(Replace(kValid, objective, Replace(residual, "target = 150.0\n", "")), 19, {"missing key 'target'"});
  ExpectError(Replace(Replace(kValid, objective, residual), "nlopt:LN_COBYLA", "ceres"), 32,
              {"unsupported: use ipopt or nlopt:"});
  // A plain objective is refused at check by the one capability check, not when Ceres runs.
  ExpectError(Replace(study_text::kGhGrid, "backend = \"grid\"", "backend = \"ceres\""), 23, {"solves least-squares problems only"});
}

TEST(Study, SeveralObjectivesMakeAParetoStudy) {
  const std::string objective = "[objective]\nevaluator = \"manipulability\"\noutput = \"min_abs_det\"\nsense = \"maximize\"\n";
  const std::string two =
      "[[objective]]\nevaluator = \"manipulability\"\noutput = \"min_abs_det\"\nsense = \"maximize\"\n"
      "[[objective]]\nevaluator = \"singular_flexion_angle\"\noutput = \"margin_deg\"\nsense = \"maximize\"\n";
  const std::string text = Replace(kValid, objective, two) + "\n[reference]\nalpha_deg = 30.0\nbeta_deg = 45.0\n";
  const Study s = ParseStudy(text, "s.toml");
  ASSERT_EQ(s.objectives.size(), 2u);
  EXPECT_EQ(s.objectives[1].first.label, "singular_flexion_angle.margin_deg");
  EXPECT_EQ(s.dominance.size(), 2u);  // the reference is compared in the objectives
  EXPECT_EQ(s.pareto.points, 11);
  EXPECT_EQ(s.resolved.pareto->method->value, "weighted_sum");
  const Study e = ParseStudy(text + "\n[pareto]\nmethod = \"epsilon_constraint\"\npoints = 5\n", "s.toml");
  EXPECT_EQ(e.pareto.method, ParetoSettings::Method::kEpsilonConstraint);
  EXPECT_EQ(e.pareto.points, 5);
  ExpectError(text + "\n[pareto]\nmethod = \"nsga\"\n", 42, {"weighted_sum\" or \"epsilon_constraint"});
  ExpectError(text + "\n[pareto]\npoints = 1\n", 42, {"'points'", "must be in [2, 1000], got 1"});
  ExpectError(kValid + "\n[pareto]\npoints = 5\n", 33, {"[pareto] needs two or more [[objective]]"});
}

TEST(Study, MissingPiecesAreNamed) {
  ExpectError(Replace(kValid, "[objective]\nevaluator = \"manipulability\"\noutput = \"min_abs_det\"\nsense = \"maximize\"\n", ""),
              1, {"missing table [objective]"});
  const std::string one_design = Replace(kValid, "[[design]]\nname = \"beta_deg\"\nlower = 0.0\nupper = 90.0\ngrid_step = 1.0\n", "");
  ExpectError(one_design, 4, {"parameter 'beta' has no value", "beta_deg or beta_rad", "[problem]"});
  const Study fixed = ParseStudy(Replace(one_design, "kind = \"exoskeleton.gh_joint\"", "kind = \"exoskeleton.gh_joint\"\nbeta_deg = 45.0"), "s.toml");
  EXPECT_DOUBLE_EQ(fixed.parameters[1], 45 * kDeg);
  ExpectError(Replace(kValid, "kind = \"exoskeleton.gh_joint\"", "kind = \"exoskeleton.gh_joint\"\nbeta_deg = 45.0"), 6,
              {"fixed in [problem] and also a design variable"});
  ExpectError(Replace(kValid, "lower = 135.0\nupper = 150.0\n", ""), 24, {"needs 'lower', 'upper' or both"});
}

TEST(Study, EveryErrorIsReportedAtOnce) {
  std::string text = Replace(kValid, "initial = 30.0", "initial = 300.0");
  text = Replace(text, "grid_step = 1.0", "grid_step = -1.0");
  text = Replace(text, "sense = \"maximize\"", "sense = \"up\"");
  text = Replace(text, "nlopt:LN_COBYLA", "nlopt:NOPE");
  EXPECT_EQ(Errors(text).size(), 4u);
}

TEST(Study, ComparisonNeedsAReferenceAndKnownMetrics) {
  const std::string with_ref = kValid + "\n[reference]\nalpha_deg = 30.0\nbeta_deg = 45.0\n";
  const Study s = ParseStudy(with_ref + "\n[comparison]\nmaximize = [\"manipulability.mu_max\"]\n", "s.toml");
  ASSERT_EQ(s.dominance.size(), 1u);
  EXPECT_TRUE(s.dominance[0].second);
  ExpectError(with_ref + "\n[comparison]\nmaximize = [\"manipulability.mu\"]\n", 38, {"unknown metric 'manipulability.mu'"});
  ExpectError(kValid + "\n[comparison]\nmaximize = [\"manipulability.mu_max\"]\n", 33, {"add [reference]"});
  ExpectError(kValid + "\n[reference]\nalpha_deg = 30.0\n", 33, {"missing key 'beta_deg' in [reference]"});
}

TEST(Study, UnreadableFile) {
  try {
    LoadStudy("/nonexistent/study.toml");
    FAIL();
  } catch (const StudyError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/study.toml: cannot open"), std::string::npos);
  }
  try {
    LoadStudy(std::filesystem::temp_directory_path());
    FAIL();
  } catch (const StudyError& e) {
    EXPECT_NE(std::string(e.what()).find("not a regular file"), std::string::npos) << e.what();
  }
}


// Every setting declares its type and range once: every default fits its own declaration,
// Make refuses a value outside it (with the setting's name), whatever the caller.
TEST(TypedSettings, DefaultsFitTheirDeclarationsAndMakeRefusesWhatDoesNot) {
  int settings = 0;
  auto check = [&](const std::vector<SettingSpec>& specs, const std::string& owner) {
    for (const SettingSpec& s : specs) {
      ++settings;
      EXPECT_EQ(SettingProblem(s, s.default_value), "") << owner << " " << s.name;
      EXPECT_NE(SettingSummary(s).find("default"), std::string::npos);
    }
  };
  int monte_carlo = 0;
  for (const EvaluatorSpec& e : EvaluatorRegistry()) {
    check(e.settings, e.name);
    // A Monte-Carlo evaluator declares it, and has the shared samples and seed settings.
    auto has = [&](const char* n) {
      return std::any_of(e.settings.begin(), e.settings.end(), [&](const SettingSpec& s) { return s.name == n; });
    };
    EXPECT_EQ(e.monte_carlo, has("samples") && has("seed")) << e.name;
    monte_carlo += e.monte_carlo;
  }
  EXPECT_EQ(monte_carlo, 7);  // workspace_coverage, compatibility, cable_workspace_coverage, cable_interference,
                              // workspace_area, spatial_workspace, spatial_interference
  for (const AnalysisSpec& a : AnalysisRegistry()) check(a.settings, a.name);
  EXPECT_GT(settings, 60);
  const EvaluatorSpec* coverage = FindEvaluator("cable_workspace_coverage");
  ASSERT_NE(coverage, nullptr);
  Settings s = coverage->Defaults();
  EXPECT_NO_THROW(coverage->Make(s));
  s["samples"] = {2.5};
  try {
    coverage->Make(s);
    ADD_FAILURE() << "a fractional sample count was accepted";
  } catch (const SettingError& e) {
    EXPECT_EQ(e.setting(), "samples");
    EXPECT_EQ(std::string(e.what()), "samples must be a whole number from 1 to 100000000, got 2.5");
  }
  s = coverage->Defaults();
  s["region_theta"] = {0.1, -0.1};
  EXPECT_THROW(coverage->Make(s), SettingError);
  s = coverage->Defaults();
  s["load"] = {1.0};  // the load box has two numbers
  EXPECT_THROW(coverage->Make(s), SettingError);
  const AnalysisSpec* workspace = FindAnalysis("cable_robot.workspace");
  ASSERT_NE(workspace, nullptr);
  s = workspace->Defaults();
  s["slices"] = std::vector<double>(kMaxListSetting + 1, 0.0);
  EXPECT_THROW(workspace->Make(s), SettingError);
}

}  // namespace
}  // namespace rehabopt

namespace rehabopt {
namespace {
// The complete example in docs/study-format.md must stay a valid study.
// Every example of docs/study-format.md loads, and there is one per problem.
TEST(Study, DocumentedExamplesLoad) {
  std::ifstream in(std::string(REHABOPT_SOURCE_DIR) + "/docs/study-format.md");
  std::string doc((std::istreambuf_iterator<char>(in)), {});
  std::set<std::string> kinds;
  int examples = 0;
  for (auto begin = doc.find("```toml\n"); begin != std::string::npos; begin = doc.find("```toml\n", begin + 8)) {
    const auto end = doc.find("```", begin + 8);
    const std::vector<Study> studies = ParseStudies(doc.substr(begin + 8, end - begin - 8), "docs/study-format.md");
    ++examples;
    kinds.insert(studies.front().problem->kind);
    if (studies.front().problem->kind == "exoskeleton.gh_joint") {
      EXPECT_EQ(studies[0].solvers.size(), 2u);
      EXPECT_EQ(studies[0].dominance.size(), 2u);
    }
    if (studies.front().name.rfind("cable_example", 0) == 0) {
      EXPECT_EQ(studies.size(), 3u);  // b = 800, 900, 1000 mm
      EXPECT_EQ(studies[0].solvers[0].options.on_failure, SolverOptions::OnFailure::kPenalty);
    }
    if (studies.front().name == "square_frame") {
      ASSERT_TRUE(studies[0].derived);
      EXPECT_EQ(studies[0].derived->derived().size(), 3u);  // b, f, t_max
    }
  }
  EXPECT_EQ(examples, 7);
  EXPECT_EQ(kinds.size(), ProblemRegistry().size()) << "one example per problem";
}
TEST(Study, FailurePolicies) {
  const std::string cobyla = "backend = \"nlopt:LN_COBYLA\"";
  const Study s = ParseStudy(Replace(kValid, cobyla, cobyla + "\non_evaluation_failure = \"penalty\"\nfailure_penalty = "
                                                                "-1.0\nevaluation_retries = 2"),
                             "s.toml");
  EXPECT_EQ(s.solvers[0].options.on_failure, SolverOptions::OnFailure::kPenalty);
  EXPECT_DOUBLE_EQ(s.solvers[0].options.failure_penalty, -1.0);  // min_abs_det is dimensionless
  EXPECT_EQ(s.solvers[0].options.evaluation_retries, 2);
  EXPECT_EQ(s.resolved.solver.items[0].on_evaluation_failure->value, "penalty");
  EXPECT_EQ(s.resolved.solver.items[0].evaluation_retries->value, 2);
  ExpectError(Replace(kValid, cobyla, cobyla + "\non_evaluation_failure = \"penalty\""), 32, {"needs failure_penalty"});
  ExpectError(Replace(kValid, cobyla, cobyla + "\nfailure_penalty = 1.0"), 32,
              {"failure_penalty needs on_evaluation_failure = \"penalty\""});
  ExpectError(Replace(kValid, cobyla, cobyla + "\non_evaluation_failure = \"retry\""), 32,
              {"\"abort\", \"skip\" or \"penalty\"", "\"retry\""});
  ExpectError(Replace(kValid, cobyla, cobyla + "\nevaluation_retries = -1"), 32, {"'evaluation_retries'", "must be in [0, 100], got -1"});
  ExpectError(Replace(kValid, cobyla,
                      "backend = \"nlopt:LD_SLSQP\"\non_evaluation_failure = \"penalty\"\nfailure_penalty = 0.0"),
              32, {"uses gradients"});
}

// A [sweep] over an evaluator or analysis setting puts each value into every table whose
// evaluator or analysis declares it; the value is checked against the declaration.
TEST(Study, SweepsOverSettings) {
  const std::string cable = R"([study]
name = "m"
[problem]
kind = "cable_robot.planar_rectangle"
b_mm = 1000.0
t_min_N = 10.0
t_max_N = 500.0
e_mm = 100.0
f_mm = 250.0
[sweep]
load_moment_N_m = [2.0, 40.0]
[[design]]
name = "a_mm"
lower = 300.0
upper = 1500.0
[objective]
evaluator = "cable_geometry"
output = "footprint_m2"
sense = "minimize"
[[constraint]]
evaluator = "tension_feasibility"
output = "margin_N"
lower = 90.0
[[analysis]]
kind = "cable_robot.workspace"
samples = 1000
[solver]
backend = "nlopt:LN_COBYLA"
)";
  const std::vector<Study> studies = ParseStudies(cable, "s.toml");
  ASSERT_EQ(studies.size(), 2u);
  EXPECT_EQ(studies[1].name, "m.load_moment_N_m-40");
  for (const Study& s : studies) {  // the constraint's evaluator and the analysis both take it
    const double moment = s.swept.at(0).value.at(0);
    const auto& tension = std::find_if(s.evaluators.begin(), s.evaluators.end(),
                                       [](const EvaluatorUse& e) { return e.spec->name == "tension_feasibility"; });
    ASSERT_NE(tension, s.evaluators.end());
    EXPECT_EQ(tension->settings.at("load_moment"), std::vector<double>{moment});
    EXPECT_EQ(s.analyses.at(0).settings.at("load_moment"), std::vector<double>{moment});
  }
  auto first_error = [&](const std::string& from, const std::string& to) {
    try {
      ParseStudies(Replace(cable, from, to), "s.toml");
    } catch (const StudyError& e) {
      return e.issues().at(0);
    }
    return std::string("no error");
  };
  EXPECT_NE(first_error("load_moment_N_m = [2.0, 40.0]", "load_moment_N_m = [2.0, -4.0]")
                .find("s.toml:11:1: [sweep]: 'load_moment_N_m' = -4: load_moment must be within [0, 100000] N_m"),
            std::string::npos);
  EXPECT_NE(first_error("lower = 90.0", "lower = 90.0\nload_moment_N_m = 3.0")
                .find("s.toml:24:19: [sweep]: 'load_moment_N_m' is also set here"),
            std::string::npos);
  // A setting of two numbers (the load box) takes arrays of two numbers, not one number.
  EXPECT_NE(first_error("load_moment_N_m = [2.0, 40.0]", "load_N = [20.0, 40.0]")
                .find("s.toml:11:1: [sweep]: 'load_N' = 20: load must be 2 numbers, got 1"),
            std::string::npos);
  const std::vector<Study> boxes =
      ParseStudies(Replace(cable, "load_moment_N_m = [2.0, 40.0]", "load_N = [[100.0, 50.0], [150.0, 150.0]]"), "s.toml");
  ASSERT_EQ(boxes.size(), 2u);
  EXPECT_EQ(boxes[0].name, "m.load_N-100_50");
  EXPECT_EQ(boxes[0].swept.at(0).value, (std::vector<double>{100.0, 50.0}));
  EXPECT_EQ(boxes[1].analyses.at(0).settings.at("load"), (std::vector<double>{150.0, 150.0}));
}

// [sweep.solver]: a number of every [solver] table, checked at its line.
TEST(Study, SweepsOverSolverSettings) {
  const std::string text = Replace(Replace(kValid, "[objective]", "[sweep.solver]\nxtol_rel = [1e-4, 1e-6]\ndesigns = [8, 16]\n\n[objective]"),
                                   "[solver]\nbackend = \"nlopt:LN_COBYLA\"",
                                   "[[solver]]\nbackend = \"nlopt:LN_COBYLA\"\n[[solver]]\nbackend = \"lhs\"");
  const std::vector<Study> studies = ParseStudies(text, "s.toml");
  ASSERT_EQ(studies.size(), 4u);
  EXPECT_EQ(studies[1].name, "t.solver.xtol_rel-0.0001.solver.designs-16");
  for (const Study& s : studies) {
    ASSERT_EQ(s.solvers.size(), 2u);
    for (const SolverRun& run : s.solvers) {  // every [[solver]] table gets the value
      EXPECT_EQ(run.options.xtol_rel, s.swept.at(0).value.at(0));
      EXPECT_EQ(run.designs, s.swept.at(1).value.at(0));
    }
  }
  EXPECT_EQ(studies[3].solvers[1].designs, 16);
  // What the solver reads, as integers where it takes them.
  EXPECT_NE(SpecText(studies[0].resolved).find("designs = 8\n"), std::string::npos);
  auto errors = [&](const std::string& from, const std::string& to) {
    try {
      ParseStudies(Replace(text, from, to), "s.toml");
    } catch (const StudyError& e) {
      std::string all;
      for (const auto& i : e.issues()) all += i + "\n";
      return all;
    }
    return std::string("no error");
  };
  EXPECT_NE(errors("designs = [8, 16]", "design = [8, 16]").find("'design' is not a number of [solver]; valid: xtol_rel"),
            std::string::npos);
  EXPECT_NE(errors("designs = [8, 16]", "designs = [8, 16.5]").find("'solver.designs': each value is one whole number"),
            std::string::npos);
  EXPECT_NE(errors("backend = \"lhs\"", "backend = \"lhs\"\nxtol_rel = 1e-3").find("'solver.xtol_rel' is also set here"),
            std::string::npos);
  // A value the solver refuses is said as the solver reads it, naming the study.
  EXPECT_NE(errors("designs = [8, 16]", "designs = [0, 16]").find("(in study t.solver.xtol_rel-0.0001.solver.designs-0)"),
            std::string::npos);
  EXPECT_NE(errors("backend = \"lhs\"", "backend = \"lhs\"\nsamples = 4").find("'solver.designs' is also set here"),
            std::string::npos);
}

// A solver's `designs` was called `samples`, the name of the evaluators' Monte-Carlo
// setting: the old name still works, with a warning at its line, and the resolved study
// writes the new one.
TEST(Study, ASolversOldNameSamplesWorksWithAWarning) {
  const std::string sobol = Replace(kValid, "backend = \"nlopt:LN_COBYLA\"", "backend = \"sobol\"\nsamples = 16");
  const Study s = ParseStudy(sobol, "s.toml");
  EXPECT_EQ(s.solvers[0].designs, 16);
  ASSERT_EQ(s.warnings.size(), 1u);
  EXPECT_TRUE(std::regex_search(s.warnings[0], std::regex("^s\\.toml:32:1: \\[solver\\]: 'samples' is now 'designs'")))
      << s.warnings[0];
  const std::string resolved = SpecText(s.resolved);
  EXPECT_NE(resolved.find("designs = 16\n"), std::string::npos) << resolved;
  EXPECT_EQ(resolved.find("samples"), std::string::npos) << resolved;
  EXPECT_TRUE(ParseStudy(resolved, "r.toml").warnings.empty());
  ExpectError(Replace(sobol, "samples = 16", "samples = 16\ndesigns = 16"), 32, {"'samples' is the old name of 'designs'"});
  // In [sweep.solver] too.
  const std::vector<Study> swept = ParseStudies(
      Replace(Replace(kValid, "backend = \"nlopt:LN_COBYLA\"", "backend = \"lhs\""), "[objective]",
              "[sweep.solver]\nsamples = [4, 8]\n\n[objective]"),
      "s.toml");
  ASSERT_EQ(swept.size(), 2u);
  EXPECT_EQ(swept[1].name, "t.solver.designs-8");
  EXPECT_EQ(swept[1].solvers[0].designs, 8);
  ASSERT_EQ(swept[1].warnings.size(), 1u);
  EXPECT_NE(swept[1].warnings[0].find("[sweep.solver]: 'samples' is now 'designs'"), std::string::npos);
}

// [sweep] expands one file into one study per combination of the swept values.
TEST(Study, SweepsExpandIntoStudies) {
  const std::string cable = R"([study]
name = "c"
[problem]
kind = "cable_robot.planar_rectangle"
a_mm = 1000.0
t_min_N = 10.0
t_max_N = 500.0
[sweep]
b_mm = [800.0, 1000.0]
f_mm = { from = 150.0, to = 250.0, step = 50.0 }
[[design]]
name = "e_mm"
lower = 50.0
upper = 150.0
[objective]
evaluator = "cable_geometry"
output = "footprint_m2"
sense = "minimize"
[solver]
backend = "nlopt:LN_COBYLA"
)";
  const std::vector<Study> studies = ParseStudies(cable, "s.toml");
  ASSERT_EQ(studies.size(), 6u);
  EXPECT_EQ(studies[0].name, "c.b_mm-800.f_mm-150");
  EXPECT_EQ(studies[2].name, "c.b_mm-800.f_mm-250");
  EXPECT_EQ(studies[5].name, "c.b_mm-1000.f_mm-250");
  const ProblemSpec& p = *studies[0].problem;
  EXPECT_DOUBLE_EQ(studies[4].parameters[p.IndexOf("b")], 1.0);
  EXPECT_DOUBLE_EQ(studies[4].parameters[p.IndexOf("f")], 0.2);
  // Each resolved study is a plain study: the values in [problem], no [sweep].
  EXPECT_FALSE(studies[4].resolved.sweep);
  EXPECT_EQ(FindEntry(studies[4].resolved.problem->values, "f_mm")->value.number, 200.0);
  EXPECT_EQ(studies[4].resolved.study->name->value, "c.b_mm-1000.f_mm-200");
  // One study only where one is expected: the error says how to run a sweep.
  try {
    ParseStudy(cable, "s.toml");
    FAIL();
  } catch (const StudyError& e) {
    EXPECT_NE(std::string(e.what()).find("makes 6 studies; run them with `rehabopt batch s.toml`"), std::string::npos)
        << e.what();
  }
  auto sweep_error = [&](const std::string& from, const std::string& to, int line,
                         std::initializer_list<std::string> parts) {
    try {
      ParseStudies(Replace(cable, from, to), "s.toml");
      ADD_FAILURE() << "no error for " << to;
    } catch (const StudyError& e) {
      ASSERT_GE(e.issues().size(), 1u);  // the first names the sweep; consequences may follow
      const std::string& m = e.issues()[0];
      if (line > 0) {
        EXPECT_EQ(m.rfind("s.toml:" + std::to_string(line) + ":", 0), 0u) << m;
      }
      for (const auto& part : parts) EXPECT_NE(m.find(part), std::string::npos) << "'" << part << "' not in: " << m;
    }
  };
  sweep_error("b_mm = [800.0, 1000.0]", "b_mm = []", 9, {"the list of values is empty"});
  sweep_error("b_mm = [800.0, 1000.0]", "b_mm = [800.0, \"x\"]", 9, {"must be a number"});
  sweep_error("b_mm = [800.0, 1000.0]", "b_mm = 800.0", 9, {"must be a list of values", "or a range"});
  sweep_error("step = 50.0", "step = 0.0", 10, {"step > 0"});
  sweep_error("step = 50.0 }", "step = 50.0, by = 1.0 }", 10, {"unknown key 'by'"});
  sweep_error("a_mm = 1000.0", "a_mm = 1000.0\nb_mm = 900.0", 0, {"'b_mm' is also set in [problem]"});
  // A swept value is checked like any [problem] value, and the message says which study.
  sweep_error("b_mm = [800.0, 1000.0]", "b_mm = [800.0, -5.0]", 9, {"'b_mm' = -5 is outside the range of b"});
  sweep_error("b_mm = [800.0, 1000.0]", "q_mm = [800.0]", 9,
              {"'q_mm' is neither a parameter of cable_robot.planar_rectangle nor a setting of an evaluator", "b_mm or b_m"});
  sweep_error("b_mm = [800.0, 1000.0]", "b_deg = [800.0]", 9, {"'b' is length", "b_mm or b_m"});
  // A bad sweep does not hide the file's other errors: they are all reported at once.
  try {
    ParseStudies(Replace(Replace(cable, "b_mm = [800.0, 1000.0]", "b_mm = [800.0, -5.0]"), "sense = \"minimize\"\n", ""),
                 "s.toml");
    ADD_FAILURE() << "no error";
  } catch (const StudyError& e) {
    ASSERT_EQ(e.issues().size(), 2u) << e.what();
    EXPECT_NE(e.issues()[0].find("'b_mm' = -5 is outside"), std::string::npos) << e.issues()[0];
    EXPECT_NE(e.issues()[1].find("missing key 'sense' in [objective]"), std::string::npos) << e.issues()[1];
  }
  // Errors of the study itself are said once, with the study they were found in.
  sweep_error("sense = \"minimize\"", "sense = \"least\"", 18, {"\"minimize\" or \"maximize\"", "(in study c.b_mm-800.f_mm-150)"});
}

}  // namespace
}  // namespace rehabopt

namespace rehabopt {
namespace {
using study_text::ExpectError;
using study_text::Replace;

const std::string kMonteCarlo = "[study]\nname = \"mc\"\n" + study_text::kArmProblem + R"([[design]]
name = "alpha_deg"
lower = 0.0
upper = 30.0
[objective]
evaluator = "compatibility"
output = "fraction"
sense = "maximize"
samples = 200000
[solver]
backend = "grid"
[verification]
samples_factor = 10
)";

// [verification] is read with its defaults written out, and refused where it cannot work:
// a factor out of 2..1000, samples beyond what a Monte-Carlo evaluator may draw, an unknown
// key, a study without a Monte-Carlo evaluator.
TEST(Study, VerificationIsCheckedAtItsLines) {
  const Study s = ParseStudy(kMonteCarlo, "s.toml");
  ASSERT_TRUE(s.verification);
  EXPECT_EQ(s.verification->samples_factor, 10);
  EXPECT_EQ(s.verification->seed_offset, 1);
  EXPECT_NE(SpecText(s.resolved).find("[verification]\nsamples_factor = 10\nseed_offset = 1\n"), std::string::npos)
      << SpecText(s.resolved);
  const Study check = VerificationStudy(s);
  EXPECT_EQ(check.evaluators[0].settings.at("samples")[0], 2e6);
  EXPECT_EQ(check.evaluators[0].settings.at("seed")[0], 2.0);
  ExpectError(Replace(kMonteCarlo, "samples_factor = 10", "samples_factor = 1"), 27, {"samples_factor", "2", "1000"});
  ExpectError(Replace(kMonteCarlo, "samples_factor = 10", "samples_factor = 1000"), 27,
              {"asks compatibility for 200000000 samples", "100000000"});
  // A bad setting of the Monte-Carlo evaluator is one error, at its line, not also "no Monte-Carlo evaluator".
  ExpectError(Replace(kMonteCarlo, "samples = 200000", "samples = 0"), 23, {"samples must be a whole number"});
  ExpectError(Replace(kMonteCarlo, "samples_factor = 10", "samples_factor = 10\nseeds = 2"), 28,
              {"unknown key 'seeds'"});
  const std::string gh = study_text::kGhGrid + "[verification]\n";
  ExpectError(gh, 24, {"no evaluator of this study is a Monte-Carlo one"});
}

// A choice setting (compatibility's hand_connection) takes one of its words, held as its
// index; the resolved study writes the word (the default's too); another word, a number, or
// a sweep over it is refused at its line, naming the words. So are wrist ranges beyond the
// anatomical limits.
TEST(Study, AChoiceSettingTakesOneOfItsWords) {
  const Study s = ParseStudy(kMonteCarlo, "s.toml");
  EXPECT_EQ(s.evaluators[0].settings.at("hand_connection"), std::vector<double>{1});
  EXPECT_NE(SpecText(s.resolved).find("hand_connection = \"handle\"\n"), std::string::npos) << SpecText(s.resolved);
  const std::string rigid = Replace(kMonteCarlo, "samples = 200000", "samples = 200000\nhand_connection = \"rigid\"");
  EXPECT_EQ(ParseStudy(rigid, "s.toml").evaluators[0].settings.at("hand_connection"), std::vector<double>{0});
  ExpectError(Replace(rigid, "\"rigid\"", "\"glued\""), 24,
              {"key 'hand_connection'", "must be one of \"rigid\", \"handle\""});
  ExpectError(Replace(rigid, "\"rigid\"", "0"), 24, {"must be one of \"rigid\", \"handle\""});
  ExpectError(kMonteCarlo + "[sweep]\nhand_connection = [0, 1]\n", 29, {"'hand_connection' is a choice"});
  // The forearm's and the wrist's ranges stay within Table 3's human limits.
  ExpectError(Replace(kMonteCarlo, "samples = 200000", "samples = 200000\nwrist_flexion_deg = [-80.0, 0.0]"), 24,
              {"wrist_flexion", "[-70, 85]", "-80"});
  ExpectError(Replace(kMonteCarlo, "samples = 200000", "samples = 200000\nforearm_rotation_deg = [20.0, -20.0]"), 24,
              {"forearm_rotation", "lower <= upper"});
}

// A body the design's own arm cannot carry (compatibility's clearance: the torso wider than
// the person's half-breadth) is refused at `check`, at the setting's line, from the
// evaluator's own CheckDesign at the design's start; a body that fits is accepted. An
// analysis's (follow_targets) is refused the same way, in a study with a design and in one
// that only runs the analysis.
TEST(Study, AClearanceTheDesignsArmCannotCarryIsRefusedAtItsLine) {
  const std::string on = Replace(kMonteCarlo, "samples = 200000", "samples = 200000\nclearance = \"on\"\ntorso_radius_mm = 250.0");
  ExpectError(on, 25, {"[objective]", "torso_radius = 250 mm", "half-width", "at the design's initial point"});
  const Study fits = ParseStudy(Replace(on, "250.0", "110.0"), "s.toml");
  EXPECT_EQ(fits.evaluators[0].settings.at("clearance"), std::vector<double>{1});
  const std::string analysis = "[[analysis]]\nkind = \"exoskeleton.follow_targets\"\ntrajectory_samples = 10\n"
                               "clearance = \"on\"\ntorso_radius_mm = 250.0\n";
  ExpectError(kMonteCarlo + analysis, 32, {"[[analysis]] #1", "torso_radius = 250 mm", "at the design's initial point"});
  const std::string alone = "[study]\nname = \"a\"\n" + study_text::kArmProblem + analysis;
  ExpectError(alone, static_cast<int>(std::count(alone.begin(), alone.end(), '\n')), {"[[analysis]] #1", "torso_radius = 250 mm"});
  EXPECT_EQ(ParseStudy(Replace(alone, "250.0", "110.0"), "s.toml").analyses.size(), 1u);
}

// A table setting (compatibility's targets_file) is read from its CSV beside the study in
// the units its header names, '#' lines skipped, written absolutely into the resolved study,
// and refused at its key naming file:line and column, or the file, when it cannot be used.
TEST(Study, TargetsFileIsReadFromItsCsv) {
  const auto dir = std::filesystem::temp_directory_path() / ("rehabopt_targets_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "t.csv") << "# two postures\nelbow_flexion_rad,elevation_deg,plane_of_elevation_deg,axial_rotation_deg\n"
                                  "0.5,90,45,0\n# a comment\n0,10,0,-20\n";
  std::ofstream(dir / "bad.csv") << "elbow_flexion_deg,elevation_deg,plane_of_elevation_deg,axial_rotation_deg\n30,190,0,0\n";
  std::ofstream(dir / "short.csv") << "elbow_flexion_deg,elevation_deg,axial_rotation_deg\n30,90,0\n";
  const std::string text = Replace(kMonteCarlo, "samples = 200000", "targets_file = \"t.csv\"");
  const Study s = ParseStudy(text, (dir / "s.toml").string());
  // Without their columns the forearm and the wrist are neutral.
  const std::vector<double> expected{-1, 45 * kDeg, 90 * kDeg, 0, 0.5, 0, 0, 0, -1, 0, 10 * kDeg, -20 * kDeg, 0, 0, 0, 0};
  const std::vector<double>& got = s.evaluators[0].settings.at("targets_file");
  ASSERT_EQ(got.size(), expected.size());
  for (std::size_t i = 0; i < got.size(); ++i) EXPECT_NEAR(got[i], expected[i], 1e-15) << i;
  EXPECT_EQ(FindEntry(s.resolved.objective.items[0].settings, "targets_file")->value.text, (dir / "t.csv").string());
  // A spreadsheet's UTF-8 byte-order mark before the first header cell (`path` here) leaves
  // that column read, not lost: two one-row paths of id 3 and 4.
  std::ofstream(dir / "bom.csv") << "\xEF\xBB\xBFpath,elbow_flexion_rad,elevation_deg,plane_of_elevation_deg,axial_rotation_deg\n"
                                    "3,0.5,90,45,0\n4,0,10,0,-20\n";
  const Study with_bom = ParseStudy(Replace(text, "t.csv", "bom.csv"), (dir / "s.toml").string());
  const std::vector<double>& bom = with_bom.evaluators[0].settings.at("targets_file");
  ASSERT_EQ(bom.size(), expected.size());
  EXPECT_EQ(bom[0], 3);
  EXPECT_EQ(bom[8], 4);
  for (std::size_t i = 1; i < 16; ++i) {
    if (i != 8) {
      EXPECT_NEAR(bom[i], expected[i], 1e-15) << i;
    }
  }
  // The forearm's and the wrist's columns, in any order and unit.
  std::ofstream(dir / "wrist.csv") << "elbow_flexion_deg,elevation_deg,plane_of_elevation_deg,axial_rotation_deg,"
                                      "wrist_deviation_deg,forearm_rotation_rad,wrist_flexion_deg\n30,90,0,0,-10,0.5,60\n";
  const std::vector<double> wrist =
      ParseStudy(Replace(text, "t.csv", "wrist.csv"), (dir / "s.toml").string()).evaluators[0].settings.at("targets_file");
  ASSERT_EQ(wrist.size(), 8u);
  EXPECT_NEAR(wrist[5], 0.5, 1e-15);
  EXPECT_NEAR(wrist[6], 60 * kDeg, 1e-15);
  EXPECT_NEAR(wrist[7], -10 * kDeg, 1e-15);
  std::ofstream(dir / "utf16.csv", std::ios::binary).write("\xFF\xFEp\0", 4);  // "p" in UTF-16LE
  // The error of the study `with` naming `file` instead of its own `own` file.
  auto error_of = [&](const std::string& with, const std::string& own, const std::string& file) {
    try {
      ParseStudy(Replace(with, own, file), (dir / "s.toml").string());
    } catch (const StudyError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  auto error = [&](const std::string& file) { return error_of(text, "t.csv", file); };
  EXPECT_NE(error("bad.csv").find("s.toml:23:16: targets_file: " + (dir / "bad.csv").string() +
                                  ":2: elevation_deg must be a finite number in [0, 180]"),
            std::string::npos)
      << error("bad.csv");
  EXPECT_NE(error("short.csv").find(":1: no column plane_of_elevation_deg or plane_of_elevation_rad"), std::string::npos)
      << error("short.csv");
  EXPECT_NE(error("missing.csv").find("missing.csv does not exist"), std::string::npos) << error("missing.csv");
  EXPECT_NE(error("utf16.csv").find("utf16.csv:1: UTF-16 text: save the file as UTF-8"), std::string::npos) << error("utf16.csv");
  EXPECT_NE(error("/dev/zero").find("/dev/zero is not a regular file"), std::string::npos) << error("/dev/zero");
  // A population with a negative length, or without a required column, is refused the same way.
  std::ofstream(dir / "people.csv") << "upper_arm_mm,forearm_mm\n300,220\n-290,210\n";
  std::ofstream(dir / "no_forearm.csv") << "upper_arm_mm\n300\n";
  const std::string people = Replace(kMonteCarlo, "samples = 200000", "population_file = \"people.csv\"");
  auto population_error = [&](const std::string& file) { return error_of(people, "people.csv", file); };
  EXPECT_NE(population_error("people.csv").find("people.csv:3: upper_arm_mm must be a finite number in [150, 500]"),
            std::string::npos)
      << population_error("people.csv");
  EXPECT_NE(population_error("no_forearm.csv").find(":1: no column forearm_mm or forearm_m"), std::string::npos)
      << population_error("no_forearm.csv");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace rehabopt
