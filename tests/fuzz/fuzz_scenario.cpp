// libFuzzer target: the scenario parser on arbitrary text (and a fleet file's vehicles). Any
// exception other than the documented ScenarioError (or a crash, a leak, UB) is a finding.
// The oracle on what it accepts: a scenario the loader accepted (it validated it) must make a
// Simulation, whose parts check their own settings again (the cascade's gains, the observer's
// poles, the solver): one that throws there is a value the loader let through and the daemon
// would refuse only when it builds the vehicle.
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/sim/simulation.hpp"

namespace {

void must_simulate(const suspftc::Scenario& s) {
  try {
    suspftc::Simulation sim(s);
  } catch (const std::exception& e) {
    throw std::logic_error(std::string("an accepted scenario makes no simulation: ") + e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  // Road files are not followed from fuzzed text (a path like /dev/zero would only test the OS).
  if (text.find("file") != std::string::npos) return 0;
  try {
    const suspftc::Scenario s = suspftc::parse_scenario(text, "fuzz", {}, "/nonexistent");
    must_simulate(s);
    // A fleet file: each listed vehicle's keys merged over the file's (a few of them).
    for (std::size_t i = 0; i < s.fleet_ids.size() && i < 4; ++i) {
      try {
        must_simulate(
            suspftc::parse_fleet_vehicle(text, "fuzz", s.fleet_ids[i], {}, "/nonexistent"));
      } catch (const suspftc::ScenarioError&) {
      }
    }
  } catch (const suspftc::ScenarioError&) {
  }
  return 0;
}
