#include "engine/study.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>

#include "engine/csv_table.hpp"
#include "engine/study_requirements.hpp"
#include "engine/study_builder.hpp"
#include "engine/study_sweep.hpp"
#include "solvers/sampling.hpp"

namespace rehabopt {

Study VerificationStudy(const Study& study) {
  Study check = study;
  if (!study.verification) return check;
  for (EvaluatorUse& use : check.evaluators) {
    if (!use.spec->monte_carlo) continue;
    use.settings["samples"][0] *= study.verification->samples_factor;
    use.settings["seed"][0] += static_cast<double>(study.verification->seed_offset);
    use.evaluator = use.spec->Make(use.settings, *study.problem);
  }
  return check;
}

bool IsFolderName(const std::string& name) {
  return !name.empty() && name.front() != '.' && name.size() <= static_cast<std::size_t>(StudyLimits::kNameLength) &&
         std::all_of(name.begin(), name.end(), [](char c) {
           return std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-' || c == '.';
         });
}

std::vector<double> GridAxisFor(const DesignVariable& d, const SolverRun& run) {
  if (!(d.upper > d.lower)) return {d.lower};
  return GridAxis(d.lower, d.upper, d.grid_step.value_or((d.upper - d.lower) / (run.grid_points - 1)));
}

std::string ParametersAt(const Study& study, std::span<const double> x, std::vector<double>& params) {
  params = study.parameters;
  for (std::size_t i = 0; i < study.design.size(); ++i) params[study.design[i].parameter] = x[i];
  return study.derived ? study.derived->Evaluate(params) : std::string();
}

StudyError::StudyError(std::vector<std::string> issues, int unavailable_backends)
    : std::runtime_error([&] {
        std::string all;
        for (const auto& i : issues) all += (all.empty() ? "" : "\n") + i;
        return all;
      }()),
      issues_(std::move(issues)),
      unavailable_backends_(unavailable_backends) {}

using namespace study_loading;

Eigen::MatrixXd ParsePointsCsv(std::string_view text, const std::vector<DesignVariable>& design,
                               const std::string& file_name) {
  std::vector<CsvColumn> columns;
  for (const DesignVariable& d : design) {
    columns.push_back({SplitUnitName(d.name).base, d.unit.quantity, d.lower, d.upper, std::nullopt});
  }
  const std::vector<double> values =
      ParseCsvTable(text, columns, static_cast<std::size_t>(StudyLimits::kEvaluations), file_name, "designs");
  const auto n = static_cast<Eigen::Index>(design.size());
  Eigen::MatrixXd points(static_cast<Eigen::Index>(values.size()) / n, n);
  for (Eigen::Index k = 0; k < points.rows(); ++k) {
    for (Eigen::Index i = 0; i < n; ++i) points(k, i) = values[static_cast<std::size_t>(k * n + i)];
  }
  return points;
}

std::vector<Study> ParseStudies(std::string_view text, const std::string& file_name) {
  if (text.size() > StudyLimits::kFileBytes) {
    throw StudyError({file_name + ": " + std::to_string(text.size()) + " bytes: a study file has at most " +
                      std::to_string(StudyLimits::kFileBytes) + " (docs/study-format.md, limits)"});
  }
  CheckTomlShape(text, file_name);
  Reader reader(file_name);
  std::optional<StudySpec> spec = ReadStudySpec(reader, text, file_name);
  if (!spec) throw StudyError(reader.issues());
  PutRequirements(reader, *spec);
  const std::vector<std::string> spec_issues = reader.issues();
  reader.issues().clear();
  const std::vector<SweepAxis> axes = ReadSweep(reader, *spec);
  if (!reader.issues().empty() || !spec_issues.empty()) {
    // Every error of the file at once: the [sweep]'s first, then the rest of the study's,
    // checked at valid values of the sweep.
    StudySpec probed = *spec;
    for (const SweepAxis& a : axes) {
      if (a.probe) PutSweptValue(probed, a, *a.probe);
    }
    std::vector<std::string> issues = reader.issues();
    issues.insert(issues.end(), spec_issues.begin(), spec_issues.end());
    Reader rest(file_name);
    Build(rest, probed, file_name);
    for (const auto& issue : rest.issues()) {
      if (std::find(issues.begin(), issues.end(), issue) == issues.end()) issues.push_back(issue);
    }
    throw StudyError(issues, rest.unavailable());
  }
  if (axes.empty()) {
    Study s = Build(reader, *spec, file_name);
    if (!reader.issues().empty()) throw StudyError(reader.issues(), reader.unavailable());
    return {std::move(s)};
  }
  // One study per combination, the last key varying fastest; each is the file with the
  // values put into its tables and named "<name>.<key>-<value>...".
  std::vector<Study> studies;
  std::vector<std::size_t> at(axes.size(), 0);
  std::set<std::string> seen;
  std::vector<std::string> issues;
  int unavailable = 0;
  const std::string base = spec->study && spec->study->name ? spec->study->name->value : "";
  for (bool more = true; more;) {
    StudySpec one = *spec;
    std::string suffix;
    for (std::size_t i = 0; i < axes.size(); ++i) {
      PutSweptValue(one, axes[i], axes[i].values[at[i]]);
      suffix += "." + axes[i].key + "-" + SweepName(axes[i].values[at[i]]);
    }
    if (!base.empty()) one.study->name->value = base + suffix;
    Reader r(file_name);
    Study s = Build(r, one, file_name);
    s.warnings.insert(s.warnings.begin(), reader.warnings().begin(), reader.warnings().end());  // the [sweep]'s own
    for (std::size_t i = 0; i < axes.size(); ++i) s.swept.push_back({axes[i].key, axes[i].values[at[i]], axes[i].whole});
    for (const auto& issue : r.issues()) {
      if (seen.insert(issue).second) issues.push_back(issue + " (in study " + base + suffix + ")");
    }
    unavailable = std::max(unavailable, r.unavailable());
    studies.push_back(std::move(s));
    more = false;
    for (std::size_t i = axes.size(); i-- > 0;) {
      if (++at[i] < axes[i].values.size()) {
        more = true;
        break;
      }
      at[i] = 0;
    }
  }
  if (!issues.empty()) throw StudyError(issues, unavailable);
  return studies;
}

std::vector<Study> LoadStudies(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw StudyError({path.string() + ": cannot open the study file (" +
                      (std::filesystem::exists(path, ec) ? "not a regular file" : "no such file") + ")"});
  }
  if (const auto size = std::filesystem::file_size(path, ec); !ec && size > StudyLimits::kFileBytes) {
    throw StudyError({path.string() + ": " + std::to_string(size) + " bytes: a study file has at most " +
                      std::to_string(StudyLimits::kFileBytes) + " (docs/study-format.md, limits)"});
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw StudyError({path.string() + ": cannot open the study file"});
  std::ostringstream text;
  text << in.rdbuf();
  return ParseStudies(text.str(), path.string());
}

namespace {
Study Single(std::vector<Study> studies, const std::string& file_name) {
  if (studies.size() != 1) {
    throw StudyError({file_name + ": its [sweep] makes " + std::to_string(studies.size()) +
                      " studies; run them with `rehabopt batch " + file_name + "`, or one with --sweep-point K"});
  }
  return std::move(studies.front());
}
}  // namespace

Study ParseStudy(std::string_view text, const std::string& file_name) {
  return Single(ParseStudies(text, file_name), file_name);
}

Study LoadStudy(const std::filesystem::path& path) { return Single(LoadStudies(path), path.string()); }

}  // namespace rehabopt
