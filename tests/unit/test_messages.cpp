// The wire conversion of every topic (dds/messages.hpp): from_msg(to_msg(x)) == x, with every
// field set to a value of its own; unknown enumeration values are errors with a reason, not
// defaults; a bad name reads the same wherever it comes from.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <optional>
#include <set>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/dds/messages.hpp"

namespace suspftc {
namespace {

// A sample whose every field differs from the others and from a default.
Sample distinct_sample() {
  Sample s;
  s.step = 123456789012ull;
  s.t_s = 12345.6789012;
  for (int i = 0; i < kNumStates; ++i) {
    s.x[i] = 0.1 * (i + 1) + 1e-13;
    s.y[i] = -0.2 * (i + 1) - 3e-14;
  }
  s.accel = {1.25, -2.5, 3.75};
  for (int i = 0; i < kNumCorners; ++i) {
    s.actuator_force_n[i] = 1000.0 * (i + 1);
    s.desired_force_n[i] = -1001.0 * (i + 1);
    s.servo_input_m[i] = 1e-3 * (i + 1);
    s.road_height_m[i] = 0.05 * (i + 1);
  }
  s.mode = ControllerMode::kExternal;
  s.estimate = {0.0125, -0.5};
  s.faults[0] = 0b1000001;
  s.faults[14] = 0b0000100;
  s.ftc = {FtcAction::kCritical, true, 0x4001, 0b0100, 0b0001};
  s.ftc.saturated_substituted = 0x4000;  // of `substituted`
  s.ftc.degraded_sensors = 0x0208;       // wheel_fr, force_rr: the safe mode's fields travel too
  s.ftc.corners_passive = 0b1000;
  s.ftc.axes_dropped = 0b010;
  s.ftc.car_passive = true;
  s.saturated_sensors = 0x4802;    // roll, spool_rl, force_rl at a limit of their range
  s.airborne = 0b1001;             // fr and rl in the air
  s.actuator_faults[2] = 0b10001;  // rr: stuck_spool and bypass
  s.actuator_faults[0] = 0b00100;  // fr: supply_loss
  return s;
}

void expect_equal(const Sample& a, const Sample& b) {
  EXPECT_EQ(a.step, b.step);
  EXPECT_EQ(a.t_s, b.t_s);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.accel.heave_m_s2, b.accel.heave_m_s2);
  EXPECT_EQ(a.accel.pitch_rad_s2, b.accel.pitch_rad_s2);
  EXPECT_EQ(a.accel.roll_rad_s2, b.accel.roll_rad_s2);
  EXPECT_EQ(a.actuator_force_n, b.actuator_force_n);
  EXPECT_EQ(a.desired_force_n, b.desired_force_n);
  EXPECT_EQ(a.servo_input_m, b.servo_input_m);
  EXPECT_EQ(a.road_height_m, b.road_height_m);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.estimate.z_m, b.estimate.z_m);
  EXPECT_EQ(a.estimate.zd_m_s, b.estimate.zd_m_s);
  EXPECT_EQ(a.faults, b.faults);
  EXPECT_EQ(a.ftc, b.ftc);
  EXPECT_EQ(a.saturated_sensors, b.saturated_sensors);
  EXPECT_EQ(a.airborne, b.airborne);
  EXPECT_EQ(a.actuator_faults, b.actuator_faults);
}

TEST(Messages, StateRoundTrips) {
  const StateSample x{"car-7", 2.5e-4, distinct_sample()};
  suspftc_msg_VehicleState m{};
  dds::to_msg(x, m);
  const Decoded<StateSample> back = dds::from_msg(m);
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->vehicle_id, x.vehicle_id);
  EXPECT_EQ(back->sample_period_s, x.sample_period_s);
  expect_equal(back->sample, x.sample);
}

