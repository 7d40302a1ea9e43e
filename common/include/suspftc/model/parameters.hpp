#pragma once
// Physical parameters of the vehicle and its electro-hydraulic actuators, SI units in the
// names. Defaults are model-reference §3 set A (reproduces the four constants the paper
// prints in its observer error dynamics) and the Lin & Kanellakopoulos hydraulic set (§4).
#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace suspftc {

using CornerArray = std::array<double, 4>;  // fr, fl, rr, rl

// How the tyre meets the road (vehicle.tyre_contact).
//   kLinear:     the paper's tyre, a linear spring that pulls as well as pushes: the wheel's
//                tyre force deviates from the static load by k_u (z_r - z_u) without bound.
//   kUnilateral: the tyre only pushes. Its total contact force is
//                    N_ij = max(0, F_static,ij + k_u,ij (z_r,ij - z_u,ij)),
//                F_static,ij being the static wheel load (static_wheel_load_n), and the wheel is
//                free in the air (no force from the road) while F_static + k_u (z_r - z_u) < 0.
// Sign convention: N > 0 pushes the wheel up; z, z_u, z_r are positive up and deviations from
// static equilibrium, so the wheel's equation carries N - F_static (gravity and the springs'
// preload, which the deviation form leaves out, cancel F_static at rest).
enum class TyreContact : std::uint8_t { kLinear = 0, kUnilateral = 1 };
std::string_view to_string(TyreContact contact);

struct VehicleParams {
  double sprung_mass_kg = 1500.0;                                               // M
  double pitch_inertia_kg_m2 = 2160.0;                                          // Iyy
  double roll_inertia_kg_m2 = 460.0;                                            // Ixx
  double cg_to_front_axle_m = 1.4;                                              // a
  double cg_to_rear_axle_m = 1.7;                                               // b
  double cg_to_right_wheels_m = 0.75;                                           // c [suggested]
  double cg_to_left_wheels_m = 0.75;                                            // d [suggested]
  CornerArray suspension_stiffness_n_m = {35000.0, 35000.0, 38000.0, 38000.0};  // k_s,ij
  CornerArray suspension_damping_n_s_m = {1000.0, 1000.0, 1100.0, 1100.0};      // c_s,ij
  CornerArray unsprung_mass_kg = {59.0, 59.0, 59.0, 59.0};                      // m_u,ij
  CornerArray tyre_stiffness_n_m = {190000.0, 190000.0, 190000.0, 190000.0};    // k_u,ij
  TyreContact tyre_contact = TyreContact::kLinear;  // the paper's tyre unless set
  // The suspension's stroke, |z_s - z_u| from static: what the peak travel is reported against
  // (no bump stop is modelled) [suggested: a passenger car's +-10 cm rattle space].
  double suspension_stroke_m = 0.1;
  // g: only the static wheel loads use it (the linear model, in deviations, has no gravity).
  double gravity_m_s2 = 9.81;

  double wheelbase_m() const { return cg_to_front_axle_m + cg_to_rear_axle_m; }
  bool operator==(const VehicleParams&) const = default;
};

// The static load F_static,ij on each tyre [N], > 0 (fr, fl, rr, rl): the corner's share of the
// body's weight M g by the lever rule, front-rear b / L and a / L, right-left d / (c + d) and
// c / (c + d) (half each when c + d = 0), plus the wheel's own weight m_u,ij g. The lever rule
// is the springs' preload that holds the body level at rest: with four springs the split is
// statically indeterminate, and this is the preload the deviation model implies (the body's
// equilibrium is at z = theta = phi = 0 and the wheels' at z_u = z_r = 0). The reference set
// gives 4614 N front, 3902 N rear (4258 N on average).
CornerArray static_wheel_load_n(const VehicleParams& v);

