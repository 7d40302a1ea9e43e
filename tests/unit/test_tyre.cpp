// The tyre contact (vehicle.tyre_contact): the paper's linear spring, bit for bit as before,
// and the unilateral tyre that carries the static wheel load and leaves the road.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/sim/simulation.hpp"
#include "suspftc/solvers/make_integrator.hpp"

namespace suspftc {
namespace {

std::string paper_path(const char* file) {
  return std::string(SUSPFTC_SOURCE_DIR) + "/scenarios/paper/" + file;
}

// FNV-1a over the bytes of what a sample carries of the plant: its true state, the body
// accelerations and the actuator forces (the road and the controller follow from them).
struct Fnv1a {
  std::uint64_t h = 1469598103934665603ull;
  void add(const void* p, std::size_t n) {
    const auto* b = static_cast<const unsigned char*>(p);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  }
};

std::uint64_t run_hash(const char* file, const std::vector<Override>& overrides,
                       std::uint64_t steps) {
  Simulation sim(load_scenario(paper_path(file), overrides));
  Fnv1a f;
  for (std::uint64_t k = 0; k <= steps; ++k) {
    const Sample& s = sim.begin_step();
    f.add(s.x.data(), sizeof(double) * kNumStates);
    const double acc[3] = {s.accel.heave_m_s2, s.accel.pitch_rad_s2, s.accel.roll_rad_s2};
    f.add(acc, sizeof acc);
    f.add(s.actuator_force_n.data(), sizeof(double) * kNumCorners);
    if (k < steps) {
      EXPECT_TRUE(sim.finish_step().ok);
    }
  }
  return f.h;
}

// The hashes of 1 s of the paper's passive and active runs, taken on the code before the
// tyre contact became a choice: the linear tyre stays the paper's model to the bit, with the
// key unset (the default) or set.
TEST(TyreContact, LinearIsBitIdenticalToTheModelBeforeTheChoiceSetOrUnset) {
  constexpr std::uint64_t kPassive = 0xff17cd85589e8bb9ull, kActive = 0x087b006cabdba354ull;
  const std::vector<Override> linear = {{"vehicle.tyre_contact", "linear"}};
  EXPECT_EQ(run_hash("passive.yaml", {}, 10000), kPassive);
  EXPECT_EQ(run_hash("active.yaml", {}, 10000), kActive);
  EXPECT_EQ(run_hash("passive.yaml", linear, 10000), kPassive);
  EXPECT_EQ(run_hash("active.yaml", linear, 10000), kActive);
  // And the unilateral tyre is another model on this road.
  EXPECT_NE(run_hash("passive.yaml", {{"vehicle.tyre_contact", "unilateral"}}, 10000), kPassive);
}

TEST(TyreContact, TheStaticWheelLoadIsTheLeverRuleShareOfTheWeightPlusTheWheel) {
  const VehicleParams v;  // M 1500 kg, a 1.4, b 1.7, c = d = 0.75 m, m_u 59 kg, g 9.81
  const CornerArray f = static_wheel_load_n(v);
  // Front: 1500 * 9.81 * 1.7 / 3.1 / 2 + 59 * 9.81 = 4034.76 + 578.79; rear with 1.4 / 3.1.
  EXPECT_NEAR(f[0], 4613.55, 0.01);
  EXPECT_NEAR(f[1], 4613.55, 0.01);
  EXPECT_NEAR(f[2], 3901.53, 0.01);
  EXPECT_NEAR(f[3], 3901.53, 0.01);
  // The four carry the car's whole weight.
  EXPECT_NEAR(f[0] + f[1] + f[2] + f[3], (1500.0 + 4 * 59.0) * 9.81, 1e-9);
  // Off-centre: the right wheels carry d / (c + d) of their axle's share.
  VehicleParams w;
  w.cg_to_right_wheels_m = 0.5;
  w.cg_to_left_wheels_m = 1.0;
  const CornerArray g = static_wheel_load_n(w);
  EXPECT_NEAR(g[0] - 59 * 9.81, 2.0 * (g[1] - 59 * 9.81), 1e-9);
}

TEST(TyreContact, TheKeyIsCheckedAndTheModelHasNoTyre) {
  const std::string file = paper_path("passive.yaml");
  EXPECT_EQ(load_scenario(file).plant.vehicle.tyre_contact, TyreContact::kLinear);
  EXPECT_EQ(
      load_scenario(file, {{"vehicle.tyre_contact", "unilateral"}}).plant.vehicle.tyre_contact,
      TyreContact::kUnilateral);
  try {
    load_scenario(file, {{"vehicle.tyre_contact", "bouncy"}});
    FAIL() << "accepted";
  } catch (const ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("vehicle.tyre_contact"), std::string::npos) << m;
    EXPECT_NE(m.find("linear, unilateral"), std::string::npos) << m;
  }
  try {
    load_scenario(file, {{"model.vehicle.tyre_contact", "unilateral"}});
    FAIL() << "accepted";
  } catch (const ScenarioError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("model.vehicle.tyre_contact"), std::string::npos) << m;
    EXPECT_NE(m.find("the model has no tyre"), std::string::npos) << m;
  }
  EXPECT_THROW(load_scenario(file, {{"vehicle.gravity_m_s2", "0"}}), ScenarioError);
}