TEST(Messages, ActuatorCommandRoundTrips) {
  for (const CommandLevel level : {CommandLevel::kValve, CommandLevel::kForce}) {
    const AnswerHeader h{"car-7", "ctl-3", 987654321987ull};
    ExternalCommand c;
    c.level = level;
    c.value << 1e-3, -2e-3, 3.5e3, -4.25e-7;
    suspftc_msg_ActuatorCommand m{};
    dds::to_msg(h, c, m);
    const IncomingAnswer back = dds::from_msg(m);
    EXPECT_EQ(back.header, h);
    ASSERT_TRUE(back.body) << back.body.error();
    EXPECT_EQ(back.body->level, c.level);
    EXPECT_EQ(back.body->value, c.value);
  }
}

// Every command alternative, on its own topic, with optional fields both set and unset.
std::vector<Command> every_command() {
  InjectFault full;
  full.spec.sensor = SensorId::kForceRl;
  full.spec.kind = FaultKind::kOutliers;
  full.spec.start_s = 1.2345;
  full.spec.duration_s = 0.5;
  full.spec.value = -0.75;
  full.spec.sigma = 0.125;
  full.spec.amplitude = 2.0e5;
  full.spec.rate_hz = 33.0;
  full.spec.seed = 0xFFFFFFFFFFFFFFFFull;  // a full 64-bit seed
  full.start_now = false;
  InjectFault bare;
  bare.spec.sensor = SensorId::kHeave;
  bare.spec.kind = FaultKind::kBreakdown;
  bare.start_now = true;
  InjectActuatorFault actuator_full;
  actuator_full.spec.actuator = ActuatorId::kRr;
  actuator_full.spec.kind = ActuatorFaultKind::kLeakage;
  actuator_full.spec.start_s = 0.5;
  actuator_full.spec.duration_s = 1.25;
  actuator_full.spec.value = 2000.0;
  actuator_full.start_now = false;
  InjectActuatorFault actuator_bare;
  actuator_bare.spec.actuator = ActuatorId::kFl;
  actuator_bare.spec.kind = ActuatorFaultKind::kBypass;
  return {full,
          bare,
          actuator_full,
          actuator_bare,
          ClearFault{std::nullopt, ActuatorId::kRl},
          ClearFault{SensorId::kSpoolFl, std::nullopt},
          ClearFault{},
          Pause{},
          Resume{},
          StepN{0xFFFFFFFFFFFFFFFFull},  // a count beyond what a double holds exactly
          StepN{1},
          RunUntil{3.25},
          Reset{18446744073709551557ull},  // the largest 64-bit prime: lost as a double
          Reset{},
          SetMode{ControllerMode::kPassive},
          SetMode{ControllerMode::kExternal},
          SetFtc{true, 0.05, FtcSource::kDetector},
          SetFtc{true, std::nullopt, FtcSource::kTruth},
          SetFtc{false, std::nullopt, std::nullopt},
          SetPace{Pace::kRealtime, 2.5},
          SetPace{Pace::kLockstep, std::nullopt}};
}

TEST(Messages, EveryCommandRoundTripsOnItsTopic) {
  const CommandHeader h{"car-7", 0xFEDCBA9876543210ull, "client-9"};
  for (const Command& c : every_command()) {
    const IncomingCommand back = [&] {
      if (is_fault_command(c)) {
        suspftc_msg_FaultCommand m{};
        dds::to_msg(h, c, m);
        return dds::from_msg(m);
      }
      suspftc_msg_ControlCommand m{};
      dds::to_msg(h, c, m);
      return dds::from_msg(m);
    }();
    EXPECT_EQ(back.header, h);
    ASSERT_TRUE(back.body) << "alternative " << c.index() << ": " << back.body.error();
    EXPECT_TRUE(*back.body == c) << "alternative " << c.index();
  }
}

