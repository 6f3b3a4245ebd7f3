#include "engine/record.hpp"

#include <charconv>
#include <cmath>
#include <cstring>
#include <sstream>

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

std::string KeyOf(std::span<const double> x) {
  return std::string(reinterpret_cast<const char*>(x.data()), x.size() * sizeof(double));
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

// The columns both tables share, in study units: each design variable, the objective and
// every metric (empty when the evaluation failed).
std::vector<std::string> ValueColumns(const Study& s) {
  std::vector<std::string> c;
  for (const auto& d : s.design) c.push_back(d.name);
  c.push_back("objective:" + s.objective.label);
  for (const auto& m : s.metrics) c.push_back(m.label);
  return c;
}

class Statement {
 public:
  Statement(sqlite3* db, const std::string& sql) {
    if (sqlite3_prepare_v2(db, sql.c_str(), -1, &stmt_, nullptr) != SQLITE_OK) {
      throw RecordError(std::string("record: ") + sqlite3_errmsg(db) + " in: " + sql);
    }
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;
  sqlite3_stmt* get() const { return stmt_; }
  sqlite3_stmt* release() {
    sqlite3_stmt* s = stmt_;
    stmt_ = nullptr;
    return s;
  }

 private:
  sqlite3_stmt* stmt_ = nullptr;
};

// Binds the shared value columns from position `at` on.
void BindValues(sqlite3_stmt* st, int at, const Study& s, const StudyProblem& p, std::span<const double> x,
                const PointValue& v) {
  for (std::size_t i = 0; i < s.design.size(); ++i) sqlite3_bind_double(st, at++, x[i] / s.design[i].unit.to_si);
  const bool ok = v.status.ok();
  if (ok) {
    sqlite3_bind_double(st, at, v.objective / s.objective.unit.to_si);
  } else {
    sqlite3_bind_null(st, at);
  }
  ++at;
  for (const Metric& m : s.metrics) {
    if (ok) {
      sqlite3_bind_double(st, at, v.outputs[p.OutputIndex(m)] / m.unit.to_si);
    } else {
      sqlite3_bind_null(st, at);
    }
    ++at;
  }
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

EvaluationRecord::EvaluationRecord(const std::filesystem::path& dir, const Study& study, bool resume)
    : study_(study), key_(EvaluationSettingsKey(study)) {
  for (const EvaluatorUse& e : study.evaluators) {
    const auto samples = e.settings.find("samples"), seed = e.settings.find("seed");
    if (samples != e.settings.end() && seed != e.settings.end() && mc_samples_ < 0) {
      mc_samples_ = static_cast<std::int64_t>(samples->second.at(0));
      mc_seed_ = static_cast<std::int64_t>(seed->second.at(0));
    }
  }
  const std::filesystem::path file = dir / kFileName;
  if (resume && !std::filesystem::exists(file)) {
    throw RecordError(file.string() + ": no record to resume from (was the run started by this version?)");
  }
  if (sqlite3_open_v2(file.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr) !=
      SQLITE_OK) {
    const std::string why = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    throw RecordError(file.string() + ": cannot open the record: " + why);
  }
  try {
    sqlite3_busy_timeout(db_, 5000);
    Exec("PRAGMA journal_mode=WAL");
    // Each transaction reaches the operating system before the next evaluation: a killed
    // process loses nothing; only a power cut can drop the last ones (WAL keeps the file intact).
    Exec("PRAGMA synchronous=NORMAL");
    // The value columns, once: their declarations, their names for the insert, their count.
    const std::vector<std::string> columns = ValueColumns(study);
    num_values_ = static_cast<int>(columns.size());
    std::string values, names;
    for (const auto& c : columns) values += ", " + Quoted(c) + " REAL", names += ", " + Quoted(c);
    Exec("CREATE TABLE IF NOT EXISTS evaluations (id INTEGER PRIMARY KEY, run INTEGER NOT NULL, settings_key TEXT "
         "NOT NULL, status TEXT NOT NULL, message TEXT NOT NULL, wall_time_s REAL NOT NULL, mc_seed INTEGER, "
         "mc_samples INTEGER, x BLOB NOT NULL, value BLOB" + values + ")");
    Exec("CREATE TABLE IF NOT EXISTS history (run INTEGER NOT NULL, backend TEXT NOT NULL, \"index\" INTEGER NOT "
         "NULL, start INTEGER, finite_difference_probe INTEGER NOT NULL, status TEXT NOT NULL, message TEXT NOT NULL, "
         "attempts INTEGER NOT NULL, wall_time_s REAL NOT NULL" + values +
         ", feasible INTEGER NOT NULL, violation REAL, PRIMARY KEY (run, \"index\"))");
    if (resume) {
      // The history is replayed from the start; the evaluations serve it.
      Exec("DELETE FROM history");
      Statement q(db_, "SELECT x, value FROM evaluations WHERE settings_key = ? AND status = 'ok'");
      sqlite3_bind_text(q.get(), 1, key_.c_str(), -1, SQLITE_TRANSIENT);
      while (sqlite3_step(q.get()) == SQLITE_ROW) {
        const auto* x = static_cast<const char*>(sqlite3_column_blob(q.get(), 0));
        const int xn = sqlite3_column_bytes(q.get(), 0);
        const auto* v = static_cast<const double*>(sqlite3_column_blob(q.get(), 1));
        const auto vn = static_cast<std::size_t>(sqlite3_column_bytes(q.get(), 1)) / sizeof(double);
        PointValue pv;
        if (xn != static_cast<int>(study.design.size() * sizeof(double)) || !v || !Unpack(v, vn, pv)) continue;
        cache_.emplace(std::string(x, static_cast<std::size_t>(xn)), std::move(pv));
      }
    }
    const auto nv = columns.size();
    insert_evaluation_ = Statement(db_, "INSERT INTO evaluations (run, settings_key, status, message, wall_time_s, "
                                        "mc_seed, mc_samples, x, value" + names + ") VALUES (" + Placeholders(9 + nv) + ")")
                             .release();
    insert_history_ = Statement(db_, "INSERT OR REPLACE INTO history VALUES (" + Placeholders(9 + nv + 2) + ")").release();
  } catch (...) {
    sqlite3_finalize(insert_evaluation_);
    sqlite3_close(db_);
    throw;
  }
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

void EvaluationRecord::Exec(const std::string& sql) {
  char* error = nullptr;
  if (sqlite3_exec(db_, sql.c_str(), nullptr, nullptr, &error) != SQLITE_OK) {
    const std::string why = error ? error : "unknown error";
    sqlite3_free(error);
    throw RecordError("record: " + why + " in: " + sql);
  }
}

bool EvaluationRecord::Find(std::span<const double> x, PointValue& value) const {
  std::lock_guard lock(mutex_);
  const auto it = cache_.find(KeyOf(x));
  if (it == cache_.end()) return false;
  value = it->second;
  served_.fetch_add(1);
  return true;
}

void EvaluationRecord::Store(const StudyProblem& problem, std::span<const double> x, const PointValue& value,
                             double wall_seconds) {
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
  sqlite3_bind_blob(st, 8, x.data(), static_cast<int>(x.size() * sizeof(double)), SQLITE_TRANSIENT);
  const std::vector<double> packed = ok ? Pack(value) : std::vector<double>{};
  if (ok) sqlite3_bind_blob(st, 9, packed.data(), static_cast<int>(packed.size() * sizeof(double)), SQLITE_TRANSIENT);
  BindValues(st, 10, study_, problem, x, value);
  if (sqlite3_step(st) != SQLITE_DONE) throw RecordError(std::string("record: cannot store an evaluation: ") + sqlite3_errmsg(db_));
  if (ok) cache_.emplace(KeyOf(x), value);
  computed_.fetch_add(1);
}

void EvaluationRecord::Append(int run, const std::string& backend, const Evaluation& e, const StudyProblem& problem) {
  std::lock_guard lock(mutex_);
  pending_.push_back({run, backend, e, &problem});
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
    BindValues(st, 10, study_, *p.problem, e.x, e.value);
    const int at = 10 + num_values_;
    sqlite3_bind_int(st, at, e.feasible ? 1 : 0);
    if (e.value.status.ok()) sqlite3_bind_double(st, at + 1, e.violation);
    if (sqlite3_step(st) != SQLITE_DONE) {
      const std::string why = sqlite3_errmsg(db_);
      sqlite3_exec(db_, "ROLLBACK", nullptr, nullptr, nullptr);
      throw RecordError("record: cannot store the history: " + why);
    }
  }
  Exec("COMMIT");
  pending_.clear();
}

RecordTable ReadRecord(const std::filesystem::path& results_dir, const std::string& table) {
  if (table != "history" && table != "evaluations") {
    throw RecordError("record table must be \"history\" or \"evaluations\", got \"" + table + "\"");
  }
  const std::filesystem::path file = results_dir / EvaluationRecord::kFileName;
  if (!std::filesystem::exists(file)) throw RecordError(file.string() + ": no record here (not a results folder?)");
  sqlite3* db = nullptr;
  if (sqlite3_open_v2(file.c_str(), &db, SQLITE_OPEN_READONLY, nullptr) != SQLITE_OK) {
    const std::string why = db ? sqlite3_errmsg(db) : "out of memory";
    sqlite3_close(db);
    throw RecordError(file.string() + ": cannot open: " + why);
  }
  RecordTable t;
  try {
    Statement q(db, table == "history" ? "SELECT * FROM history ORDER BY run, \"index\""
                                       : "SELECT * FROM evaluations ORDER BY id");
    const int n = sqlite3_column_count(q.get());
    std::vector<int> shown;  // the blobs (exact SI copies for the cache) are not for tables
    for (int i = 0; i < n; ++i) {
      const std::string name = sqlite3_column_name(q.get(), i);
      if (name == "x" || name == "value") continue;
      shown.push_back(i);
      t.columns.push_back(name);
    }
    int rc;
    while ((rc = sqlite3_step(q.get())) == SQLITE_ROW) {
      std::vector<nlohmann::json> row;
      for (int i : shown) {
        switch (sqlite3_column_type(q.get(), i)) {
          case SQLITE_INTEGER: row.emplace_back(sqlite3_column_int64(q.get(), i)); break;
          case SQLITE_FLOAT: row.emplace_back(sqlite3_column_double(q.get(), i)); break;
          case SQLITE_TEXT: row.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(q.get(), i))); break;
          default: row.emplace_back(nullptr);
        }
      }
      t.rows.push_back(std::move(row));
    }
    if (rc != SQLITE_DONE) throw RecordError(file.string() + ": " + sqlite3_errmsg(db));
  } catch (...) {
    sqlite3_close(db);
    throw;
  }
  sqlite3_close(db);
  return t;
}

namespace {
std::string CsvCell(const std::string& s);
std::string CsvCell(const nlohmann::json& v) {
  if (v.is_null()) return "";
  if (v.is_number_float()) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v.get<double>());  // shortest exact form
    return std::string(buf, r.ptr);
  }
  if (v.is_number()) return v.dump();
  return CsvCell(v.get<std::string>());
}

std::string CsvCell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}
}  // namespace

std::string RecordCsv(const RecordTable& t) {
  std::string out;
  auto line = [&](const auto& cells) {
    for (std::size_t i = 0; i < cells.size(); ++i) {
      if (i) out += ',';
      out += CsvCell(cells[i]);
    }
    out += '\n';
  };
  line(t.columns);
  for (const auto& row : t.rows) line(row);
  return out;
}

nlohmann::json RecordJson(const RecordTable& t) {
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& row : t.rows) {
    nlohmann::json r = nlohmann::json::object();
    for (std::size_t i = 0; i < row.size(); ++i) r[t.columns[i]] = row[i];
    rows.push_back(std::move(r));
  }
  return rows;
}

}  // namespace rehabopt
