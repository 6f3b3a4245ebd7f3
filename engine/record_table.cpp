// Reading a results folder's record: as a table in memory (thinned for plots), or streamed
// row by row as CSV or JSON in bounded memory (`rehabopt export`, evaluations.csv).
#include <sys/stat.h>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <optional>

#include "engine/record.hpp"
#include "engine/sqlite_statement.hpp"

namespace rehabopt {
namespace {

// `path` as an SQLite URI file name: '%', '?' and '#' escaped.
std::string UriPath(const std::string& path) {
  std::string out;
  for (const char c : path) {
    if (c == '%' || c == '?' || c == '#') {
      char buf[4];
      std::snprintf(buf, sizeof buf, "%%%02x", static_cast<unsigned char>(c));
      out += buf;
    } else {
      out += c;
    }
  }
  return out;
}

class ReadOnlyRecord {
 public:
  explicit ReadOnlyRecord(const std::filesystem::path& results_dir)
      : file_(results_dir / EvaluationRecord::kFileName) {
    // Only a regular file: SQLite would wait forever on a FIFO.
    struct stat st {};
    if (::stat(file_.c_str(), &st) != 0) {
      throw RecordError(file_.string() + ": no record here (not a results folder?)");
    }
    if (!S_ISREG(st.st_mode)) throw RecordError(file_.string() + ": not a regular file, so not a record");
    if (Open(file_.string(), SQLITE_OPEN_READONLY)) return;
    // A finished record on a read-only mount: SQLite cannot make the WAL's shared-memory
    // file beside it. With no WAL left (a run that ended closes it), the file is the whole
    // record and does not change: open it as immutable.
    const std::string failed = sqlite3_errmsg(db_);
    sqlite3_close(db_);
    db_ = nullptr;
    std::error_code ec;
    const auto wal = std::filesystem::path(file_.string() + "-wal");
    if ((!std::filesystem::exists(wal, ec) || std::filesystem::file_size(wal, ec) == 0) &&
        Open("file:" + UriPath(file_.string()) + "?immutable=1", SQLITE_OPEN_READONLY | SQLITE_OPEN_URI)) {
      return;
    }
    sqlite3_close(db_);
    db_ = nullptr;
    throw RecordError(file_.string() + ": cannot open: " + failed);
  }
  ~ReadOnlyRecord() { sqlite3_close(db_); }
  ReadOnlyRecord(const ReadOnlyRecord&) = delete;
  ReadOnlyRecord& operator=(const ReadOnlyRecord&) = delete;

  sqlite3* db() const { return db_; }
  const std::filesystem::path& file() const { return file_; }
  std::int64_t CountRows(const std::string& table) const {
    Statement q(db_, "SELECT count(*) FROM " + table);
    if (sqlite3_step(q.get()) != SQLITE_ROW) throw RecordError(file_.string() + ": " + sqlite3_errmsg(db_));
    return sqlite3_column_int64(q.get(), 0);
  }

