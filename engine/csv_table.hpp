#pragma once
// CSV files a study names (a points_file's designs, an evaluator's table setting such as
// compatibility's targets_file): read whole within a byte limit, then parsed into numbers
// whose header names each column with its unit (`alpha_deg`, `elevation_rad`). One reader,
// so that both kinds of file treat units, comments and bad cells alike.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "evaluators/registry.hpp"

namespace rehabopt {

// The text of a regular file of at most `max_bytes`, or nullopt with `why` set: it does not
// exist, is not a regular file (a FIFO, /dev/zero), is larger, or cannot be read.
std::optional<std::string> ReadBoundedFile(const std::filesystem::path& path, std::uintmax_t max_bytes, std::string& why);

// A fingerprint of a file's contents (its size and 64-bit FNV-1a hash, "bytes:hash"): it
// tells an edited input from the one a run read, not a forger from a friend.
std::string ContentFingerprint(std::string_view text);

// A column: a header cell `<name>_<unit of its quantity>` (or `<name>` for a dimensionless
// one) is the column, in that unit (evaluators/registry.hpp).
using CsvColumn = TableColumn;

// The rows of a CSV text in `columns`' order, SI, row-major (rows() = values.size() /
// columns.size()). A leading UTF-8 byte-order mark is skipped, UTF-16 text refused. Lines
// starting with '#' and empty lines are skipped; the first other
// line is the header; extra columns are ignored. std::invalid_argument names file:line and
// the column as the header writes it: a missing column, a cell that is not a finite number
// within its column's range, more than `max_rows` rows, or none.
std::vector<double> ParseCsvTable(std::string_view text, std::span<const CsvColumn> columns, std::size_t max_rows,
                                  const std::string& file_name, std::string_view rows_are = "rows");

}  // namespace rehabopt
