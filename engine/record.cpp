#include "engine/record.hpp"

#include <charconv>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <map>
#include <set>
#include <sstream>

#include "engine/sqlite_statement.hpp"
#include "engine/study_problem.hpp"

namespace rehabopt {
namespace {

std::string Hex(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%a", v);
  return buf;
}

// 64-bit FNV-1a: a short, stable name for a long settings text.
std::string Fnv1a(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char c : text) {
    h ^= c;
    h *= 1099511628211ull;
  }
  char buf[20];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string Quoted(const std::string& identifier) {
  std::string q = "\"";
  for (char c : identifier) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

// A PointValue's numbers as one blob: objective, then each vector as its size and entries.
std::vector<double> Pack(const PointValue& v) {
  std::vector<double> b{v.objective};
  for (const std::vector<double>* part : {&v.constraints, &v.residuals, &v.outputs}) {
    b.push_back(static_cast<double>(part->size()));
    b.insert(b.end(), part->begin(), part->end());
  }
  return b;
}

bool Unpack(const double* b, std::size_t n, PointValue& v) {
  if (n < 1) return false;
  std::size_t at = 0;
  v.objective = b[at++];
  for (std::vector<double>* part : {&v.constraints, &v.residuals, &v.outputs}) {
    if (at >= n) return false;
    const auto size = static_cast<std::size_t>(b[at++]);
    if (at + size > n) return false;
    part->assign(b + at, b + at + size);
    at += size;
  }
  v.status = EvalStatus::Ok();
  return at == n;
}

// The columns both tables share, in study units: each design variable, each derived
// parameter, the objective and every metric (empty when the evaluation failed).
std::vector<std::string> ValueColumns(const Study& s) {
  std::vector<std::string> c;
  for (const auto& d : s.design) c.push_back(d.name);
  if (s.derived) {
    for (const auto& d : s.derived->derived()) {
      if (!d.by_default) c.push_back(d.key);
    }
  }
  c.push_back("objective:" + s.objective.label);
  for (const auto& m : s.metrics) c.push_back(m.label);
  return c;
}

// The shared value columns in study units: the design, the derived parameters, then (NaN
// when the evaluation failed) the objective and every metric.
std::vector<double> ColumnValues(const Study& s, const StudyProblem& p, std::span<const double> x, const PointValue& v) {
  std::vector<double> c;
  for (std::size_t i = 0; i < s.design.size(); ++i) c.push_back(FromSi(x[i], s.design[i].unit));
  if (s.derived) {
    std::vector<double> params;
    const bool derived_ok = ParametersAt(s, x, params).empty();
    for (const auto& d : s.derived->derived()) {
      if (!d.by_default) c.push_back(derived_ok ? FromSi(params[d.parameter], d.unit) : NAN);
    }
  }
  const bool ok = v.status.ok();
  c.push_back(ok ? FromSi(v.objective, s.objective.unit) : NAN);
  for (const Metric& m : s.metrics) c.push_back(ok ? FromSi(v.outputs[p.OutputIndex(m)], m.unit) : NAN);
  return c;
}

// Binds value columns from position `at` on; NaN is NULL (no value).
void BindColumns(sqlite3_stmt* st, int at, const std::vector<double>& columns) {
  for (double v : columns) {
    if (std::isnan(v)) {
      sqlite3_bind_null(st, at++);
    } else {
      sqlite3_bind_double(st, at++, v);
    }
  }
}

// The first line where two texts differ, both versions, for a message.
std::string FirstDifference(const std::string& now, const std::string& was) {
  std::istringstream a(now), b(was);
  std::string la, lb;
  for (int line = 1;; ++line) {
    const bool ha = static_cast<bool>(std::getline(a, la)), hb = static_cast<bool>(std::getline(b, lb));
    if (!ha && !hb) return "the same lines, other bytes";
    if (!ha || !hb || la != lb) {
      return "line " + std::to_string(line) + " is now \"" + (ha ? la : std::string("(end of file)")) +
             "\", the run wrote \"" + (hb ? lb : std::string("(end of file)")) + "\"";
    }
  }
}

// The study's input files as the record keeps them: "fingerprint path" lines, by path.
std::string InputFilesText(const std::vector<Study::InputFile>& inputs) {
  std::set<std::string> lines;
  for (const Study::InputFile& f : inputs) lines.insert(f.fingerprint + " " + f.path);
  std::string text;
  for (const std::string& l : lines) text += l + "\n";
  return text;
}

// "FILE" for the first input file whose line differs between two InputFilesText texts.
std::string ChangedInput(const std::string& was, const std::string& now) {
  const auto by_path = [](const std::string& text) {  // path -> fingerprint
    std::map<std::string, std::string> out;
    std::istringstream in(text);
    for (std::string line; std::getline(in, line);) {
      const auto space = line.find(' ');
      if (space != std::string::npos) out[line.substr(space + 1)] = line.substr(0, space);
    }
    return out;
  };
  const std::map<std::string, std::string> before = by_path(was), after = by_path(now);
  for (const auto& [path, fingerprint] : before) {
    const auto it = after.find(path);
    if (it == after.end()) return "the input file " + path + " (no longer read by the study)";
    if (it->second != fingerprint) return "the input file " + path;
  }
  for (const auto& [path, fingerprint] : after) {
    if (!before.count(path)) return "the input file " + path + " (not read by the run)";
  }
  return "an input file";
}

std::string Placeholders(std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n; ++i) s += i ? ",?" : "?";
  return s;
}

}  // namespace

std::string EvaluationSettingsKey(const Study& s) {
  std::ostringstream os;
  os << "problem " << s.problem->kind << '\n';
  for (std::size_t i = 0; i < s.parameters.size(); ++i) {
    bool design = false;
    for (const auto& d : s.design) design = design || d.parameter == static_cast<int>(i);
    os << "parameter " << s.problem->parameters[i].name << ' ' << (design ? "design" : Hex(s.parameters[i])) << '\n';
  }
  if (s.derived) {
    for (const auto& d : s.derived->derived()) {
      if (!d.by_default) os << "derived " << d.key << " = " << d.expression << '\n';
    }
  }
  for (const auto& d : s.design) os << "design " << d.name << '\n';
  for (const EvaluatorUse& e : s.evaluators) {
    os << "evaluator " << e.spec->name;
    for (const auto& [name, values] : e.settings) {
      os << ' ' << name << '=';
      for (double v : values) os << Hex(v) << ',';
    }
    os << '\n';
  }
  os << "objective " << s.objective.label << '\n';
  for (const auto& r : s.residuals) os << "residual " << r.metric.label << ' ' << Hex(r.target) << ' ' << Hex(r.scale) << '\n';
  for (const auto& c : s.constraints) os << "constraint " << c.metric.label << '\n';
  for (const auto& m : s.metrics) os << "metric " << m.label << '\n';
  return Fnv1a(os.str());
}

EvaluationRecord::EvaluationRecord(const std::filesystem::path& dir, const Study& study,
                                   const std::string& resolved_text, bool resume)
    : study_(study), file_(dir / kFileName), key_(EvaluationSettingsKey(study)) {
  for (const EvaluatorUse& e : study.evaluators) {
    // A Monte-Carlo evaluator declares it, with the settings of MonteCarloSettings.
    if (e.spec->monte_carlo && mc_samples_ < 0) {
      mc_samples_ = static_cast<std::int64_t>(e.settings.at("samples").at(0));
      mc_seed_ = static_cast<std::int64_t>(e.settings.at("seed").at(0));
    }
  }
  std::error_code ec;
  if (resume && !std::filesystem::exists(file_, ec)) {
    throw RecordError(file_.string() + ": no record to resume from (was the run started by this version?)");
  }
  if (resume && std::filesystem::file_size(file_, ec) == 0) {
    throw RecordError(file_.string() + ": the record is empty (0 bytes), not a record of the run: it cannot be resumed");
  }
  const int flags = SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX | (resume ? 0 : SQLITE_OPEN_CREATE);
  if (sqlite3_open_v2(file_.c_str(), &db_, flags, nullptr) != SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
    const int os_error = db_ ? sqlite3_system_errno(db_) : 0;
    sqlite3_close(db_);
    throw WriteError(file_.string() + ": cannot open the record: " + why +
                     (os_error ? std::string(" (") + std::strerror(os_error) + ")" : std::string()));
  }
  try {
    sqlite3_busy_timeout(db_, 5000);
    if (resume) CheckResumable(resolved_text);
    Exec("PRAGMA journal_mode=WAL");
    // Each transaction reaches the operating system before the next evaluation: a killed
    // process loses nothing; only a power cut can drop the last ones (WAL keeps the file intact).
    Exec("PRAGMA synchronous=NORMAL");
    // The value columns, once: their declarations, their names for the insert, their count.
    const std::vector<std::string> columns = ValueColumns(study);
    num_values_ = static_cast<int>(columns.size());
    std::string values, names;
    for (const auto& c : columns) values += ", " + Quoted(c) + " REAL", names += ", " + Quoted(c);
    Exec("CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)");
    Exec("CREATE TABLE IF NOT EXISTS evaluations (id INTEGER PRIMARY KEY, run INTEGER NOT NULL, settings_key TEXT "
         "NOT NULL, status TEXT NOT NULL, message TEXT NOT NULL, wall_time_s REAL NOT NULL, mc_seed INTEGER, "
         "mc_samples INTEGER, gradient INTEGER NOT NULL, x BLOB NOT NULL, value BLOB, jacobian BLOB" + values + ")");
    Exec("CREATE TABLE IF NOT EXISTS history (run INTEGER NOT NULL, backend TEXT NOT NULL, \"index\" INTEGER NOT "
         "NULL, start INTEGER, finite_difference_probe INTEGER NOT NULL, status TEXT NOT NULL, message TEXT NOT NULL, "
         "attempts INTEGER NOT NULL, wall_time_s REAL NOT NULL" + values +
         ", feasible INTEGER NOT NULL, violation REAL, PRIMARY KEY (run, \"index\"))");
    if (resume) {
      // The history is replayed from the start; the evaluations serve it.
      Exec("DELETE FROM history");
      LoadPrevious();
    } else {
      Statement meta(db_, "INSERT INTO meta VALUES (?, ?)");
      for (const auto& [k, v] : {std::pair<std::string, std::string>{"schema_version", std::to_string(kSchemaVersion)},
                                 {"study_resolved_toml", resolved_text},
                                 {"input_files", InputFilesText(study.inputs)}}) {
        sqlite3_reset(meta.get());
        sqlite3_bind_text(meta.get(), 1, k.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(meta.get(), 2, v.c_str(), -1, SQLITE_TRANSIENT);
        errno = 0;
        if (sqlite3_step(meta.get()) != SQLITE_DONE) Fail("cannot write the record's header", errno);
      }
    }
    const auto nv = columns.size();
    insert_evaluation_ = Statement(db_, "INSERT INTO evaluations (run, settings_key, status, message, wall_time_s, "
                                        "mc_seed, mc_samples, gradient, x, value, jacobian" + names + ") VALUES (" +
                                            Placeholders(11 + nv) + ")")
                             .release();
    insert_history_ = Statement(db_, "INSERT OR REPLACE INTO history VALUES (" + Placeholders(9 + nv + 2) + ")").release();
  } catch (...) {
    sqlite3_finalize(insert_evaluation_);
    sqlite3_close(db_);
    throw;
  }
}

// A record of this version (a SQLite file with its header) whose run had this resolved study.
void EvaluationRecord::CheckResumable(const std::string& resolved_text) {
  sqlite3_stmt* q = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT key, value FROM meta", -1, &q, nullptr) != SQLITE_OK) {
    const std::string why = sqlite3_errmsg(db_);
    sqlite3_finalize(q);
    if (why.starts_with("no such table")) {
      throw RecordError(file_.string() + ": written by an older version of rehabopt (no record header): start a new run");
    }
    throw RecordError(file_.string() + ": not a record of a rehabopt run (" + why + "): it cannot be resumed");
  }
  std::map<std::string, std::string> meta;
  int rc;
  while ((rc = sqlite3_step(q)) == SQLITE_ROW) {
    meta[reinterpret_cast<const char*>(sqlite3_column_text(q, 0))] = reinterpret_cast<const char*>(sqlite3_column_text(q, 1));
  }
  const std::string why = sqlite3_errmsg(db_);
  sqlite3_finalize(q);
  if (rc != SQLITE_DONE) throw RecordError(file_.string() + ": the record is damaged (" + why + "): it cannot be resumed");
  if (meta["schema_version"] != std::to_string(kSchemaVersion)) {
    throw RecordError(file_.string() + ": written by another version of rehabopt (record schema '" +
                      meta["schema_version"] + "', this version writes " + std::to_string(kSchemaVersion) +
                      "): start a new run");
  }
  if (meta["study_resolved_toml"] != resolved_text) {
    throw RecordError((file_.parent_path() / "study.resolved.toml").string() +
                      " was changed after the run started (" + FirstDifference(resolved_text, meta["study_resolved_toml"]) +
                      "): restore it, or start a new run from a study file");
  }
  // The files the study reads, as they are now (read again when the resolved study was
  // loaded), against what the run read (records of versions before 0.1's input check have none).
  if (const auto recorded = meta.find("input_files"); recorded != meta.end()) {
    const std::string now = InputFilesText(study_.inputs);
    if (recorded->second != now) {
      throw RecordError(ChangedInput(recorded->second, now) +
                        " changed after the run started: its evaluations would not be those of this run; restore "
                        "the file, or start a new run from the study file");
    }
  }
}

void EvaluationRecord::LoadPrevious() {
  Statement q(db_, "SELECT gradient, status, message, x, value, jacobian FROM evaluations WHERE settings_key = ? "
                   "ORDER BY id");
  sqlite3_bind_text(q.get(), 1, key_.c_str(), -1, SQLITE_TRANSIENT);
  const int xn = static_cast<int>(study_.design.size() * sizeof(double));
  int rc;
  while ((rc = sqlite3_step(q.get())) == SQLITE_ROW) {
    if (sqlite3_column_bytes(q.get(), 3) != xn) continue;
    Previous p;
    p.gradient = sqlite3_column_int(q.get(), 0) != 0;
    const std::string status = reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 1));
    if (status == "ok") {
      const auto* v = static_cast<const double*>(sqlite3_column_blob(q.get(), 4));
      const auto vn = static_cast<std::size_t>(sqlite3_column_bytes(q.get(), 4)) / sizeof(double);
      if (!v || !Unpack(v, vn, p.value)) continue;
      if (p.gradient) {
        const auto* j = static_cast<const double*>(sqlite3_column_blob(q.get(), 5));
        const auto jn = static_cast<std::size_t>(sqlite3_column_bytes(q.get(), 5)) / sizeof(double);
        if (!j) continue;
        p.jacobian.assign(j, j + jn);
      }
    } else {
      p.value.status = EvalStatus::Failure(reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 2)));
    }
    const auto* x = static_cast<const char*>(sqlite3_column_blob(q.get(), 3));
    previous_[std::string(x, static_cast<std::size_t>(xn))].push_back(std::move(p));
  }
  if (rc != SQLITE_DONE) throw RecordError(file_.string() + ": the record is damaged (" + sqlite3_errmsg(db_) + ")");
}