// A quarter car: the plant's own wheel equation with the body held still (its rows of f set
// to 0, as for an infinitely heavy body) and no damping, on a flat road (z_r = 0). The wheel
// starts pushed down by A = 5 cm and is let go.
class QuarterCar final : public OdeRhs {
 public:
  explicit QuarterCar(const Plant& plant) : plant_(plant) {}
  bool evaluate(double, const State& x, State& xdot) const noexcept override {
    PlantInput passive;
    passive.actuators_engaged = false;
    plant_.derivatives(x, passive, Vector4::Zero(), xdot);
    for (int i = idx::kHeave; i <= idx::kRollRate; ++i) xdot[i] = 0.0;
    return all_finite(xdot);
  }
  int num_switches() const noexcept override { return plant_.unilateral_tyres() ? 4 : 0; }
  bool switches(double, const State& x, double* g) const noexcept override {
    plant_.contact_switches(x, Vector4::Zero(), g);
    return true;
  }

 private:
  const Plant& plant_;
};

// By hand, for the front wheel (k_s = 35 000 N/m, k_u = 190 000 N/m, m_u = 59 kg, F_static =
// 4613.55 N). On the road z_u = -A cos(w t), w = sqrt((k_s + k_u) / m_u) = 61.75 rad/s, and the
// contact force N = F_static - k_u z_u = F_static + k_u A cos(w t) reaches 0 at
//   t_off = acos(-F_static / (k_u A)) / w = 33.65 ms,
// where z* = F_static / k_u and v* = A w sin(w t_off). In the air the wheel swings about
// -F_static / k_s at w_f = sqrt(k_s / m_u): z_u - z* = D (cos(w_f s) - 1) + (v* / w_f) sin(w_f s)
// with D = z* + F_static / k_s, back at z* (it lands) after s = 2 atan(v* / (w_f D)) / w_f.
TEST(TyreContact, AQuarterCarLeavesTheRoadAndLandsWhenTheHandCalculationSays) {
  PlantParams p;
  p.vehicle.tyre_contact = TyreContact::kUnilateral;
  p.vehicle.suspension_damping_n_s_m = {0.0, 0.0, 0.0, 0.0};
  const Plant plant(p);
  const double ks = 35000.0, ku = 190000.0, mu = 59.0, amp = 0.05;
  const double fs = plant.static_wheel_load_n()[0];
  const double w = std::sqrt((ks + ku) / mu), wf = std::sqrt(ks / mu);
  const double t_off = std::acos(-fs / (ku * amp)) / w;
  const double z_star = fs / ku, v_star = amp * w * std::sin(w * t_off);
  const double d = z_star + fs / ks;
  const double t_land = t_off + 2.0 * std::atan(v_star / (wf * d)) / wf;
  ASSERT_NEAR(t_off, 0.03365, 5e-5);
  ASSERT_NEAR(t_land - t_off, 0.0507, 2e-4);

  const QuarterCar rhs(plant);
  for (IntegratorKind kind :
       {IntegratorKind::kBs32, IntegratorKind::kDopri5, IntegratorKind::kCvode}) {
    SolverOptions o;
    o.kind = kind;
    o.relative_tolerance = kind == IntegratorKind::kCvode ? 1e-10 : 1e-6;
    auto integ = make_integrator(rhs, o);
    State x = State::Zero();
    x[idx::unsprung_height(0)] = -amp;
    integ->reset(0.0, x);
    const double ts = 1e-4;
    double off_s = NAN, land_s = NAN, flight_err_m = 0.0;
    for (int k = 1; k <= 1500; ++k) {
      ASSERT_TRUE(integ->advance_to(k * ts, x).ok);
      const bool air = plant.airborne_mask(x, Vector4::Zero()) & 1u;
      if (air && std::isnan(off_s)) off_s = k * ts;
      if (!air && !std::isnan(off_s) && std::isnan(land_s)) land_s = k * ts;
      if (air && std::isnan(land_s)) {  // in the air: the closed form
        const double s = k * ts - t_off;
        const double z = z_star + d * (std::cos(wf * s) - 1.0) + v_star / wf * std::sin(wf * s);
        flight_err_m = std::max(flight_err_m, std::abs(x[idx::unsprung_height(0)] - z));
      }
    }
    const char* name = kind == IntegratorKind::kCvode ? "cvode" : "explicit pair";
    // The first sample in the air is the one after t_off, the first back on the road the one
    // after t_land.
    EXPECT_NEAR(off_s, std::ceil(t_off / ts) * ts, 1e-9) << name;
    EXPECT_NEAR(land_s, std::ceil(t_land / ts) * ts, 1e-9) << name;
    EXPECT_LT(flight_err_m, 1e-6) << name;
    // CVODE stopped at the lift-off and at the landing (its root events).
    if (kind == IntegratorKind::kCvode) {
      EXPECT_EQ(integ->stats().switch_events, 2);
    }
  }
}

