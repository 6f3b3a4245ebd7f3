// libFuzzer target: any bytes as a study file. The loader must answer with a StudyError
// (file:line: what is wrong) or a study; anything else (a crash, another exception, a
// sanitizer report, a hang past -timeout) is a bug.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "engine/study.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    rehabopt::ParseStudies(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.toml");
  } catch (const rehabopt::StudyError&) {
  }
  return 0;
}
