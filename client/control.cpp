// susp control: an external controller that closes the loop over DDS. It takes the measured
// outputs from the state stream (with the supervisor's substitution), runs a law from common/
// and answers every sample. Laws: smc (the server's own cascade) and skyhook (a classic
// law, to show the interface is not tied to one design). Level valve sends servo inputs
// (the law's own inner loops run here); level force sends desired forces that the server's
// inner hydraulic loops track.
#include <fmt/format.h>

#include <atomic>
#include <csignal>
#include <iostream>
#include <optional>

#include "susp.hpp"
#include "suspftc/cli/stop_signal.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/util/scheduler.hpp"

namespace suspftc::cli {
namespace {

Scenario default_scenario() {
  // The paper's car and gains, as suspd runs them without a scenario file.
  return parse_scenario("controller: {mode: smc, smc: {k1: [7, 7, 7]}}\n", "built-in scenario");
}

// Take over: ask for external mode unless the vehicle is in it already (a controller that
// restarts after a fallback gets the vehicle back this way). An exit code when it cannot.
std::optional<int> take_over(dds::ServiceClient& client, const CommonOptions& o) {
  // First the state: a sample written before this reader matched the server's writer would
  // never reach it.
  client.wait_for_state_writer(o.timeout());
  if (const auto st = client.poll_status(); st && st->mode != ControllerMode::kExternal) {
    if (!client.can_send(SetMode{ControllerMode::kExternal})) {
      // Secure, a controller drives but does not command: an operator hands it the vehicle.
      std::cerr << fmt::format(
          "susp control: vehicle '{}' is in mode {} and identity '{}' may not switch modes (its "
          "permissions publish actuator commands only); expected an operator's 'susp mode "
          "external' first\n",
          o.vehicle, to_string(st->mode), o.security.identity);
      return kRejected;
    }
    const auto ack = client.send(SetMode{ControllerMode::kExternal}, o.timeout());
    if (!ack) {
      std::cerr << "susp control: no answer to 'mode external'\n";
      return kNoServer;
    }
    if (!ack->accepted) {
      std::cerr << "susp control: refused: " << ack->reason << "\n";
      return kRejected;
    }
  }
  return std::nullopt;
}

}  // namespace

int run_control(const CommonOptions& o, const std::string& law, const std::string& level,
                const std::string& path, double skyhook_n_s_m, double lease_s, int fifo_priority) {
  // A fleet file: the scenario of this vehicle's entry (its own gains, if it has any).
  Scenario scenario = path.empty() ? default_scenario() : load_scenario(path);
  if (!scenario.fleet_ids.empty()) scenario = load_fleet_vehicle(path, o.vehicle);
  // A controller knows its model of the car, not the car (Scenario::model).
  const Plant plant(model_params(scenario));
  SmcCascade smc(plant, scenario.smc);
  const double area = plant.params().hydraulic.piston_area_m2;
  const double ps = plant.params().hydraulic.supply_pressure_pa;
  // Before the client: the transport's threads, made with it, inherit the policy. A controller
  // answers every publish period; under the default scheduler a CPU hog beside it delayed it
  // past the default watchdog's 20 periods in 2 runs of 13 (docs/suspd.md).
  if (fifo_priority > 0) {
    if (const std::string why = set_scheduler(pthread_self(), fifo_priority); !why.empty()) {
      std::cerr << fmt::format(
          "susp control: --realtime-priority {}: SCHED_FIFO refused ({}); running at the "
          "default priority (it needs root or CAP_SYS_NICE)\n",
          fifo_priority, why);
    }
  }
  auto client = make_client(o, "control", true, false, lease_s);
  const bool server = client.wait_for_status(o.timeout()).has_value();
  if (!server || !client.wait_for_actuator_reader(o.timeout())) {
    // A server that is up but whose actuator reader never matched: say which QoS is at odds.
    const std::string qos = server ? client.actuator_qos_problem() : "";
    if (!qos.empty()) {
      std::cerr << fmt::format(
          "susp control: the server of vehicle '{}' does not accept this controller's actuator "
          "commands: {}\n",
          o.vehicle, qos);
      return kRejected;
    }
    std::cerr << no_server_message(o) << "\n";
    return kNoServer;
  }
  if (const auto code = take_over(client, o)) return *code;
  const std::atomic<bool>& g_stop = stop_on_signals();
  ExternalCommand answer;
  answer.level = level == "force" ? CommandLevel::kForce : CommandLevel::kValve;
  std::uint64_t answered = 0;
  bool first = true;
  StateSample st;
  while (!g_stop.load()) {
    if (!client.wait_state(st, o.timeout())) {
      if (client.wait_for_status(std::chrono::milliseconds(200))) continue;  // paused server
      break;                                                                 // the server is gone
    }
    // Answer the newest sample only. Behind (this process was not scheduled for a while, or
    // the server caught up a late stretch), answering the waiting samples one by one would
    // only send answers the server drops as stale, and keep the controller behind until its
    // watchdog trips. In lockstep there is never more than one.
    while (client.take_state(st)) {
    }
    // The server answers only refusals (another controller drives, a bad value, an answer
    // after the watchdog took the vehicle back): checked without blocking, so the loop never
    // makes the server wait, and before the mode is looked at, so that a controller that lost
    // the vehicle learns it.
    if (const auto ack = client.poll_ack(); ack && !ack->result.accepted) {
      std::cerr << "susp control: refused: " << ack->result.reason << "\n";
      return kRejected;
    }
    const Sample& s = st.sample;
    // A sample published before 'mode external' took effect is not for an external
    // controller: the server would refuse the answer. One after this controller drove means
    // the vehicle was taken back (its watchdog, or a mode command): it is over, say so.
    if (s.mode != ControllerMode::kExternal) {
      if (answered == 0) continue;
      std::cerr << fmt::format(
          "susp control: vehicle '{}' left external mode at step {} (now {}): the server took it "
          "back (see its events); answered {} samples\n",
          o.vehicle, s.step, to_string(s.mode), answered);
      return kRejected;
    }
    // What the server's own controller would read: the readings with every sensor the
    // supervisor substitutes replaced by its rebuild (heave, pitch, roll, LVDTs).
    const State& y = s.y_ctrl;
    if (first) smc.activate(y, true);  // as the server's cascade is at the start of a run
    Vector4 pd;
    if (law == "smc") {
      pd = smc.desired_pressures_pa(y);
    } else {
      // Skyhook: each corner pushes against its own absolute body velocity.
      const CornerKinematics k = plant.corner_kinematics(BodyPose::from_state(y));
      pd = (-skyhook_n_s_m / area * k.body_velocity_m_s).cwiseMax(-ps).cwiseMin(ps);
    }
    if (answer.level == CommandLevel::kForce) {
      answer.value = area * pd;
    } else {
      const ControlOutput out = law == "smc" ? smc.step(y, st.sample_period_s)
                                             : smc.track_pressures(y, pd, st.sample_period_s);
      answer.value = out.input.servo_input_m;
    }
    client.send_actuator(s.step, answer);
    first = false;
    ++answered;
  }
  std::cerr << fmt::format("susp control: answered {} samples ({} law, {} level)\n", answered, law,
                           level);
  if (o.json) {
    std::cout << fmt::format(R"({{"answered": {}, "law": "{}", "level": "{}"}})"
                             "\n",
                             answered, law, level);
  }
  return kOk;
}

}  // namespace suspftc::cli
