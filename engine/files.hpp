#pragma once
// The files of results and batch folders: written whole or not at all, read with errors
// that name the file.
#include <filesystem>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace rehabopt {

// A results or batch folder, or a file in it, that cannot be used as it is (the CLI's
// exit code 2: the command named the wrong folder, or the folder is damaged).
class RecordError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The current UTC time in strftime's `format`.
std::string UtcNow(const char* format);

// Written next to the target and renamed over it, so a reader never sees half a file.
void WriteAtomically(const std::filesystem::path& path, const std::string& content);

// A JSON file; RecordError when it cannot be opened or parsed.
nlohmann::json ReadJsonFile(const std::filesystem::path& path);

}  // namespace rehabopt
