// libFuzzer target: the scenario parser on arbitrary text. Any exception other than the
// documented ScenarioError (or a crash, a leak, UB) is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "suspftc/config/scenario_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // Road files are not followed from fuzzed text (a path like /dev/zero would only test the OS).
  if (text.find("file") != std::string::npos) return 0;
  try {
    (void)suspftc::parse_scenario(text, "fuzz", {}, "/nonexistent");
  } catch (const suspftc::ScenarioError&) {
  }
  return 0;
}
