// The external-controller watchdog over loopback DDS with the real daemon: in realtime a
// controller that stops answering loses the vehicle after exactly controller.watchdog_periods
// publish periods of simulation time; in lockstep a SIGKILLed one is caught by its lost
// liveliness at the very next exchange point, long before --controller-timeout, and a hung
// one (alive, silent) by that timeout, also at the next exchange point. A late answer after
// the trip is refused on the ack topic with the reason, and a new handshake takes over again.
// Everything waits on readiness (matched readers, acknowledgements, status fields, events).
#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "helpers.hpp"
#include "process.hpp"
#include "suspftc/dds/client.hpp"
#include "suspftc/dds/endpoints.hpp"
#include "suspftc/dds/messages.hpp"

namespace suspftc {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using suspftc::testing::ChildProcess;
using suspftc::testing::fifo_threads;
using suspftc::testing::kScenarios;
using suspftc::testing::may_use_fifo;
using suspftc::testing::slurp;
using suspftc::testing::state_readers_at_least;
using suspftc::testing::status_until;
using suspftc::testing::thread_policies;

std::filesystem::path temp_dir(const std::string& name) {
  return suspftc::testing::temp_dir("suspftc_wd", name);
}

// "controller 'X' silent since step J (t = ...); internal smc from step K (t = ...)"
struct TripEvent {
  std::string controller;
  std::uint64_t silent_since = 0, fallback_step = 0, event_step = 0;
  std::string text;
};
std::optional<TripEvent> parse_trip(const EventReport& ev) {
  const auto at = ev.text.find("internal smc from step");
  if (at == std::string::npos) return std::nullopt;
  TripEvent t;
  t.text = ev.text;
  t.event_step = ev.step;
  char name[65] = {};
  unsigned long long j = 0, k = 0;
  if (std::sscanf(ev.text.c_str(), "controller '%64[^']' silent since step %llu", name, &j) != 2)
    return std::nullopt;
  if (std::sscanf(ev.text.c_str() + at, "internal smc from step %llu", &k) != 1)
    return std::nullopt;
  t.controller = name;
  t.silent_since = j;
  t.fallback_step = k;
  return t;
}

std::optional<TripEvent> wait_for_trip(dds::ServiceClient& c, std::chrono::milliseconds timeout) {
  const auto end = Clock::now() + timeout;
  EventReport ev;
  while (Clock::now() < end) {
    while (c.take_event(ev)) {
      if (auto t = parse_trip(ev)) return t;
    }
    std::this_thread::sleep_for(2ms);
  }
  return std::nullopt;
}

dds::ServiceClient make_client(int domain, const std::string& id, bool state = true) {
  dds::ClientOptions o;
  o.domain = domain;
  o.client_id = id;
  o.subscribe_state = state;
  return dds::ServiceClient(o);
}

// A controller in this process: answers the state samples in external mode with closed
// valves, until told to stop (a hang: the process, and so its liveliness, stays alive).
struct FakeController {
  dds::ServiceClient client;
  std::uint64_t last_answered = 0;
  std::uint64_t answered = 0;
  StateSample st;
  explicit FakeController(int domain) : client(make_client(domain, "fake")) {}
  bool ready() {
    return client.wait_for_status(10s) && client.wait_for_actuator_reader(10s) &&
           client.wait_for_state_writer(10s) && client.wait_for_event_writer(10s);
  }
  // Answers every external sample up to (not including) `stop_at`; returns the first sample
  // at or after it (false: the stream ended).
  bool answer_until(std::uint64_t stop_at) {
    while (client.wait_state(st, 5s)) {
      if (st.sample.step >= stop_at) return true;
      if (st.sample.mode != ControllerMode::kExternal) continue;
      client.send_actuator(st.sample.step, ExternalCommand{});
      last_answered = st.sample.step;
      ++answered;
    }
    return false;
  }
  // The newest sample received (drains what is waiting).
  std::uint64_t newest_step() {
    while (client.take_state(st)) {
    }
    return st.sample.step;
  }
  // The step of the first sample published after `step` (0: none within 5 s). The trip's
  // event can arrive before the next state sample does, so the newest one may still be the
  // sample of the trip itself.
  std::uint64_t first_step_after(std::uint64_t step) {
    if (newest_step() > step) return st.sample.step;
    while (client.wait_state(st, 5s)) {
      if (st.sample.step > step) return st.sample.step;
    }
    return 0;
  }
};

TEST(Watchdog, RealtimeAStoppedControllerLosesTheVehicleAfterExactlyItsPeriodsThenRetakesIt) {
  const int domain = 210;
  // 100 ms at 1 kHz: a live controller in this process misses 20 budgets in a row (20 ms) now
  // and then on a loaded machine (seen at load 8): the exactness is the point here, not the
  // setting (bench_service --only watchdog measures the default).
  const int periods = 100;
  const std::uint64_t stride = 10;  // 10 kHz simulation, 1 kHz publishing
  const auto dir = temp_dir("realtime");
  ChildProcess server(
      SUSPD_PATH,
      {"--scenario", kScenarios + "active.yaml", "--until", "inf", "--pace", "realtime",
       "--publish-rate", "1000", "--set", "controller.mode=external", "--set",
       "controller.watchdog_periods=" + std::to_string(periods), "--paused", "--controller-timeout",
       "30", "--domain", std::to_string(domain)},
      (dir / "server.log").string());
  FakeController fake(domain);
  ASSERT_TRUE(fake.ready()) << slurp(dir / "server.log");
  ASSERT_TRUE(state_readers_at_least(fake.client, 1, 10s));
  ASSERT_TRUE(fake.client.send(Resume{}, 5s));

  const std::uint64_t stop_at = 5000;  // t = 0.5 s
  ASSERT_TRUE(fake.answer_until(stop_at)) << slurp(dir / "server.log");
  ASSERT_GT(fake.answered, 400u);
  const auto trip = wait_for_trip(fake.client, 10s);
  ASSERT_TRUE(trip) << slurp(dir / "server.log");
  std::printf("%s\n", trip->text.c_str());
  EXPECT_EQ(trip->controller, "fake");
  EXPECT_GE(trip->silent_since, stop_at - periods * stride)
      << "the watchdog tripped while the controller still answered: " << trip->text;
  EXPECT_LE(trip->silent_since, fake.last_answered);
  // Exactly: the alive process keeps its liveliness, so only the count in simulation time
  // trips it, at the exchange point `periods` publish periods after the last answer.
  EXPECT_EQ(trip->fallback_step - trip->silent_since, periods * stride) << trip->text;
  EXPECT_EQ(trip->event_step, trip->fallback_step);
  const auto counted = status_until(
      fake.client, [](const ServerStatus& s) { return s.controller_fallbacks == 1; }, 5s);
  ASSERT_TRUE(counted);
  EXPECT_EQ(counted->watchdog_trips, 1u);
  EXPECT_EQ(counted->mode, ControllerMode::kSmc);
  EXPECT_EQ(counted->external_controller, "");

  // The controller comes back and answers the newest sample: refused, with the trip.
  const std::uint64_t late = fake.first_step_after(trip->fallback_step);
  ASSERT_GT(late, trip->fallback_step) << "no sample after the trip: " << slurp(dir / "server.log");
  fake.client.send_actuator(late, ExternalCommand{});
  const auto refused = fake.client.await_ack(late, 5s);
  ASSERT_TRUE(refused) << "a late answer was not answered: " << slurp(dir / "server.log");
  EXPECT_FALSE(refused->accepted);
  EXPECT_NE(refused->reason.find(fmt::format("too late: controller 'fake' lost vehicle 'car1' at "
                                             "step {}",
                                             trip->fallback_step)),
            std::string::npos)
      << refused->reason;

  // A new handshake: it asks for external mode and answers again; it drives.
  const auto mode = fake.client.send(SetMode{ControllerMode::kExternal}, 5s);
  ASSERT_TRUE(mode && mode->accepted);
  const std::uint64_t from = fake.newest_step();
  ASSERT_TRUE(fake.answer_until(from + 3000));
  const auto retaken = status_until(
      fake.client,
      [](const ServerStatus& s) {
        return s.external_controller == "fake" && s.mode == ControllerMode::kExternal;
      },
      5s);
  EXPECT_TRUE(retaken) << slurp(dir / "server.log");
  EXPECT_EQ(fake.client.poll_status()->controller_fallbacks, 1u) << slurp(dir / "server.log");
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

// A `susp control` at force level, logging to dir/log, with `extra` options of its own.
std::unique_ptr<ChildProcess> start_controller(int domain, const std::filesystem::path& dir,
                                               const char* log,
                                               const std::vector<std::string>& extra = {}) {
  std::vector<std::string> args{
      "--domain",   std::to_string(domain),    "control", "--level", "force",
      "--scenario", kScenarios + "active.yaml"};
  args.insert(args.end(), extra.begin(), extra.end());
  return std::make_unique<ChildProcess>(SUSP_PATH, args, (dir / log).string());
}

TEST(Watchdog, LockstepAKilledControllerIsCaughtByItsLivelinessAtTheNextExchangePoint) {
  const int domain = 211;
  const auto dir = temp_dir("lockstep_kill");
  // A 30 s outer bound: only the lost liveliness can end the wait within this test.
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "active.yaml", "--until", "inf", "--pace",
                       "lockstep", "--set", "controller.mode=external", "--paused",
                       "--controller-timeout", "30", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  auto watcher = make_client(domain, "watcher", false);
  ASSERT_TRUE(watcher.wait_for_status(10s));
  ASSERT_TRUE(watcher.wait_for_event_writer(10s));
  auto first = start_controller(domain, dir, "control1.log");
  ASSERT_TRUE(state_readers_at_least(watcher, 1, 10s)) << slurp(dir / "control1.log");
  ASSERT_TRUE(watcher.send(Resume{}, 5s));
  ASSERT_TRUE(status_until(
      watcher,
      [&](const ServerStatus& s) {
        return s.step >= 2000 &&
               s.external_controller == "susp-control-" + std::to_string(first->pid());
      },
      30s))
      << slurp(dir / "server.log") << slurp(dir / "control1.log");
  first->signal(SIGKILL);
  const auto killed = Clock::now();
  first->wait(5s);
  // The wait for the trip is bounded well inside the 30 s --controller-timeout, and that is
  // its declared failure: only the lost liveliness (the controller's 0.25 s lease) can end it
  // sooner; a loaded machine slows the lease, it does not make it 20 s.
  const auto trip = wait_for_trip(watcher, 20s);
  const double caught_s = std::chrono::duration<double>(Clock::now() - killed).count();
  ASSERT_TRUE(trip) << "no trip within 20 s of the kill: the lost liveliness did not end the wait "
                    << slurp(dir / "server.log");
  std::printf("%s (%.0f ms after the kill)\n", trip->text.c_str(), 1e3 * caught_s);
  // Lockstep: the loop waits at the exchange point after the last answer; the writer's lost
  // liveliness ends that wait. Exactly one publish period (here one sample) after it, and the
  // log names the lost writer as the cause (not the timeout, not the count).
  EXPECT_EQ(trip->fallback_step, trip->silent_since + 1) << trip->text;
  EXPECT_NE(slurp(dir / "server.log")
                .find("its writer is gone (liveliness lost or deleted): falling back"),
            std::string::npos)
      << slurp(dir / "server.log");
  const auto counted = status_until(
      watcher, [](const ServerStatus& s) { return s.watchdog_trips == 1; }, 5s);
  ASSERT_TRUE(counted);
  EXPECT_EQ(counted->controller_fallbacks, 1u);

  // A restarted controller asks for external mode again and drives.
  auto second = start_controller(domain, dir, "control2.log");
  EXPECT_TRUE(status_until(
      watcher,
      [&](const ServerStatus& s) {
        return s.external_controller == "susp-control-" + std::to_string(second->pid()) &&
               s.mode == ControllerMode::kExternal && s.step > trip->fallback_step + 1000;
      },
      30s))
      << slurp(dir / "control2.log");
  second->signal(SIGTERM);
  second->wait(10s);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

TEST(Watchdog, TheDefaultTwentyPeriodsEndToEndARealControllerThatGoesSilentLosesTheVehicle) {
  // The shipped default (controller.watchdog_periods 20, not set here), the real daemon in
  // realtime at 1 kHz publishing and the real `susp control` driving at force level. It goes
  // silent with its process alive for a while: SIGSTOP (its writer's 0.25 s liveliness lease
  // outlasts the 20 ms count, so the count trips). Everything is read from the stream's step
  // indices, in simulation time: the trip 20 publish periods after the last answer, exactly,
  // and the first sample the internal cascade drove right after it.
  const int domain = 214;
  const std::uint64_t stride = 10;   // 10 kHz simulation, 1 kHz publishing
  const std::uint64_t periods = 20;  // the default, ControllerArbiter::Settings and the loader
  const auto dir = temp_dir("default_periods");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "active.yaml", "--until", "inf", "--pace",
                       "realtime", "--publish-rate", "1000", "--set", "controller.mode=external",
                       "--paused", "--controller-timeout", "30", "--realtime-priority", "20",
                       "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  auto watcher = make_client(domain, "watcher");
  ASSERT_TRUE(watcher.wait_for_status(10s)) << slurp(dir / "server.log");
  ASSERT_TRUE(watcher.wait_for_event_writer(10s));
  auto controller = start_controller(domain, dir, "control.log", {"--realtime-priority", "20"});
  const std::string id = "susp-control-" + std::to_string(controller->pid());
  // The watcher's and the controller's state readers matched before the run starts.
  ASSERT_TRUE(state_readers_at_least(watcher, 2, 20s)) << slurp(dir / "control.log");
  // A realtime controller and daemon on a loaded machine: both under SCHED_FIFO, the daemon's
  // one receive thread included (an answer reaches the loop through it). Under the default
  // scheduler a CPU hog beside them made a live controller lose the vehicle in 2 runs of 13;
  // with the controller alone under FIFO, 1 of 16 (its answers waited in the daemon's
  // receive queue); with both, 0 of 16 (docs/suspd.md, "The watchdog on a loaded machine").
  if (may_use_fifo()) {
    EXPECT_EQ(fifo_threads(server.pid(), "recv"), 1)
        << "the daemon's receive thread is not under SCHED_FIFO";
    for (const auto& t : thread_policies(controller->pid()))
      EXPECT_EQ(t.policy, 1) << "the controller's thread '" << t.name
                             << "' is not under SCHED_FIFO";
  }
  ASSERT_TRUE(watcher.send(Resume{}, 5s));

  // Driven for 0.2 s of simulation (every sample external, none refused), then silenced.
  StateSample in;
  const Sample& st = in.sample;
  std::uint64_t stopped_after = 0;
  // Bounded in the stream's own steps (2 s of simulation): a vehicle that is not external
  // by then is the declared failure.
  while (watcher.wait_state(in, 10s) && st.step < 20000) {
    if (st.step >= 2000 && st.mode == ControllerMode::kExternal) {
      controller->signal(SIGSTOP);
      stopped_after = st.step;
      break;
    }
  }
  ASSERT_GT(stopped_after, 0u) << "the controller never drove: " << slurp(dir / "server.log")
                               << slurp(dir / "control.log");
  // On to the first sample the internal cascade drove.
  std::uint64_t last_external = stopped_after, first_internal = 0;
  while (watcher.wait_state(in, 10s) && st.step < stopped_after + 20000) {
    if (st.mode == ControllerMode::kExternal) last_external = st.step;
    if (st.mode == ControllerMode::kSmc) {
      first_internal = st.step;
      break;
    }
  }
  const auto trip = wait_for_trip(watcher, 10s);
  controller->signal(SIGCONT);
  ASSERT_TRUE(trip) << slurp(dir / "server.log");
  ASSERT_GT(first_internal, 0u) << "no internal sample within 2 s of simulation of the silence: "
                                << slurp(dir / "server.log") << slurp(dir / "control.log");
  const auto counted = status_until(
      watcher, [](const ServerStatus& s) { return s.controller_fallbacks >= 1; }, 5s);
  ASSERT_TRUE(counted);
  std::printf(
      "%s; the stream: last external sample %llu, first internal %llu: the takeover "
      "%.1f ms of simulation after the last answer\n",
      trip->text.c_str(), static_cast<unsigned long long>(last_external),
      static_cast<unsigned long long>(first_internal),
      1e3 * 1e-4 * static_cast<double>(first_internal - trip->silent_since));
  // One trip, of this controller, by the count: no false trip while it drove.
  EXPECT_EQ(counted->controller_fallbacks, 1u)
      << "a live controller lost the vehicle before its silence: " << slurp(dir / "server.log");
  EXPECT_EQ(trip->controller, id);
  EXPECT_NE(slurp(dir / "server.log")
                .find("no valid answer for 20 publish periods (controller.watchdog_periods)"),
            std::string::npos)
      << slurp(dir / "server.log");
  // Exactly the default's periods after the last answer, which came no earlier than the
  // sample this watcher saw before it stopped the controller, less the count itself.
  EXPECT_EQ(trip->fallback_step - trip->silent_since, periods * stride) << trip->text;
  EXPECT_GE(trip->silent_since + periods * stride, stopped_after) << trip->text;
  // The stream: a row is the sample as published, before the answer to it; the fallback's
  // input acts from t_K and its mode shows from the next published sample, K + 10. Every
  // sample up to K was external, and the first internal one is the next exchange point.
  EXPECT_LE(last_external, trip->fallback_step);
  EXPECT_EQ(first_internal, trip->fallback_step + stride)
      << "the stream lost the samples after the trip (keep-last) or showed the takeover late";
  controller->signal(SIGTERM);
  controller->wait(10s);
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

TEST(Watchdog, LockstepAHungControllerLosesTheVehicleAtTheTimeoutAndIsRefusedLate) {
  // Alive but silent: nothing for the liveliness to see, no simulation time passes while the
  // loop waits; the wall-clock --controller-timeout is the outer bound.
  const int domain = 212;
  const auto dir = temp_dir("lockstep_hang");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "active.yaml", "--until", "inf", "--pace",
                       "lockstep", "--set", "controller.mode=external", "--paused",
                       "--controller-timeout", "0.3", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  FakeController fake(domain);
  ASSERT_TRUE(fake.ready()) << slurp(dir / "server.log");
  ASSERT_TRUE(state_readers_at_least(fake.client, 1, 10s));
  ASSERT_TRUE(fake.client.send(Resume{}, 5s));
  ASSERT_TRUE(fake.answer_until(500));
  const auto trip = wait_for_trip(fake.client, 10s);
  ASSERT_TRUE(trip) << slurp(dir / "server.log");
  EXPECT_EQ(trip->silent_since, 499u) << trip->text;
  EXPECT_EQ(trip->fallback_step, 500u) << trip->text;
  const auto counted = status_until(
      fake.client, [](const ServerStatus& s) { return s.controller_fallbacks == 1; }, 5s);
  ASSERT_TRUE(counted);
  EXPECT_EQ(counted->watchdog_trips, 0u) << "the timeout's, not the watchdog's";
  fake.client.send_actuator(500, ExternalCommand{});
  const auto refused = fake.client.await_ack(500, 5s);
  ASSERT_TRUE(refused);
  EXPECT_FALSE(refused->accepted);
  EXPECT_NE(refused->reason.find("too late: controller 'fake' lost vehicle 'car1' at step 500"),
            std::string::npos)
      << refused->reason;
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

TEST(Watchdog, AControllerWriterWithoutTheRequestedLivelinessAndDeadlineIsToldWhy) {
  // A writer with default liveliness and deadline (both infinite) offers less than the
  // command reader requests: DDS never matches them, and the writer's side says which policy.
  const int domain = 213;
  const auto dir = temp_dir("qos");
  ChildProcess server(SUSPD_PATH,
                      {"--scenario", kScenarios + "active.yaml", "--until", "inf", "--pace",
                       "lockstep", "--paused", "--domain", std::to_string(domain)},
                      (dir / "server.log").string());
  auto watcher = make_client(domain, "watcher", false);
  ASSERT_TRUE(watcher.wait_for_status(10s));
  dds::Participant p(domain);
  dds::Topic topic(p, dds::kActuatorTopic);
  // The command topic's QoS with both policies set explicitly to infinite (the topic's own
  // would otherwise fill them in).
  dds_qos_t* q = dds_create_qos();
  dds::apply_qos(q, dds::TopicKind::kActuator);
  dds_qset_deadline(q, DDS_INFINITY);
  dds_qset_liveliness(q, DDS_LIVELINESS_AUTOMATIC, DDS_INFINITY);
  // In car1's command partition, where the server reads (Cyclone takes a partition from the
  // publisher only).
  const std::string partition = dds::vehicle_partition("car1");
  const char* partitions[] = {partition.c_str()};
  dds_qos_t* pq = dds_create_qos();
  dds_qset_partition(pq, 1, partitions);
  const dds_entity_t publisher = dds_create_publisher(p.get(), pq, nullptr);
  dds_delete_qos(pq);
  ASSERT_GT(publisher, 0);
  const dds_entity_t plain = dds_create_writer(publisher, topic.get(), q, nullptr);
  dds_delete_qos(q);
  ASSERT_GT(plain, 0);
  std::string why;
  for (auto end = Clock::now() + 10s; why.empty() && Clock::now() < end;) {
    why = dds::incompatible_qos_text(plain);
    if (why.empty()) std::this_thread::sleep_for(5ms);
  }
  EXPECT_TRUE(why.find("DEADLINE") != std::string::npos ||
              why.find("LIVELINESS") != std::string::npos)
      << "'" << why << "'";
  EXPECT_EQ(dds::matched_count(plain, true), 0u);
  // The service's own controller writer offers what the reader requests: it matches.
  auto controller = make_client(domain, "controller", false);
  EXPECT_TRUE(controller.wait_for_actuator_reader(10s));
  EXPECT_EQ(controller.actuator_qos_problem(), "");
  server.signal(SIGTERM);
  EXPECT_EQ(server.wait(10s), 0);
}

}  // namespace
}  // namespace suspftc