TEST(Messages, AckEventAndStatusRoundTrip) {
  const CommandAck ack{{"car-7", 42, "client-9"}, {true, "fault heave offset", 4992, 0.4992}};
  suspftc_msg_CommandAck am{};
  dds::to_msg(ack, am);
  EXPECT_EQ(dds::from_msg(am), ack);

  const EventReport ev{"car-7", 77, 0.0077, "ftc -> heave->observer"};
  suspftc_msg_SimEventMsg em{};
  dds::to_msg(ev, em);
  EXPECT_EQ(dds::from_msg(em), ev);

  ServerStatus st;
  st.vehicle_id = "car-7";
  st.pace = Pace::kLockstep;
  st.rtf_target = 0.5;
  st.rtf_measured = 0.49;
  st.paused = true;
  st.halted = true;
  st.step = 1ull << 40;
  st.sim_time_s = 109951162.7776;
  st.sample_period_s = 1e-4;
  st.mode = ControllerMode::kSmc;
  st.ftc_enabled = true;
  st.detection_delay_s = 0.02;
  st.faults[3] = 0b0100000;
  st.actuator_faults[1] = 0b01010;  // fl: leakage and gain_loss
  st.ftc_action = FtcAction::kHeaveObserver;
  st.ftc_source = FtcSource::kDetector;
  st.overruns = 1;
  st.late_samples = 2;
  st.solver_steps = 3;
  st.solver_failures = 4;
  st.commands_accepted = 5;
  st.commands_rejected = 6;
  st.controller_fallbacks = 7;
  st.watchdog_trips = 5;  // of the 7
  st.external_controller = "ctl-3";
  st.state_readers = 21;
  st.server = {"host-b", 4321, 1'797'000'000'123'456'789};
  st.tyre_contact = TyreContact::kUnilateral;
  st.airborne_fraction = {0.364, 0.414, 0.0073, 0.0};
  st.tyre_load_rms_over_static = {0.93, 1.14, 0.61, 0.58};
  st.travel_peak_over_stroke = {2.2, 2.9, 1.21, 0.99};
  suspftc_msg_ServerStatus sm{};
  dds::to_msg(st, sm);
  const Decoded<ServerStatus> back = dds::from_msg(sm);
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(*back, st);
  // What no server sends is refused, naming the field.
  auto bad = sm;
  bad.tyre_contact = 2;
  EXPECT_NE(dds::from_msg(bad).error().find("tyre_contact: 2 is not a tyre contact"),
            std::string::npos);
  bad = sm;
  bad.airborne_fraction[2] = 1.5;
  EXPECT_NE(dds::from_msg(bad).error().find("airborne_fraction[rr]: 1.5 is not a fraction"),
            std::string::npos);
  bad = sm;
  bad.tyre_load_rms_over_static[1] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(
      dds::from_msg(bad).error().find("tyre_load_rms_over_static[fl]: nan is not a finite ratio"),
      std::string::npos)
      << dds::from_msg(bad).error();
  bad = sm;
  bad.travel_peak_over_stroke[3] = -1.0;
  EXPECT_NE(
      dds::from_msg(bad).error().find("travel_peak_over_stroke[rl]: -1 is not a finite ratio"),
      std::string::npos);
}

