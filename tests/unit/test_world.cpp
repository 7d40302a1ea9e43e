// World control without DDS (service/world.hpp): the command verbs and their budgets, reset,
// halting, the one check of a fault's values, the status it reports, and two bugs: the ftc
// flag the status showed was the World's own copy, blind to the scenario's timeline; and sim
// times in the answers printed as raw doubles (0.30000000000000004).
#include <gtest/gtest.h>

#include <limits>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/service/world.hpp"

namespace suspftc {
namespace {

// The passive car at a coarse sample period (cheap): 3 * 0.1 is 0.30000000000000004.
Scenario coarse(const std::string& extra = "") {
  return parse_scenario("sample_period_s: 0.1\n" + extra, "world-test.yaml");
}

void advance(World& w, int samples) {
  for (int i = 0; i < samples; ++i) {
    ASSERT_TRUE(w.may_advance());
    w.begin_step();
    ASSERT_TRUE(w.finish_step().ok);
  }
}

TEST(World, TheStatusFollowsTheSupervisorWhenTheTimelineSwitchesFtcOn) {
  // A heave breakdown at t = 0, fault tolerance switched on by the timeline at 0.2 s: the
  // supervisor substitutes from then on, and the status must say ftc is on.
  World w(coarse("ftc: {enabled: false, source: truth}\n"
                 "events:\n"
                 "  - {at_s: 0.0, fault: {sensor: heave, kind: breakdown}}\n"
                 "  - {at_s: 0.2, ftc: on}\n"),
          Pace::kFast, 1.0);
  advance(w, 2);
  EXPECT_FALSE(w.ftc_enabled());
  EXPECT_FALSE(w.status().ftc_enabled);
  advance(w, 2);  // samples 2 and 3: the event acted at sample 2 (t = 0.2 s)
  EXPECT_TRUE(w.sim().last_sample().ftc.heave_substituted) << "the supervisor substitutes";
  EXPECT_TRUE(w.ftc_enabled()) << "the world's flag disagrees with the supervisor";
  const ServerStatus st = w.status();
  EXPECT_TRUE(st.ftc_enabled);
  EXPECT_EQ(st.ftc_action, FtcAction::kHeaveObserver);
  // A command changes the same flag.
  EXPECT_TRUE(w.apply(SetFtc{false, 0.5, std::nullopt}).accepted);
  EXPECT_FALSE(w.status().ftc_enabled);
  EXPECT_EQ(w.status().detection_delay_s, 0.5);
}

TEST(World, AnswersPrintSimTimesAsSampleInstants) {
  World w(coarse(), Pace::kFast, 1.0);
  advance(w, 3);
  ASSERT_EQ(w.sim().time_s(), 3 * 0.1);  // 0.30000000000000004
  InjectFault f;
  f.spec.sensor = SensorId::kHeave;
  f.spec.kind = FaultKind::kOffset;
  f.spec.value = 0.01;
  const CommandResult r = w.apply(f);
  ASSERT_TRUE(r.accepted) << r.reason;
  EXPECT_EQ(r.reason, "fault heave offset from t = 0.3 s");
  EXPECT_EQ(r.effect_step, 3u);
  // A start that is no sample instant is the user's own number.
  f.start_now = false;
  f.spec.start_s = 0.45;
  EXPECT_EQ(w.apply(f).reason, "fault heave offset from t = 0.45 s");
  f.spec.start_s = 0.1;
  EXPECT_EQ(w.apply(f).reason,
            "fault.start_s = 0.1: in the past (sim time is 0.3 s); expected a time >= 0.3 s or "
            "'now'");
  EXPECT_EQ(w.apply(RunUntil{0.7000000000000001}).reason, "running until t = 0.7 s");
  EXPECT_EQ(w.apply(RunUntil{0.2}).reason,
            "run_until 0.2: expected a finite sim time after the current 0.3 s");
}

TEST(World, AFaultIsCheckedOnceByTheDomainsOwnValidation) {
  World w(coarse(), Pace::kFast, 1.0);
  InjectFault f;
  f.spec.sensor = SensorId::kPitch;
  f.spec.kind = FaultKind::kNoise;
  f.spec.sigma = -1.0;
  const CommandResult r = w.apply(f);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason, "fault.sigma = -1: expected a finite standard deviation > 0");
  f.start_now = false;
  f.spec.sigma = 1.0;
  f.spec.start_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(w.apply(f).reason, "fault.start_s = nan: expected a finite time >= 0 s");
  EXPECT_EQ(w.counters().commands_rejected, 2u);
  EXPECT_EQ(w.counters().commands_accepted, 0u);
}

TEST(World, StepRunUntilPauseAndResumeBudgets) {
  World w(coarse(), Pace::kRealtime, 2.0);
  w.start_paused();
  EXPECT_FALSE(w.may_advance());
  EXPECT_TRUE(w.status().paused);
  ASSERT_TRUE(w.apply(StepN{2}).accepted);
  advance(w, 2);
  EXPECT_FALSE(w.may_advance()) << "paused again once the budget is spent";
  EXPECT_EQ(w.sim().step_index(), 2u);
  EXPECT_FALSE(w.apply(StepN{0}).accepted);
  ASSERT_TRUE(w.apply(RunUntil{0.5}).accepted);
  advance(w, 3);
  EXPECT_FALSE(w.may_advance());
  EXPECT_EQ(w.sim().step_index(), 5u);
  ASSERT_TRUE(w.apply(Resume{}).accepted);
  EXPECT_TRUE(w.may_advance());
  ASSERT_TRUE(w.apply(Pause{}).accepted);
  EXPECT_FALSE(w.may_advance());
  const ServerStatus st = w.status();
  EXPECT_EQ(st.pace, Pace::kRealtime);
  EXPECT_EQ(st.rtf_target, 2.0);
  EXPECT_EQ(st.step, 5u);
  EXPECT_EQ(st.sample_period_s, 0.1);
  EXPECT_EQ(st.commands_accepted, 4u);
  EXPECT_EQ(st.commands_rejected, 1u);
  EXPECT_TRUE(w.apply(SetPace{Pace::kFast, std::nullopt}).accepted);
  EXPECT_EQ(w.status().rtf_target, 0.0);
  EXPECT_FALSE(w.apply(SetPace{Pace::kRealtime, -5.0}).accepted);
}

TEST(World, AHaltRefusesToAdvanceUntilAResetWhichKeepsTheLiveFtcSetting) {
  World w(coarse(), Pace::kFast, 1.0);
  advance(w, 2);
  ASSERT_TRUE(w.apply(SetFtc{true, 0.25, std::nullopt}).accepted);
  EXPECT_EQ(w.status().ftc_source, FtcSource::kDetector) << "the scenario's source (default)";
  const CommandResult to_truth = w.apply(SetFtc{true, std::nullopt, FtcSource::kTruth});
  ASSERT_TRUE(to_truth.accepted);
  EXPECT_EQ(to_truth.reason, "ftc on (source truth, detection delay 0.25 s)");
  EXPECT_EQ(w.status().ftc_source, FtcSource::kTruth);
  EXPECT_EQ(w.sim().ftc_source(), FtcSource::kTruth);
  w.halt("unexpected error at t = 0.2 s (step 2): disk full");
  EXPECT_TRUE(w.halted());
  EXPECT_FALSE(w.may_advance());
  EXPECT_TRUE(w.status().halted);
  const CommandResult r = w.apply(Resume{});
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason,
            "vehicle halted: unexpected error at t = 0.2 s (step 2): disk full; expected a reset "
            "first");
  ASSERT_TRUE(w.apply(Reset{99}).accepted);
  EXPECT_FALSE(w.halted());
  EXPECT_EQ(w.sim().step_index(), 0u);
  EXPECT_EQ(w.sim().scenario().seed, 99u);
  EXPECT_TRUE(w.ftc_enabled());
  EXPECT_EQ(w.detection_delay_s(), 0.25);
  EXPECT_EQ(w.status().ftc_source, FtcSource::kTruth) << "a live setting, as enabled is";
  EXPECT_FALSE(w.may_advance()) << "back at step 0, paused: a resume runs it";
  EXPECT_TRUE(w.apply(Resume{}).accepted);
  EXPECT_TRUE(w.may_advance());
}