struct RunFigures {
  Vector3 rms, peak;
  std::array<double, kNumCorners> airborne{};
  std::int64_t switch_events = 0;
};

RunFigures run_figures(const char* file, std::vector<Override> overrides) {
  Simulation sim(load_scenario(paper_path(file), overrides));
  const std::uint64_t n = sim.steps_for(sim.scenario().duration_s);
  for (std::uint64_t k = 0; k <= n; ++k) {
    sim.begin_step();
    if (k < n) {
      EXPECT_TRUE(sim.finish_step().ok) << file << " step " << k;
    }
  }
  RunFigures f;
  f.rms = sim.run_stats().accel_rms();
  f.peak = sim.run_stats().accel_peak;
  for (int c = 0; c < kNumCorners; ++c) f.airborne[c] = sim.run_stats().airborne_fraction(c);
  f.switch_events = sim.integrator_stats().switch_events;
  return f;
}

// The one-step pairs (bs32, the default, and dopri5, each at the default rtol 1e-6: their
// error test shortens the step across each contact change, no event) against CVODE at rtol
// 1e-10 with a root event at each, on the paper's 4 s: the RMS and peak body accelerations and
// each wheel's airborne fraction within 1 % (the work-precision study's unilateral row).
// Measured on the passive car, whose front wheels leave the road (CVODE: RMS 5.5261 / 6.6063 /
// 5.5631, peak 10.230 / 14.462 / 13.800, airborne 0.3641 / 0.4143 / 0.0073 / 0): the worst
// relative error of the six accelerations is 8.6e-8 for bs32 and 2.2e-8 for dopri5 (active:
// 3.1e-7, 4.1e-7), and the airborne fractions agree to four digits.
TEST(TyreContact, UnilateralAgreesWithTightCvodeWithinOnePercent) {
  for (const char* file : {"passive.yaml", "active.yaml"}) {
    const std::vector<Override> uni = {{"vehicle.tyre_contact", "unilateral"}};
    std::vector<Override> tight = uni;
    tight.push_back({"solver.kind", "cvode"});
    tight.push_back({"solver.relative_tolerance", "1e-10"});
    const RunFigures ref = run_figures(file, tight);
    // The passive car leaves the road (CVODE stopped at each change); the active one does not.
    if (std::string(file) == "passive.yaml") {
      EXPECT_GT(ref.switch_events, 0);
      EXPECT_GT(ref.airborne[0], 0.3);
    }
    std::printf(
        "%s cvode 1e-10: rms %.4f %.4f %.4f, peak %.3f %.3f %.3f, airborne %.4f %.4f %.4f %.4f\n",
        file, ref.rms[0], ref.rms[1], ref.rms[2], ref.peak[0], ref.peak[1], ref.peak[2],
        ref.airborne[0], ref.airborne[1], ref.airborne[2], ref.airborne[3]);
    for (const char* kind : {"bs32", "dopri5"}) {
      std::vector<Override> explicit_pair = uni;
      explicit_pair.push_back({"solver.kind", kind});
      const RunFigures a = run_figures(file, explicit_pair);
      double worst = 0.0;
      for (int i = 0; i < 3; ++i) {
        EXPECT_NEAR(a.rms[i], ref.rms[i], 0.01 * ref.rms[i])
            << file << " " << kind << " rms axis " << i;
        EXPECT_NEAR(a.peak[i], ref.peak[i], 0.01 * ref.peak[i])
            << file << " " << kind << " peak axis " << i;
        worst = std::max(
            {worst, std::abs(a.rms[i] / ref.rms[i] - 1), std::abs(a.peak[i] / ref.peak[i] - 1)});
      }
      for (int c = 0; c < kNumCorners; ++c) {
        EXPECT_NEAR(a.airborne[c], ref.airborne[c], 0.01 * ref.airborne[c])
            << file << " " << kind << " airborne " << kCornerNames[c];
      }
      std::printf(
          "%s %s: rms %.4f %.4f %.4f, airborne %.4f %.4f %.4f %.4f; worst relative error of the "
          "accelerations %.2e\n",
          file, kind, a.rms[0], a.rms[1], a.rms[2], a.airborne[0], a.airborne[1], a.airborne[2],
          a.airborne[3], worst);
    }
  }
}