TEST(Messages, UnknownEnumerationValuesAreErrorsNotDefaults) {
  suspftc_msg_VehicleState m{};
  dds::to_msg(StateSample{"car1", 1e-4, distinct_sample()}, m);
  auto state_error = [](suspftc_msg_VehicleState bad) {
    const Decoded<StateSample> d = dds::from_msg(bad);
    return d ? std::string("(read)") : d.error();
  };
  auto bad = m;
  bad.controller_mode = 3;
  EXPECT_EQ(state_error(bad), "controller_mode = 3: expected 0 (passive), 1 (smc) or 2 (external)");
  bad = m;
  bad.ftc_action = 9;
  EXPECT_NE(state_error(bad).find("ftc_action = 9: expected 0 (off)"), std::string::npos);
  bad = m;
  bad.faults[2] = 0x80;  // no eighth fault kind
  EXPECT_EQ(state_error(bad), "faults[roll] = 0x80: expected fault-kind bits 0..6");
  bad = m;
  bad.ftc_critical = 0x8000;  // no sixteenth sensor
  EXPECT_NE(state_error(bad).find("ftc_critical = 0x8000"), std::string::npos);
  bad = m;
  bad.actuator_faults[3] = 0x20;  // no sixth actuator fault kind
  EXPECT_EQ(state_error(bad),
            "actuator_faults[actuator_rl] = 0x20: expected actuator fault-kind bits 0..4");
  bad = m;
  bad.ftc_reallocated = 0x10;  // no fifth corner
  EXPECT_EQ(state_error(bad), "ftc_reallocated = 0x10: expected corner bits 0..3");
  bad = m;
  bad.ftc_corners_passive = 0x10;
  EXPECT_EQ(state_error(bad), "ftc_corners_passive = 0x10: expected corner bits 0..3");
  bad = m;
  bad.ftc_axes_dropped = 0x08;
  EXPECT_NE(state_error(bad).find("ftc_axes_dropped = 0x08"), std::string::npos);
  bad = m;
  bad.ftc_saturated = 0x0002;  // not substituted
  EXPECT_NE(state_error(bad).find("ftc_saturated = 0x0002"), std::string::npos);
  bad = m;
  bad.ftc_action = 6;  // degraded: a value now
  EXPECT_EQ(state_error(bad), "(read)");
  bad = m;
  bad.ftc_action = 4;  // reallocated: a value now
  EXPECT_EQ(state_error(bad), "(read)");

  suspftc_msg_ServerStatus s{};
  dds::to_msg(ServerStatus{}, s);
  ASSERT_TRUE(dds::from_msg(s));
  auto sb = s;
  sb.controller_mode = 200;
  EXPECT_FALSE(dds::from_msg(sb));
  sb = s;
  dds::put_string(sb.pace, "warp");
  ASSERT_FALSE(dds::from_msg(sb));
  EXPECT_EQ(dds::from_msg(sb).error(),
            "pace: 'warp' is not a pace; expected one of: realtime, fast, lockstep");

  suspftc_msg_ActuatorCommand a{};
  a.level = 7;
  const IncomingAnswer ia = dds::from_msg(a);
  ASSERT_FALSE(ia.body);
  EXPECT_EQ(ia.body.error(), "level 7: expected 0 (valve) or 1 (force)");
}

TEST(Messages, CommandsAreReadNotValidated) {
  // Values are the World's to check, once: the conversion passes a negative sigma and a NaN
  // start on, and reads only names.
  suspftc_msg_FaultCommand f{};
  dds::put_string(f.sensor, "pitch");
  dds::put_string(f.kind, "noise");
  f.sigma = -1.0;
  f.start_s = std::nan("");
  const IncomingCommand in = dds::from_msg(f);
  ASSERT_TRUE(in.body) << in.body.error();
  const auto& inject = std::get<InjectFault>(*in.body);
  EXPECT_EQ(inject.spec.sigma, -1.0);
  EXPECT_TRUE(std::isnan(inject.spec.start_s));
}