TEST(World, ModeChangesTakeEffectAtTheNextSample) {
  World w(coarse(), Pace::kFast, 1.0);
  advance(w, 1);
  ASSERT_TRUE(w.apply(SetMode{ControllerMode::kSmc}).accepted);
  EXPECT_EQ(w.status().mode, ControllerMode::kPassive);
  w.begin_step();
  EXPECT_EQ(w.status().mode, ControllerMode::kSmc);
}

TEST(Authorization, SecurityOffLetsEveryoneRolesDecideOtherwise) {
  const Sender off;  // not authenticated: security is off
  for (auto ch : {CommandChannel::kFault, CommandChannel::kControl, CommandChannel::kActuator}) {
    EXPECT_FALSE(refusal(off, ch, "car1"));
  }
  EXPECT_EQ(by_sender(off), "");
  const Sender op{true, "operator", "operator", {}}, ctl{true, "ctl1", "controller", {}},
      viewer{true, "viewer", "viewer", {}}, daemon{true, "suspd", "suspd", {}},
      stranger{true, "", "", {}};
  EXPECT_FALSE(refusal(op, CommandChannel::kFault, "car1"));
  EXPECT_FALSE(refusal(op, CommandChannel::kControl, "car1"));
  EXPECT_EQ(refusal(op, CommandChannel::kActuator, "car1"),
            "identity 'operator' (role operator) may not send actuator commands; expected role "
            "controller");
  EXPECT_FALSE(refusal(ctl, CommandChannel::kActuator, "car1"));
  EXPECT_EQ(refusal(ctl, CommandChannel::kControl, "car1"),
            "identity 'ctl1' (role controller) may not send control commands; expected role "
            "operator");
  for (const Sender* s : {&viewer, &daemon, &stranger}) {
    for (auto ch : {CommandChannel::kFault, CommandChannel::kControl, CommandChannel::kActuator}) {
      EXPECT_TRUE(refusal(*s, ch, "car1")) << s->identity;
    }
  }
  EXPECT_NE(refusal(stranger, CommandChannel::kFault, "car1")
                ->find("not one of this server's identities"),
            std::string::npos);
  EXPECT_EQ(by_sender(op), " (by operator)");
}

