// A test external controller: subscribes to a vehicle's state, runs a law from common/ and
// answers every sample over DDS. Laws: smc (the server's own cascade, so the result must
// match the internal controller exactly), zero (closed valves). --silent-after N stops
// answering at step N (to test the server's fallback). Exits when the server's stream ends.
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
  }
  const Scenario scenario = load_scenario(scenario_path);
  const Plant plant(scenario.plant);
  SmcCascade smc(plant, scenario.smc);
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = id;
  dds::ServiceClient client(o);
  if (!client.wait_for_actuator_reader(10s)) {
    std::cerr << "no server\n";
    return 4;
  }
  if (resume) {
    if (!client.wait_for_status(10s) || !client.control("resume", 0, "", 10s)) {
      std::cerr << "could not resume the server\n";
      return 4;
    }
  }
  suspftc_msg_VehicleState st;
  bool first = true;
  std::uint64_t answered = 0;
  while (client.wait_state(st, 3s)) {
    if (silent_after && st.step >= *silent_after) continue;
    State y;
    for (int i = 0; i < kNumStates; ++i) y[i] = st.y[i];
    if (dds::flag(st.heave_substituted)) {
      y[idx::kHeave] = st.z_hat_m;
      y[idx::kHeaveVelocity] = st.zd_hat_m_s;
    }
    double u[4] = {0, 0, 0, 0};
    if (law == "smc") {
      if (first) smc.activate(y, true);  // as the server's cascade is activated at t = 0
      const ControlOutput out = smc.step(y, st.sample_period_s);
      for (int i = 0; i < 4; ++i) u[i] = out.input.servo_input_m[i];
    }
    first = false;
    client.send_actuator(st.step, 0, u);
    ++answered;
  }
  std::cerr << "answered " << answered << " samples\n";
  return 0;
}