struct HydraulicParams {
  double alpha_n_m5 = 4.515e13;               // 4 beta_e / V_t
  double leakage_beta_per_s = 1.0;            // alpha * C_tp
  double flow_gamma = 1.545e9;                // alpha C_d w / sqrt(rho), N/(m^2.5 kg^0.5)
  double piston_area_m2 = 3.35e-4;            // S
  double supply_pressure_pa = 10342500;       // Ps (1500 psi)
  double spool_time_constant_s = 1.0 / 30.0;  // tau (ambiguous in sources, see reference §4)
  double spool_travel_limit_m = 0.01;  // |z_v| limit used to clip controller demands [suggested]
  // The hardware's own limits, none of which the paper's experiments reach (README, "The
  // model"); they bound what a fault or an external controller can do to the actuator.
  // Servo input range: u is the spool position the valve would settle at, and layer 3 asks for
  // up to 0.31 m of it (31x the travel) to move a 33 ms spool at the pace of its 1 ms demand
  // filter. The limit bounds the spool speed to (0.5 + 0.012) m / tau = 15 m/s [suggested].
  double servo_input_limit_m = 0.5;
  // Mechanical end stops of the spool: |z_v| does not exceed the stroke. It leaves 20 % of the
  // travel limit for the layer-3 lag overshoot (1.094 cm at most in the paper's runs). Near a
  // stop the spool closes on it no faster than (stroke - |z_v|) / spool_stop_time_constant_s:
  // at the fastest input-driven speed, 15 m/s, that acts within the last 0.3 mm only [suggested].
  double spool_stroke_m = 0.012;
  double spool_stop_time_constant_s = 2e-5;
  // Cross-port relief valves: beyond relief_pressure_ratio * Ps the load pressure is bled at
  // relief_flow_gain_per_s per Pa of excess (0: no relief valves). A closed valve on a moving
  // piston is a 5 MN/m oil column; with the spool blinded by a faulty LVDT it pumped |P| to 6 Ps.
  // The gain holds a 2 m/s piston stroke (alpha S v = 3e10 Pa/s) within 0.1 Ps of the setting;
  // the setting is clear of the 1.35 Ps that piston pumping reaches in Fig. 7 [suggested].
  double relief_pressure_ratio = 1.5;
  double relief_flow_gain_per_s = 3e4;
  // Passive mode opens a bypass between the chambers: the load pressure relaxes to zero
  // with this time constant and no actuator force acts (S*P == 0 on the body and wheel).
  double bypass_time_constant_s = 1e-3;  // [suggested]
  bool operator==(const HydraulicParams&) const = default;
};

struct PlantParams {
  VehicleParams vehicle;
  HydraulicParams hydraulic;
  bool operator==(const PlantParams&) const = default;
};

// The parameter groups a model's error is stated in (robust fault detection, model error):
//   masses:     sprung mass, pitch and roll inertias, the four unsprung masses;
//   springs:    the four suspension stiffnesses;
//   dampers:    the four suspension damping coefficients;
//   tyres:      the four tyre stiffnesses;
//   hydraulics: alpha (4 beta_e / V_t), the leakage beta, the flow gain gamma and the spool
//               time constant tau (the geometry, S, the supply and the limits are known).
enum class ParamGroup : std::uint8_t { kMasses = 0, kSprings, kDampers, kTyres, kHydraulics };
inline constexpr int kNumParamGroups = 5;
inline constexpr std::array<std::string_view, kNumParamGroups> kParamGroupNames = {
    "masses", "springs", "dampers", "tyres", "hydraulics"};

// One fraction per group: the model's parameters of that group are each within
// +/- fraction of the car's (0.1: 10 %). What the designer allows for (Scenario's
// model.uncertainty, read by the detector's thresholds) or what a study sets (model.error).
struct GroupFractions {
  std::array<double, kNumParamGroups> fraction{};
  double operator[](ParamGroup g) const { return fraction[static_cast<int>(g)]; }
  double& operator[](ParamGroup g) { return fraction[static_cast<int>(g)]; }
  bool any() const {
    for (double f : fraction)
      if (f != 0.0) return true;
    return false;
  }
  bool operator==(const GroupFractions&) const = default;
};
using ModelUncertainty = GroupFractions;  // each fraction >= 0: a bound

// Every parameter of `group` times (1 + fraction): the model of a car whose group is off by
// that fraction. A fraction of 0 returns the parameters unchanged, bit for bit.
PlantParams scaled(const PlantParams& params, ParamGroup group, double fraction);
// All five groups at once, each by its own fraction (signed).
PlantParams scaled(const PlantParams& params, const GroupFractions& fractions);

// Throws std::invalid_argument naming the first bad field, its value and what is expected:
// masses, inertias, stiffnesses, areas, supply pressure and time constants must be > 0,
// damping, leakage and lever arms >= 0, and nothing may be NaN or infinite.
void validate(const PlantParams& params);

}  // namespace suspftc
