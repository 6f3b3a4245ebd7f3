#include "engine/files.hpp"

#include <ctime>
#include <fstream>

namespace rehabopt {

std::string UtcNow(const char* format) {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[64];
  std::strftime(buf, sizeof buf, format, &tm);
  return buf;
}

void WriteAtomically(const std::filesystem::path& path, const std::string& content) {
  const std::filesystem::path tmp = path.string() + ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!(out << content) || !out.flush()) throw RecordError("cannot write " + tmp.string());
  }
  std::filesystem::rename(tmp, path);
}

nlohmann::json ReadJsonFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  if (!in) throw RecordError(path.string() + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {
    throw RecordError(path.string() + ": not valid JSON: " + e.what());
  }
}

}  // namespace rehabopt
