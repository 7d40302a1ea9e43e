// libFuzzer target: the scenario parser on arbitrary text (and a fleet file's vehicles). Any
// exception other than the documented ScenarioError (or a crash, a leak, UB) is a finding.
#include <cstddef>
#include <cstdint>
#include <string>

#include "suspftc/config/scenario_loader.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // Road files are not followed from fuzzed text (a path like /dev/zero would only test the OS).
  if (text.find("file") != std::string::npos) return 0;
  try {
    const suspftc::Scenario s = suspftc::parse_scenario(text, "fuzz", {}, "/nonexistent");
    // A fleet file: each listed vehicle's keys merged over the file's (a few of them).
    for (std::size_t i = 0; i < s.fleet_ids.size() && i < 4; ++i) {
      try {
        (void)suspftc::parse_fleet_vehicle(text, "fuzz", s.fleet_ids[i], {}, "/nonexistent");
      } catch (const suspftc::ScenarioError&) {
      }
    }
  } catch (const suspftc::ScenarioError&) {
  }
  return 0;
}
