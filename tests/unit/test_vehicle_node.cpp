// The vehicle through its port (server/vehicle_port.hpp), without DDS: an in-memory port
// (fake_vehicle_port.hpp) carries the commands and answers in and the states, acks, events
// and statuses out, and its clock moves only as the node waits, so each test runs in
// milliseconds and is bounded by what happens in the simulation, not by the wall clock.
//   - the intake: every command is acked in the order it came, a malformed one with why, the
//     acks of a batch only once send_acks says the status went out, a flood in batches;
//     secure, a sender without the operator role is refused and an operator's accepted
//     command is an event naming its role;
//   - the node's loop: the lockstep hand-over (the answer to sample k before sample k+1, and
//     that answer applied), the watchdog's fallback after its periods (the event, and the
//     refusal of a late answer), a stop while a sample awaits its answer, a flood of commands.
#include <gtest/gtest.h>

#include <atomic>

#include "command_intake.hpp"
#include "fake_vehicle_port.hpp"
#include "rejection_log.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/service/world.hpp"
#include "vehicle_node.hpp"

namespace suspftc {
namespace {

IncomingCommand command(std::uint64_t id, Decoded<Command> body) {
  return {CommandHeader{"car", id, "test-client"}, std::move(body)};
}

struct Vehicle {
  World world{parse_scenario("sample_period_s: 0.01\n", "node-test.yaml"), Pace::kFast, 1.0};
  FakeVehiclePort port;
  RejectionLog rejections;
  CommandIntake intake{port, world, rejections};
};

TEST(VehicleNodeCommands, EveryCommandIsAckedInOrderOnceTheStatusWentOut) {
  Vehicle v;
  v.port.push_command(command(1, Command{Pause{}}));
  v.port.push_command(command(2, Malformed{"mode 'fast' is not a mode"}));
  v.port.push_command(command(3, Command{SetMode{ControllerMode::kSmc}}));
  EXPECT_EQ(v.intake.process(), 2);
  EXPECT_TRUE(v.port.acks.empty()) << "acked before the status that shows the commands";
  v.intake.send_acks();
  ASSERT_EQ(v.port.acks.size(), 3u);
  EXPECT_EQ(v.port.acks[0].header.command_id, 1u);
  EXPECT_TRUE(v.port.acks[0].result.accepted);
  EXPECT_EQ(v.port.acks[1].header.command_id, 2u);
  EXPECT_FALSE(v.port.acks[1].result.accepted);
  EXPECT_EQ(v.port.acks[1].result.reason, "mode 'fast' is not a mode");
  EXPECT_EQ(v.port.acks[2].header.command_id, 3u);
  EXPECT_TRUE(v.port.acks[2].result.accepted) << v.port.acks[2].result.reason;
  EXPECT_TRUE(v.world.paused());
  EXPECT_EQ(v.world.counters().commands_accepted, 2u);
  EXPECT_EQ(v.world.counters().commands_rejected, 1u);
  EXPECT_TRUE(v.port.events.empty()) << "not secure: no event per command";
  v.intake.send_acks();
  EXPECT_EQ(v.port.acks.size(), 3u) << "an ack sent twice";
}

TEST(VehicleNodeCommands, AFloodIsDecidedInBatchesAndEveryCommandAcked) {
  Vehicle v;
  constexpr std::uint64_t kFlood = 600;
  for (std::uint64_t i = 0; i < kFlood; ++i) v.port.push_command(command(i, Command{Resume{}}));
  int accepted = 0;
  int calls = 0;
  for (int got = -1; got != 0; ++calls) {
    got = v.intake.process();
    accepted += got;
    // A batch is bounded: the loop gets back to its samples between batches.
    EXPECT_LE(got, 256);
    v.intake.send_acks();
  }
  EXPECT_EQ(accepted, static_cast<int>(kFlood));
  EXPECT_GE(calls, 3);
  ASSERT_EQ(v.port.acks.size(), kFlood);
  for (std::uint64_t i = 0; i < kFlood; ++i) EXPECT_EQ(v.port.acks[i].header.command_id, i);
}

TEST(VehicleNodeCommands, SecureTheSendersRoleDecidesAndAnAcceptedCommandIsAnEvent) {
  Vehicle v;
  Sender viewer{true, "alice", "viewer", std::nullopt};
  Sender op{true, "bob", "operator", std::nullopt};
  v.port.push_command(command(1, Command{Pause{}}), viewer);
  v.port.push_command(command(2, Command{Pause{}}), op);
  EXPECT_EQ(v.intake.process(), 1);
  v.intake.send_acks();
  ASSERT_EQ(v.port.acks.size(), 2u);
  EXPECT_FALSE(v.port.acks[0].result.accepted) << "a viewer paused the vehicle";
  EXPECT_NE(v.port.acks[0].result.reason.find("viewer"), std::string::npos)
      << v.port.acks[0].result.reason;
  EXPECT_TRUE(v.port.acks[1].result.accepted) << v.port.acks[1].result.reason;
  ASSERT_EQ(v.port.events.size(), 1u);
  EXPECT_EQ(v.port.events[0].vehicle_id, "car");
  EXPECT_NE(v.port.events[0].text.find("(by bob)"), std::string::npos) << v.port.events[0].text;
}

// A node on the fake port and the port's clock; single-threaded (the state writer inline).
struct Node {
  FakeVehiclePort port;
  std::atomic<bool> stop{false};
  VehicleNode node;
  Node(const std::string& yaml, NodeOptions o)
      : node(parse_scenario(yaml, "node-test.yaml"), o, port, [this] { return port.now(); }) {}
};

NodeOptions options(Pace pace, double until_s) {
  NodeOptions o;
  o.vehicle_id = "car";
  o.pace = pace;
  o.until_s = until_s;
  o.state_queue_depth = 0;        // no writer thread: the loop writes each state itself
  o.controller_timeout_s = 60.0;  // of the port's clock: never reached unless a wait hangs
  return o;
}

constexpr const char* kExternal =
    "sample_period_s: 0.01\ncontroller: {mode: external, watchdog_periods: 3}\n";

// The valve input the test's controller answers sample k with (fr only; well inside the
// actuator's range, so never clipped).
double u_for(std::uint64_t k) {
  return 1e-5 * static_cast<double>(k + 1);
}

IncomingAnswer answer(std::uint64_t step, double u) {
  ExternalCommand c;
  c.level = CommandLevel::kValve;
  c.value[0] = u;
  return {AnswerHeader{"car", "ctl", step}, c};
}

// Lockstep: each published sample waits for its answer, and the answer it gets is its own.
// The controller answers only at the second wait of each sample, after a stale answer (to the
// sample before, with another value): a node that ran on unanswered, or applied the stale
// answer, or one for another sample, fails.
void lockstep_hand_over(bool to_handler) {
  Node n(kExternal, options(Pace::kLockstep, 0.2));
  n.port.deliver_to_handler = to_handler;
  std::uint64_t answered = 0;  // samples answered so far
  int waits_this_sample = 0;
  n.port.on_wait = [&] {
    if (n.port.states.empty() || n.port.states.back().step != answered) return;
    // Sample `answered` is the last one out, and no later one: the node waits for it.
    EXPECT_EQ(n.port.states.size(), answered + 1) << "a sample went out before its answer";
    if (++waits_this_sample < 2) return;
    waits_this_sample = 0;
    if (answered > 0) n.port.push_answer(answer(answered - 1, 5e-3));  // stale: dropped
    n.port.push_answer(answer(answered, u_for(answered)));
    ++answered;
  };
  const NodeSummary sum = n.node.run(n.stop);
  EXPECT_EQ(sum.steps, 20u);
  EXPECT_EQ(answered, 21u);  // samples 0..20, each answered once
  EXPECT_EQ(sum.external_answers, 21u);
  ASSERT_EQ(n.port.states.size(), 21u);
  for (std::uint64_t k = 0; k < n.port.states.size(); ++k) {
    EXPECT_EQ(n.port.states[k].step, k);
    // The answer to sample k acts on [t_k, t_k+1): it shows in sample k+1.
    if (k > 0) {
      EXPECT_DOUBLE_EQ(n.port.states[k].servo_input_m[0], u_for(k - 1)) << "sample " << k;
    }
  }
  // Each answer completed its sample on the thread it came on, or each on the loop's.
  EXPECT_EQ(n.port.handled, to_handler ? 21 : 0);
  EXPECT_EQ(n.node.world().sim().last_sample().mode, ControllerMode::kExternal);
  for (const CommandAck& a : n.port.acks)
    ADD_FAILURE() << "refused answer " << a.header.command_id << ": " << a.result.reason;
}

TEST(VehicleNodeLoop, LockstepEachSampleWaitsForItsOwnAnswerOnTheReceiveThread) {
  lockstep_hand_over(true);
}

TEST(VehicleNodeLoop, LockstepEachSampleWaitsForItsOwnAnswerOnTheLoopThread) {
  lockstep_hand_over(false);
}

// The watchdog: the owner answers samples 0..4 and falls silent; at the third exchange point
// unanswered (controller.watchdog_periods: 3) the vehicle falls back to the internal smc, says
// so in an event naming the controller and the step it fell silent at, counts the trip in the
// status, and refuses the controller's late answer with an ack that names the trip.
TEST(VehicleNodeLoop, WatchdogTripsAfterItsPeriodsAndTheInternalControllerTakesOver) {
  Node n(kExternal, options(Pace::kFast, 0.2));
  constexpr std::uint64_t kLastAnswered = 4;
  bool late_sent = false;
  n.port.on_wait = [&] {
    if (n.port.states.empty()) return;
    const std::uint64_t k = n.port.states.back().step;
    if (k <= kLastAnswered && n.port.answer_waits == static_cast<int>(k) + 1)
      n.port.push_answer(answer(k, u_for(k)));
  };
  // The controller answers the first sample it sees after the fallback: too late.
  n.port.on_state = [&](const Sample& s) {
    if (!late_sent && s.mode == ControllerMode::kSmc) {
      late_sent = true;
      n.port.push_answer(answer(s.step, 1e-4));
    }
  };
  const NodeSummary sum = n.node.run(n.stop);
  EXPECT_EQ(sum.steps, 20u);
  EXPECT_EQ(sum.external_answers, kLastAnswered + 1);
  const std::uint64_t trip_step = kLastAnswered + 3;
  int fallbacks = 0;
  for (const EventReport& e : n.port.events) {
    if (e.text.find("silent since") == std::string::npos) continue;
    ++fallbacks;
    EXPECT_EQ(e.step, trip_step) << e.text;
    EXPECT_NE(e.text.find("controller 'ctl' silent since step 4"), std::string::npos) << e.text;
    EXPECT_NE(e.text.find("internal smc from step 7"), std::string::npos) << e.text;
  }
  EXPECT_EQ(fallbacks, 1);
  ASSERT_FALSE(n.port.statuses.empty());
  EXPECT_EQ(n.port.statuses.back().controller_fallbacks, 1u);
  EXPECT_EQ(n.port.statuses.back().watchdog_trips, 1u);
  EXPECT_EQ(n.port.statuses.back().external_controller, "");
  // Up to the trip the controller's input acts; from the sample after it the internal smc.
  for (const Sample& s : n.port.states) {
    EXPECT_EQ(s.mode, s.step <= trip_step ? ControllerMode::kExternal : ControllerMode::kSmc)
        << "sample " << s.step;
  }
  EXPECT_TRUE(late_sent);
  ASSERT_EQ(n.port.acks.size(), 1u);
  EXPECT_FALSE(n.port.acks[0].result.accepted);
  EXPECT_NE(n.port.acks[0].result.reason.find("lost vehicle 'car'"), std::string::npos)
      << n.port.acks[0].result.reason;
}

// A stop while a lockstep sample awaits its answer: the node finishes that sample (no
// fallback: the silence is not the controller's) and returns at once. The controller's
// timeout is a minute of the port's clock: a node that waited on would wait hundreds of times
// more before it gave up.
TEST(VehicleNodeLoop, StopWhileASampleAwaitsItsAnswerReturnsAtOnce) {
  Node n(kExternal, options(Pace::kLockstep, 1e3));
  constexpr std::uint64_t kStopAt = 3;
  int waits_after_stop = 0;
  n.port.on_wait = [&] {
    if (n.stop.load()) {
      ++waits_after_stop;
      return;
    }
    const std::uint64_t k = n.port.states.back().step;
    if (k < kStopAt)
      n.port.push_answer(answer(k, u_for(k)));
    else
      n.stop = true;  // the signal, while sample kStopAt waits
  };
  const NodeSummary sum = n.node.run(n.stop);
  EXPECT_EQ(waits_after_stop, 0) << "the node waited on after the stop";
  EXPECT_EQ(sum.steps, kStopAt + 1) << "sample " << kStopAt << " not finished";
  EXPECT_EQ(n.port.states.back().step, kStopAt);
  EXPECT_EQ(sum.external_answers, kStopAt);
  EXPECT_EQ(n.node.world().sim().last_sample().step, kStopAt);
  ASSERT_FALSE(n.port.events.empty());
  EXPECT_NE(n.port.events.back().text.find("stopped: the server was stopped"), std::string::npos)
      << n.port.events.back().text;
  EXPECT_EQ(n.port.statuses.back().controller_fallbacks, 0u) << "a stop counted as silence";
}

// A flood of commands at a running vehicle: every command acked, in order, each batch after
// a status that shows it, and the loop back at its samples between the batches.
TEST(VehicleNodeLoop, AFloodOfCommandsIsAckedInOrderBetweenSamples) {
  Node n("sample_period_s: 0.01\n", options(Pace::kFast, 0.5));
  constexpr std::uint64_t kFlood = 1000;
  for (std::uint64_t i = 0; i < kFlood; ++i) n.port.push_command(command(i, Command{Resume{}}));
  const NodeSummary sum = n.node.run(n.stop);
  EXPECT_EQ(sum.steps, 50u);
  ASSERT_EQ(n.port.acks.size(), kFlood);
  for (std::uint64_t i = 0; i < kFlood; ++i) {
    EXPECT_EQ(n.port.acks[i].header.command_id, i);
    EXPECT_TRUE(n.port.acks[i].result.accepted) << n.port.acks[i].result.reason;
  }
  EXPECT_EQ(n.node.world().counters().commands_accepted, kFlood);
  // The acks in runs of at most one batch, each run right after a status, with samples
  // between the runs.
  const std::string& t = n.port.trace;
  int runs = 0;
  for (std::size_t i = t.find('a'); i != std::string::npos; i = t.find('a', i)) {
    const std::size_t end = std::min(t.find_first_not_of('a', i), t.size());
    EXPECT_LE(end - i, 256u);
    EXPECT_EQ(t[i - 1], 'S') << "a batch acked before the status that shows it";
    ++runs;
    i = end;
  }
  EXPECT_GE(runs, 4);
  const std::size_t last_ack = t.rfind('a');
  EXPECT_GE(std::count(t.begin(), t.begin() + last_ack, 's'), runs - 1)
      << "the batches came back to back: no sample between them";
}

}  // namespace
}  // namespace suspftc