EvaluationRecord::~EvaluationRecord() {
  try {
    Flush();
  } catch (...) {  // a destructor must not throw; Flush at the end of a run reports errors
  }
  sqlite3_finalize(insert_evaluation_);
  sqlite3_finalize(insert_history_);
  sqlite3_close(db_);
}

std::string EvaluationRecord::Reason(int errno_after) const {
  // SQLite does not always keep the system error of a failed write (ulimit -f: EFBIG); errno
  // right after the call has it then.
  int os_error = sqlite3_system_errno(db_);
  if (os_error == 0 && (sqlite3_extended_errcode(db_) & 0xff) == SQLITE_IOERR) os_error = errno_after;
  return sqlite3_errmsg(db_) + (os_error ? std::string(" (") + std::strerror(os_error) + ")" : std::string());
}

void EvaluationRecord::Fail(const std::string& what, int errno_after) const {
  throw WriteError(file_.string() + ": " + what + ": " + Reason(errno_after));
}

void EvaluationRecord::Exec(const std::string& sql) {
  char* error = nullptr;
  errno = 0;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
    const int e = errno;
    sqlite3_free(error);
    Fail("cannot write the record (" + sql.substr(0, sql.find(' ', 7)) + ")", e);
  }
}

int EvaluationRecord::cached() const {
  std::lock_guard lock(mutex_);
  int n = 0;
  for (const auto& [x, rows] : previous_) n += static_cast<int>(rows.size());
  return n;
}

