#include "engine/csv_table.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "engine/number_text.hpp"

namespace rehabopt {
namespace {

std::string_view Trim(std::string_view c) {
  const auto b = c.find_first_not_of(" \t\r");
  return b == std::string_view::npos ? std::string_view() : c.substr(b, c.find_last_not_of(" \t\r") - b + 1);
}

std::vector<std::string_view> SplitCells(std::string_view line) {
  std::vector<std::string_view> cells;
  for (std::size_t at = 0;;) {
    const std::size_t comma = line.find(',', at);
    cells.push_back(Trim(line.substr(at, comma == std::string_view::npos ? std::string_view::npos : comma - at)));
    if (comma == std::string_view::npos) return cells;
    at = comma + 1;
  }
}

}  // namespace

std::optional<std::string> ReadBoundedFile(const std::filesystem::path& path, std::uintmax_t max_bytes, std::string& why) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    why = path.string() + (std::filesystem::exists(path, ec) ? " is not a regular file" : " does not exist");
    return std::nullopt;
  }
  if (const auto size = std::filesystem::file_size(path, ec); ec || size > max_bytes) {
    why = path.string() + " has more than " + std::to_string(max_bytes) + " bytes";
    return std::nullopt;
  }
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  if (!(in && text << in.rdbuf())) {
    why = "cannot read " + path.string();
    return std::nullopt;
  }
  return text.str();
}

std::string ContentFingerprint(std::string_view text) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : text) h = (h ^ static_cast<unsigned char>(c)) * 0x100000001b3ULL;
  char buf[48];
  std::snprintf(buf, sizeof buf, "%zu:%016llx", text.size(), static_cast<unsigned long long>(h));
  return buf;
}

std::vector<double> ParseCsvTable(std::string_view text, std::span<const CsvColumn> columns, std::size_t max_rows,
                                  const std::string& file_name, std::string_view rows_are) {
  auto fail = [&](std::size_t line, const std::string& what) {
    throw std::invalid_argument(file_name + ":" + std::to_string(line) + ": " + what);
  };
  // A spreadsheet's UTF-8 export may begin with a byte-order mark: it is not part of the
  // first header cell. UTF-16 text would be read as garbage cells, so it is refused.
  if (text.starts_with("\xEF\xBB\xBF")) text.remove_prefix(3);
  if (text.starts_with("\xFF\xFE") || text.starts_with("\xFE\xFF")) fail(1, "UTF-16 text: save the file as UTF-8");
  std::size_t line_no = 0, header_line = 0;
  // Each column's cell index and unit, once the header is read.
  struct Found {
    std::optional<std::size_t> cell;
    std::string written;
    double to_si = 1;
  };
  std::vector<Found> found(columns.size());
  std::vector<double> values;
  for (std::size_t at = 0; at < text.size();) {
    const std::size_t end = std::min(text.find('\n', at), text.size());
    const std::string_view line = Trim(text.substr(at, end - at));
    at = end + 1;
    ++line_no;
    if (line.empty() || line.front() == '#') continue;
    const std::vector<std::string_view> cells = SplitCells(line);
    if (header_line == 0) {
      header_line = line_no;
      for (std::size_t c = 0; c < columns.size(); ++c) {
        for (std::size_t i = 0; i < cells.size(); ++i) {
          const UnitName un = SplitUnitName(cells[i]);
          if (un.base != columns[c].name || un.unit.quantity != columns[c].quantity) continue;
          if (found[c].cell) fail(line_no, "columns '" + found[c].written + "' and '" + std::string(cells[i]) + "' are both " + columns[c].name);
          found[c] = {i, std::string(cells[i]), un.unit.to_si};
        }
        if (!found[c].cell && !columns[c].absent) {
          fail(line_no, "no column " + AcceptedSpellings(columns[c].name, columns[c].quantity) + " in the header");
        }
      }
      continue;
    }
    if (values.size() / std::max<std::size_t>(columns.size(), 1) >= max_rows) {
      fail(line_no, "more than " + std::to_string(max_rows) + " " + std::string(rows_are));
    }
    for (std::size_t c = 0; c < columns.size(); ++c) {
      const CsvColumn& col = columns[c];
      if (!found[c].cell) {
        values.push_back(*col.absent);
        continue;
      }
      double v = std::nan("");
      if (*found[c].cell < cells.size()) {
        const std::string_view cell = cells[*found[c].cell];
        const auto r = std::from_chars(cell.data(), cell.data() + cell.size(), v);
        if (r.ec != std::errc() || r.ptr != cell.data() + cell.size()) v = std::nan("");
      }
      const double lo = col.lower / found[c].to_si, hi = col.upper / found[c].to_si;
      if (!std::isfinite(v) || v < lo - 1e-12 * std::max(1.0, std::abs(lo)) || v > hi + 1e-12 * std::max(1.0, std::abs(hi)) ||
          (col.whole && v != std::floor(v))) {
        fail(line_no, found[c].written + " must be a finite " + (col.whole ? "whole number" : "number") + " in [" + Num(lo) +
                          ", " + Num(hi) + "]");
      }
      values.push_back(std::clamp(v * found[c].to_si, col.lower, col.upper));
    }
  }
  if (header_line == 0) fail(1, "empty: the first line that is not a # comment must be the header");
  if (values.empty()) throw std::invalid_argument(file_name + ": no " + std::string(rows_are) + " after the header");
  return values;
}

}  // namespace rehabopt
