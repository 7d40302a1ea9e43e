// A test external controller: subscribes to a vehicle's state, runs a law from common/ and
// answers every sample over DDS. Laws: smc (the server's own cascade, so the result must
// match the internal controller exactly), zero (closed valves). --silent-after N stops
// answering at step N (to test the server's fallback). Exits when the server's stream ends.
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <iostream>
#include <optional>
#include <string>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/dds/client.hpp"

using namespace suspftc;
using namespace std::chrono_literals;

int main(int argc, char** argv) {
  int domain = 0;
  std::string law = "smc", scenario_path, id = "test-controller";
  std::optional<std::uint64_t> silent_after;
  bool resume = false;  // send "resume" once subscribed (servers started --paused)
  // The liveliness lease it offers. Long by default: the tests that use this controller are
  // about what it answers, and a whole-process stall of a live controller on a loaded
  // machine must not look like a dead one (the tests of the lease use susp control --lease).
  double lease_s = 2.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--domain")
      domain = std::atoi(v.c_str());
    else if (k == "--law")
      law = v;
    else if (k == "--scenario")
      scenario_path = v;
    else if (k == "--id")
      id = v;
    else if (k == "--silent-after")
      silent_after = std::strtoull(v.c_str(), nullptr, 10);
    else if (k == "--resume")
      resume = v == "1";
    else if (k == "--lease")
      lease_s = std::strtod(v.c_str(), nullptr);
  }
  const Scenario scenario = load_scenario(scenario_path);
  const Plant plant(scenario.plant);
  SmcCascade smc(plant, scenario.smc);
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = id;
  o.controller_lease = std::chrono::milliseconds(std::llround(1e3 * lease_s));
  dds::ServiceClient client(o);
  if (!client.wait_for_actuator_reader(10s)) {
    std::cerr << "no server\n";
    return 4;
  }
  // A state sample written before this reader matched the server's writer would never reach
  // it, and the server would wait for an answer to it.
  if (!client.wait_for_state_writer(10s)) {
    std::cerr << "no state from the server\n";
    return 4;
  }
  if (resume) {
    if (!client.wait_for_status(10s) || !client.send(Resume{}, 10s)) {
      std::cerr << "could not resume the server\n";
      return 4;
    }
  }
  StateSample st;
  bool first = true;
  std::uint64_t answered = 0;
  while (client.wait_state(st, 3s)) {
    const Sample& s = st.sample;
    if (silent_after && s.step >= *silent_after) continue;
    State y = s.y;
    if (s.ftc.heave_substituted) {
      y[idx::kHeave] = s.estimate.z_m;
      y[idx::kHeaveVelocity] = s.estimate.zd_m_s;
    }
    ExternalCommand u;  // valve level, closed valves unless the law says otherwise
    if (law == "smc") {
      if (first) smc.activate(y, true);  // as the server's cascade is activated at t = 0
      u.value = smc.step(y, st.sample_period_s).input.servo_input_m;
    }
    first = false;
    client.send_actuator(s.step, u);
    ++answered;
  }
  std::cerr << "answered " << answered << " samples\n";
  return 0;
}