bool EvaluationRecord::TakePrevious(std::span<const double> x, bool gradient, Previous& out) const {
  const auto it = previous_.find(DesignKey(x));
  if (it == previous_.end() || it->second.front().gradient != gradient) return false;
  out = std::move(it->second.front());
  it->second.pop_front();
  if (it->second.empty()) previous_.erase(it);
  if (out.value.status.ok()) values_.emplace(DesignKey(x), out.value);
  served_.fetch_add(1);
  return true;
}

bool EvaluationRecord::Find(std::span<const double> x, PointValue& value) const {
  std::lock_guard lock(mutex_);
  if (const auto it = values_.find(DesignKey(x)); it != values_.end()) {
    value = it->second;
    served_.fetch_add(1);
    return true;
  }
  Previous p;
  if (!TakePrevious(x, false, p)) return false;
  value = std::move(p.value);
  return true;
}

bool EvaluationRecord::Has(std::span<const double> x) const {
  std::lock_guard lock(mutex_);
  const std::string key = DesignKey(x);
  if (values_.count(key)) return true;
  const auto it = previous_.find(key);
  return it != previous_.end() && !it->second.front().gradient;
}

bool EvaluationRecord::FindWithJacobian(std::span<const double> x, PointValue& value, Eigen::MatrixXd& jacobian) const {
  std::lock_guard lock(mutex_);
  Previous p;
  if (!TakePrevious(x, true, p)) return false;
  value = std::move(p.value);
  const auto cols = static_cast<Eigen::Index>(x.size());
  jacobian = Eigen::Map<const Eigen::MatrixXd>(p.jacobian.data(), cols ? static_cast<Eigen::Index>(p.jacobian.size()) / cols : 0, cols);
  return true;
}