TEST(Authorization, AnIdentityForSomeVehiclesCommandsThoseOnly) {
  Sender op1{true, "op1", "operator", std::vector<std::string>{"car1", "car3"}};
  const Sender all{true, "operator", "operator",
                   std::nullopt};  // the certificate names no vehicle: all
  for (const char* v : {"car1", "car3"}) {
    EXPECT_FALSE(refusal(op1, CommandChannel::kFault, v)) << v;
    EXPECT_FALSE(refusal(op1, CommandChannel::kControl, v)) << v;
  }
  EXPECT_EQ(refusal(op1, CommandChannel::kControl, "car2"),
            "identity 'op1' may not command vehicle 'car2'; its certificate grants vehicles "
            "car1, car3");
  EXPECT_TRUE(refusal(op1, CommandChannel::kFault, "car"));  // no prefix match
  for (const char* v : {"car1", "car2", "anything"}) {
    EXPECT_FALSE(refusal(all, CommandChannel::kFault, v)) << v;
  }
  // The role comes first: a controller for car1 still may not send control commands there.
  const Sender ctl1{true, "ctl1", "controller", std::vector<std::string>{"car1"}};
  EXPECT_FALSE(refusal(ctl1, CommandChannel::kActuator, "car1"));
  EXPECT_TRUE(refusal(ctl1, CommandChannel::kActuator, "car2"));
  EXPECT_NE(refusal(ctl1, CommandChannel::kControl, "car1")->find("expected role operator"),
            std::string::npos);
  // Security off: nothing is known of the sender, every vehicle as before.
  EXPECT_FALSE(refusal(Sender{}, CommandChannel::kFault, "car2"));
}

}  // namespace
}  // namespace suspftc