 private:
  // Opened and read once (a read-only mount fails at the first read, not at the open).
  bool Open(const std::string& name, int flags) {
    if (sqlite3_open_v2(name.c_str(), &db_, flags, nullptr) != SQLITE_OK) return false;
    return sqlite3_exec(db_, "SELECT count(*) FROM sqlite_master", nullptr, nullptr, nullptr) == SQLITE_OK;
  }
  std::filesystem::path file_;
  sqlite3* db_ = nullptr;
};

void CheckTable(const std::string& table) {
  if (table != "history" && table != "evaluations") {
    throw RecordError("record table must be \"history\" or \"evaluations\", got \"" + table + "\"");
  }
}

// The rows of `table` in order (every stride-th), each given to `row` as its shown cells.
// The blobs (exact SI copies for the cache) are not for tables.
template <typename Header, typename Row>
void ForEachRow(const ReadOnlyRecord& record, const std::string& table, std::int64_t stride, Header header, Row row) {
  const std::string order = table == "history" ? "run, \"index\"" : "id";
  Statement q(record.db(), stride == 1 ? "SELECT * FROM " + table + " ORDER BY " + order
                                       : "SELECT * FROM (SELECT *, row_number() OVER (ORDER BY " + order +
                                             ") AS row_number_ FROM " + table + ") WHERE (row_number_ - 1) % " +
                                             std::to_string(stride) + " = 0 ORDER BY " + order);
  const int n = sqlite3_column_count(q.get());
  std::vector<int> shown;
  std::vector<std::string> columns;
  for (int i = 0; i < n; ++i) {
    const std::string name = sqlite3_column_name(q.get(), i);
    if (name == "x" || name == "value" || name == "jacobian" || name == "row_number_") continue;
    shown.push_back(i);
    columns.push_back(name);
  }
  header(columns);
  std::vector<nlohmann::json> cells(shown.size());
  int rc;
  while ((rc = sqlite3_step(q.get())) == SQLITE_ROW) {
    for (std::size_t c = 0; c < shown.size(); ++c) {
      const int i = shown[c];
      switch (sqlite3_column_type(q.get(), i)) {
        case SQLITE_INTEGER: cells[c] = sqlite3_column_int64(q.get(), i); break;
        case SQLITE_FLOAT: cells[c] = sqlite3_column_double(q.get(), i); break;
        case SQLITE_TEXT: cells[c] = reinterpret_cast<const char*>(sqlite3_column_text(q.get(), i)); break;
        default: cells[c] = nullptr;
      }
    }
    row(cells);
  }
  if (rc != SQLITE_DONE) throw RecordError(record.file().string() + ": " + sqlite3_errmsg(record.db()));
}

std::string CsvCell(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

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

template <typename Cells>
void CsvLine(const Cells& cells, std::string& out) {
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i) out += ',';
    out += CsvCell(cells[i]);
  }
  out += '\n';
}

// The rows as `rehabopt export --format json` has always written them: the array that
// nlohmann's dump(2) writes of objects whose keys are in name order, written a row at a
// time from the cells (no object built per row).
class JsonRows {
 public:
  explicit JsonRows(const std::vector<std::string>& columns) {
    for (std::size_t i = 0; i < columns.size(); ++i) order_.push_back(i);
    std::sort(order_.begin(), order_.end(), [&](std::size_t a, std::size_t b) { return columns[a] < columns[b]; });
    for (std::size_t i : order_) keys_.push_back("    " + nlohmann::json(columns[i]).dump() + ": ");
  }
  void Row(const std::vector<nlohmann::json>& cells, std::string& out) {
    out += rows_++ ? ",\n  {\n" : "\n  {\n";
    for (std::size_t k = 0; k < order_.size(); ++k) {
      out += keys_[k];
      out += cells[order_[k]].dump();
      out += k + 1 < order_.size() ? ",\n" : "\n";
    }
    out += "  }";
  }
  std::string End() const { return rows_ ? "\n]\n" : "]\n"; }

 private:
  std::vector<std::size_t> order_;
  std::vector<std::string> keys_;  // quoted and indented
  std::int64_t rows_ = 0;
};

}  // namespace

std::int64_t HistoryRows(const std::filesystem::path& results_dir) {
  return ReadOnlyRecord(results_dir).CountRows("history");
}

RecordTable ReadRecord(const std::filesystem::path& results_dir, const std::string& table, std::int64_t max_rows) {
  CheckTable(table);
  const ReadOnlyRecord record(results_dir);
  RecordTable t;
  t.total_rows = record.CountRows(table);
  if (max_rows > 0 && t.total_rows > max_rows) t.stride = (t.total_rows + max_rows - 1) / max_rows;
  ForEachRow(
      record, table, t.stride, [&](const std::vector<std::string>& columns) { t.columns = columns; },
      [&](const std::vector<nlohmann::json>& cells) { t.rows.push_back(cells); });
  return t;
}

void StreamRecord(const std::filesystem::path& results_dir, const std::string& table, RecordFormat format,
                  const std::function<void(std::string_view)>& sink) {
  CheckTable(table);
  const ReadOnlyRecord record(results_dir);
  constexpr std::size_t kChunk = 1 << 20;  // what is held before it goes to the sink
  std::string out;
  std::optional<JsonRows> json;
  ForEachRow(
      record, table, 1,
      [&](const std::vector<std::string>& columns) {
        if (format == RecordFormat::kCsv) {
          CsvLine(columns, out);
        } else {
          json.emplace(columns);
          out = "[";
        }
      },
      [&](const std::vector<nlohmann::json>& cells) {
        if (json) {
          json->Row(cells, out);
        } else {
          CsvLine(cells, out);
        }
        if (out.size() >= kChunk) {
          sink(out);
          out.clear();
        }
      });
  if (json) out += json->End();
  sink(out);
}

void WriteRecordFile(const std::filesystem::path& results_dir, const std::string& table, RecordFormat format,
                     const std::filesystem::path& output) {
  AtomicFile file(output);
  StreamRecord(results_dir, table, format, [&](std::string_view text) { file.Write(text); });
  file.Commit();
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