void EvaluationRecord::Store(const StudyProblem& problem, std::span<const double> x, const PointValue& value,
                             double wall_seconds, const Eigen::MatrixXd* jacobian) {
  const std::vector<double> columns = ColumnValues(study_, problem, x, value);
  std::lock_guard lock(mutex_);
  sqlite3_stmt* st = insert_evaluation_;
  sqlite3_reset(st);
  sqlite3_clear_bindings(st);
  const bool ok = value.status.ok();
  sqlite3_bind_int(st, 1, run_.load());
  sqlite3_bind_text(st, 2, key_.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 3, ok ? "ok" : "failed", -1, SQLITE_STATIC);
  sqlite3_bind_text(st, 4, value.status.message.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_double(st, 5, wall_seconds);
  if (mc_samples_ >= 0) {
    sqlite3_bind_int64(st, 6, mc_seed_);
    sqlite3_bind_int64(st, 7, mc_samples_);
  }
  sqlite3_bind_int(st, 8, jacobian ? 1 : 0);
  sqlite3_bind_blob(st, 9, x.data(), static_cast<int>(x.size() * sizeof(double)), SQLITE_TRANSIENT);
  const std::vector<double> packed = ok ? Pack(value) : std::vector<double>{};
  if (ok) sqlite3_bind_blob(st, 10, packed.data(), static_cast<int>(packed.size() * sizeof(double)), SQLITE_TRANSIENT);
  if (ok && jacobian) {
    sqlite3_bind_blob(st, 11, jacobian->data(), static_cast<int>(jacobian->size() * sizeof(double)), SQLITE_TRANSIENT);
  }
  BindColumns(st, 12, columns);
  errno = 0;
  if (sqlite3_step(st) != SQLITE_DONE) Fail("cannot store an evaluation", errno);
  if (ok) values_.emplace(DesignKey(x), value);
  computed_.fetch_add(1);
}

void EvaluationRecord::Append(int run, const std::string& backend, const Evaluation& e, const StudyProblem& problem) {
  std::vector<double> columns = ColumnValues(study_, problem, e.x, e.value);
  std::lock_guard lock(mutex_);
  pending_.push_back({run, backend, e, std::move(columns)});
  if (pending_.size() >= 512 || std::chrono::steady_clock::now() - last_flush_ > std::chrono::milliseconds(200)) {
    FlushLocked();
  }
}

void EvaluationRecord::Flush() {
  std::lock_guard lock(mutex_);
  FlushLocked();
}

void EvaluationRecord::FlushLocked() {
  last_flush_ = std::chrono::steady_clock::now();
  if (pending_.empty()) return;
  Exec("BEGIN");
  for (const PendingEntry& p : pending_) {
    const Evaluation& e = p.evaluation;
    sqlite3_stmt* st = insert_history_;
    sqlite3_reset(st);
    sqlite3_clear_bindings(st);
    sqlite3_bind_int(st, 1, p.run);
    sqlite3_bind_text(st, 2, p.backend.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int(st, 3, e.index);
    if (e.start >= 0) sqlite3_bind_int(st, 4, e.start);
    sqlite3_bind_int(st, 5, e.for_gradient ? 1 : 0);
    sqlite3_bind_text(st, 6, e.value.status.ok() ? "ok" : "failed", -1, SQLITE_STATIC);
    sqlite3_bind_text(st, 7, e.value.status.message.c_str(), -1, SQLITE_TRANSIENT);
    sqlite3_bind_int(st, 8, e.attempts);
    sqlite3_bind_double(st, 9, e.wall_seconds);
    BindColumns(st, 10, p.columns);
    const int at = 10 + num_values_;
    sqlite3_bind_int(st, at, e.feasible ? 1 : 0);
    if (e.value.status.ok()) sqlite3_bind_double(st, at + 1, e.violation);
    errno = 0;
    if (sqlite3_step(st) != SQLITE_DONE) {
      const std::string why = Reason(errno);
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
      pending_.clear();  // the history is derived: a resumed run writes it again
      throw WriteError(file_.string() + ": cannot store the history: " + why);
    }
  }
  Exec("COMMIT");
  pending_.clear();
}

}  // namespace rehabopt