TEST(Messages, AnActuatorFaultTravelsInTheSensorFieldAndRefusesWhatItDoesNotUse) {
  auto read = [](const char* target, const char* kind, auto&& tweak) {
    suspftc_msg_FaultCommand f{};
    dds::put_string(f.sensor, target);
    dds::put_string(f.kind, kind);
    tweak(f);
    return dds::from_msg(f).body;
  };
  const auto none = [](suspftc_msg_FaultCommand&) {};
  const auto ok = read("actuator_rr", "supply_loss", [](suspftc_msg_FaultCommand& f) {
    f.has_value = true;
    f.value = 0.5;
    f.start_now = true;
  });
  ASSERT_TRUE(ok) << ok.error();
  const auto& a = std::get<InjectActuatorFault>(*ok);
  EXPECT_EQ(a.spec.actuator, ActuatorId::kRr);
  EXPECT_EQ(a.spec.kind, ActuatorFaultKind::kSupplyLoss);
  EXPECT_EQ(a.spec.value, 0.5);
  // A value out of range is the World's to refuse; a field actuator faults do not have is
  // refused here, with the reason.
  const auto sigma =
      read("actuator_rr", "leakage", [](suspftc_msg_FaultCommand& f) { f.sigma = 3; });
  ASSERT_FALSE(sigma);
  EXPECT_EQ(sigma.error(), "fault.sigma = 3: not used by actuator faults; expected 0");
  const auto seeded =
      read("actuator_rr", "leakage", [](suspftc_msg_FaultCommand& f) { f.has_seed = true; });
  ASSERT_FALSE(seeded);
  EXPECT_NE(seeded.error().find("actuator faults are not random"), std::string::npos);
  const auto kind = read("actuator_rr", "breakdown", none);
  ASSERT_FALSE(kind);
  EXPECT_EQ(kind.error(),
            "fault.kind: 'breakdown' is not an actuator fault kind; expected one of: "
            "stuck_spool, leakage, supply_loss, gain_loss, bypass");
  const auto name = read("actuator_rx", "bypass", none);
  ASSERT_FALSE(name);
  EXPECT_EQ(name.error(),
            "fault.sensor: 'actuator_rx' is not an actuator; expected one of: actuator_fr, "
            "actuator_fl, actuator_rr, actuator_rl");
  // A sensor fault kind on a sensor reads as before.
  EXPECT_TRUE(read("heave", "breakdown", none));
}

TEST(Messages, ABadSensorNameReadsTheSameFromAScenarioACommandAndSusp) {
  const std::string wording = not_a_sensor("heavy");
  EXPECT_EQ(wording.rfind("'heavy' is not a sensor; expected one of: heave, pitch, roll, ", 0), 0u)
      << wording;
  // A command on the wire.
  suspftc_msg_FaultCommand f{};
  dds::put_string(f.sensor, "heavy");
  dds::put_string(f.kind, "breakdown");
  EXPECT_EQ(dds::from_msg(f).body.error(), "fault.sensor: " + wording);
  // A scenario file.
  try {
    parse_scenario("events:\n  - {at_s: 0.1, fault: {sensor: heavy, kind: breakdown}}\n", "s.yaml");
    FAIL() << "accepted";
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("events[0].fault.sensor: " + wording), std::string::npos) << what;
  }
  // A clear, where "all" is allowed too: the same wording, "all" first in the list.
  f.clear = true;
  EXPECT_EQ(dds::from_msg(f).body.error(), "fault.sensor: " + not_a_sensor("heavy", true));
  EXPECT_EQ(
      not_a_sensor("heavy", true).rfind("'heavy' is not a sensor; expected one of: all, heave", 0),
      0u);
  try {
    parse_scenario("events:\n  - {at_s: 0.1, clear: heavy}\n", "s.yaml");
    FAIL() << "accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("events[0].clear: " + not_a_sensor("heavy", true)),
              std::string::npos)
        << e.what();
  }
}

TEST(Messages, TheTopicTableNamesEveryTopicOnce) {
  std::set<std::string> names;
  for (const dds::TopicSpec* t : dds::kTopics) names.insert(t->name);
  EXPECT_EQ(names, (std::set<std::string>{"suspftc/state", "suspftc/actuator_command",
                                          "suspftc/fault_command", "suspftc/control_command",
                                          "suspftc/ack", "suspftc/event", "suspftc/status"}));
  EXPECT_EQ(&dds::TopicOf<suspftc_msg_VehicleState>::spec, &dds::kStateTopic);
}

TEST(ServerIdentity, IsDescribedByItsProcessHostAndClaimTime) {
  EXPECT_EQ(describe(ServerIdentity{"rig-2", 77, 1'797'600'000'000'000'000}),
            "suspd pid 77 on host 'rig-2', serving since 2026-12-18 13:20:00 UTC");
}

}  // namespace
}  // namespace suspftc