// The point: on the paper's road the passive car's wheels leave the road.
TEST(TyreContact, ThePassiveCarOnThePapersRoadLeavesTheRoadAndSaysSo) {
  Simulation sim(
      load_scenario(paper_path("passive.yaml"), {{"vehicle.tyre_contact", "unilateral"}}));
  const std::uint64_t n = sim.steps_for(4.0);
  std::uint8_t last = 0;
  int left = 0, landed = 0;
  for (std::uint64_t k = 0; k <= n; ++k) {
    const Sample& s = sim.begin_step();
    // An event at exactly the samples where a wheel's bit changes, naming the wheel.
    std::uint8_t seen = 0;
    for (const SimEvent& e : sim.events()) {
      if (e.type != SimEvent::Type::kWheelLeftRoad && e.type != SimEvent::Type::kWheelLanded)
        continue;
      EXPECT_EQ(e.step, k);
      const bool up = e.type == SimEvent::Type::kWheelLeftRoad;
      EXPECT_EQ(((s.airborne >> e.wheel) & 1u) != 0, up) << k;
      seen = static_cast<std::uint8_t>(seen | (1u << e.wheel));
      (up ? left : landed)++;
      EXPECT_NE(describe(e).find(kCornerNames[e.wheel]), std::string::npos);
    }
    EXPECT_EQ(seen, s.airborne ^ last) << k;
    last = s.airborne;
    // In the air the tyre carries nothing: its load is -F_static.
    for (int c = 0; c < kNumCorners; ++c) {
      if (s.airborne & (1u << c)) {
        EXPECT_EQ(s.tyre_load_n[c], -sim.plant().static_wheel_load_n()[c]);
      }
    }
    if (k < n) {
      ASSERT_TRUE(sim.finish_step().ok);
    }
  }
  EXPECT_GT(left, 0);
  EXPECT_GT(landed, 0);
  // The front wheels are in the air for over a third of the run (36 % fr, 41 % fl: the roll
  // the right-left difference drives lifts the left), the rear ones hardly.
  EXPECT_GT(sim.run_stats().airborne_fraction(0), 0.3);
  EXPECT_GT(sim.run_stats().airborne_fraction(1), 0.3);
  // The linear tyre never leaves the road, but it counts the samples where it pulls.
  Simulation lin(load_scenario(paper_path("passive.yaml")));
  for (std::uint64_t k = 0; k <= n; ++k) {
    EXPECT_EQ(lin.begin_step().airborne, 0);
    if (k < n) {
      ASSERT_TRUE(lin.finish_step().ok);
    }
  }
  EXPECT_GT(lin.run_stats().tyre_pulling_samples[0], 0);
  EXPECT_EQ(lin.run_stats().airborne_samples[0], 0);
}

}  // namespace
}  // namespace suspftc