namespace suspftc {
namespace {

TEST(World, AnActuatorFaultIsAcknowledgedWithItsStepCheckedOnceAndClearedWithTheRest) {
  World w(coarse(), Pace::kFast, 1.0);
  advance(w, 3);
  InjectActuatorFault f;
  f.spec.actuator = ActuatorId::kRr;
  f.spec.kind = ActuatorFaultKind::kSupplyLoss;
  f.spec.value = 0.5;
  f.start_now = false;
  f.spec.start_s = 0.45;
  CommandResult r = w.apply(f);
  ASSERT_TRUE(r.accepted) << r.reason;
  EXPECT_EQ(r.reason, "fault actuator_rr supply_loss 0.5 from t = 0.45 s");
  EXPECT_EQ(r.effect_step, 5u);  // the first sample instant at or after 0.45 s
  EXPECT_EQ(r.effect_time_s, 0.5);
  // The domain's own check, against the plant's hydraulics.
  f.spec.kind = ActuatorFaultKind::kStuckSpool;
  f.spec.value = 0.5;
  r = w.apply(f);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason,
            "fault.value = 0.5: expected a spool position [m] within the stroke +-0.012 (omit it "
            "to freeze the spool where it is)");
  f.spec.start_s = 0.1;
  EXPECT_NE(w.apply(f).reason.find("in the past"), std::string::npos);
  // The status shows the faults in force at its step, the next sample.
  advance(w, 1);
  ASSERT_EQ(w.status().step, 4u);
  EXPECT_EQ(w.status().actuator_faults[2], 0u) << "step 4 is before the start";
  EXPECT_EQ(w.status().pending_actuator_faults[2],
            1u << static_cast<int>(ActuatorFaultKind::kSupplyLoss));
  advance(w, 1);  // sample 5 (t = 0.5 s) is the first with the fault acting
  ASSERT_EQ(w.status().step, 5u);
  EXPECT_EQ(w.status().actuator_faults[2], 1u << static_cast<int>(ActuatorFaultKind::kSupplyLoss));
  advance(w, 1);  // and it was measured with it
  EXPECT_EQ(w.sim().last_sample().actuator_faults[2],
            1u << static_cast<int>(ActuatorFaultKind::kSupplyLoss));
  EXPECT_EQ(w.status().pending_actuator_faults[2], 0u);
  // A sensor fault beside it; "clear all" ends both.
  InjectFault s;
  s.spec.sensor = SensorId::kHeave;
  s.spec.kind = FaultKind::kBreakdown;
  ASSERT_TRUE(w.apply(s).accepted);
  EXPECT_NE(w.status().faults[0], 0u) << "the status right after the inject has it";
  advance(w, 1);
  EXPECT_NE(w.status().faults[0], 0u);
  EXPECT_EQ(w.apply(ClearFault{}).reason, "cleared all faults");
  EXPECT_EQ(w.status().faults[0], 0u) << "the status right after the clear has it gone";
  EXPECT_EQ(w.status().actuator_faults[2], 0u);
  advance(w, 1);
  EXPECT_EQ(w.status().faults[0], 0u);
  EXPECT_EQ(w.status().actuator_faults[2], 0u);
}

}  // namespace
}  // namespace suspftc

namespace suspftc {
namespace {

TEST(World, FarFutureTimesAndFactorsBelowTheFloorAreRefusedNamingTheRange) {
  // inject --at 1e300 was acked for step 9223372036854775809 (the conversion overflowed), and
  // a pace of 1e-12 was taken (a sample's deadline years away).
  World w(coarse(), Pace::kRealtime, 1.0);
  InjectFault f;
  f.spec.sensor = SensorId::kHeave;
  f.spec.kind = FaultKind::kBreakdown;
  f.start_now = false;
  f.spec.start_s = 1e300;
  CommandResult r = w.apply(f);
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason,
            "fault.start_s = 1e+300: expected a finite sim time in [0, 1000000000] s (the "
            "horizon) or 'now'");
  r = w.apply(RunUntil{1e300});
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.reason,
            "run_until 1e+300: expected a sim time of at most 1000000000 s (the horizon)");
  for (double rtf : {1e-12, 1e-4, std::numeric_limits<double>::quiet_NaN(),
                     std::numeric_limits<double>::infinity(), 1001.0}) {
    r = w.apply(SetPace{Pace::kRealtime, rtf});
    EXPECT_FALSE(r.accepted) << rtf;
    EXPECT_NE(r.reason.find("expected a real-time factor in [0.001, 1000]"), std::string::npos)
        << r.reason;
  }
  EXPECT_TRUE(w.apply(SetPace{Pace::kRealtime, 1e-3}).accepted);
  EXPECT_EQ(w.rtf(), 1e-3);
  EXPECT_THROW(w.sim().steps_for(1e300), std::invalid_argument);
  EXPECT_EQ(w.sim().steps_for(1e9), 10'000'000'000ull);
}

TEST(World, ASamplePeriodOutsideItsRangeIsRefusedByTheLoader) {
  // 1e-300 was accepted (a run that never ends); 1e-30 with a publish rate made its stride 0.
  for (const char* ts : {"1e-300", "1e-30", "1e-7", "2", "0", "-1e-4"}) {
    try {
      parse_scenario(std::string("sample_period_s: ") + ts + "\n", "ts.yaml");
      ADD_FAILURE() << ts << " accepted";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find("expected a sample period in [1e-06, 1] s"),
                std::string::npos)
          << e.what();
    }
  }
  EXPECT_EQ(parse_scenario("sample_period_s: 1e-6\n", "ts.yaml").sample_period_s, 1e-6);
}

}  // namespace
}  // namespace suspftc