namespace suspftc {
namespace {

std::array<double, kNumCorners> hop_damping(const std::string& yaml) {
  Simulation sim(parse_scenario(yaml, "hop test"));
  const std::uint64_t n = sim.steps_for(sim.scenario().duration_s);
  for (std::uint64_t k = 0; k <= n; ++k) {
    sim.begin_step();
    if (k < n) {
      EXPECT_TRUE(sim.finish_step().ok);
    }
  }
  std::array<double, kNumCorners> z{};
  for (int c = 0; c < kNumCorners; ++c) z[c] = sim.run_stats().hop[c].damping_ratio;
  return z;
}

// The wheel hop's damping from its decay after a 5 cm bump. With the body held nearly still
// (a 1000 t body) the wheel is a quarter car on a fixed body, whose damping ratio is by hand
// zeta = c_s / (2 sqrt((k_s + k_u) m_u)): 1000 / (2 sqrt(225 000 * 59)) = 0.1372 at the front,
// 1100 / (2 sqrt(228 000 * 59)) = 0.1500 at the rear. The car's own body couples in a little.
TEST(RoadHolding, TheWheelHopDampingAfterABumpIsTheQuarterCarsByHand) {
  const std::string bump =
      "name: bump\nduration_s: 1.0\nroad: {kind: bump, shape: cosine, height_m: 0.05, start_s: "
      "0.2, length_m: 2.0, speed_m_s: 20.0}\ncontroller: {mode: passive}\n";
  const auto still = hop_damping(
      bump +
      "vehicle: {sprung_mass_kg: 1.0e6, pitch_inertia_kg_m2: 1.44e6, roll_inertia_kg_m2: "
      "3.07e5}\n");
  const double front = 1000.0 / (2.0 * std::sqrt(225000.0 * 59.0));
  const double rear = 1100.0 / (2.0 * std::sqrt(228000.0 * 59.0));
  EXPECT_NEAR(still[0], front, 0.03 * front);
  EXPECT_NEAR(still[1], front, 0.03 * front);
  EXPECT_NEAR(still[2], rear, 0.03 * rear);
  EXPECT_NEAR(still[3], rear, 0.03 * rear);
  const auto car = hop_damping(bump);
  EXPECT_NEAR(car[0], front, 0.15 * front);
  EXPECT_NEAR(car[2], rear, 0.15 * rear);
  std::printf("hop damping: body still %.4f %.4f, the car %.4f %.4f (by hand %.4f %.4f)\n",
              still[0], still[2], car[0], car[2], front, rear);
  // A road that never stands still gives none.
  EXPECT_TRUE(std::isnan(hop_damping("name: sine\nduration_s: 1.0\n")[0]));
}

}  // namespace
}  // namespace suspftc
