#pragma once
// Physical parameters of the vehicle and its electro-hydraulic actuators, SI units in the
// names. Defaults are model-reference §3 set A (reproduces the four constants the paper
// prints in its observer error dynamics) and the Lin & Kanellakopoulos hydraulic set (§4).
#include <array>
#include <string>

namespace suspftc {

using CornerArray = std::array<double, 4>;  // fr, fl, rr, rl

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

  double wheelbase_m() const { return cg_to_front_axle_m + cg_to_rear_axle_m; }
};

struct HydraulicParams {
  double alpha_n_m5 = 4.515e13;               // 4 beta_e / V_t
  double leakage_beta_per_s = 1.0;            // alpha * C_tp
  double flow_gamma = 1.545e9;                // alpha C_d w / sqrt(rho), N/(m^2.5 kg^0.5)
  double piston_area_m2 = 3.35e-4;            // S
  double supply_pressure_pa = 10342500;       // Ps (1500 psi)
  double spool_time_constant_s = 1.0 / 30.0;  // tau (ambiguous in sources, see reference §4)
  double spool_travel_limit_m = 0.01;  // |z_v| limit used to clip controller demands [suggested]
  // Passive mode opens a bypass between the chambers: the load pressure relaxes to zero
  // with this time constant and no actuator force acts (S*P == 0 on the body and wheel).
  double bypass_time_constant_s = 1e-3;  // [suggested]
};

struct PlantParams {
  VehicleParams vehicle;
  HydraulicParams hydraulic;
};

// Throws std::invalid_argument naming the first bad field, its value and what is expected:
// masses, inertias, stiffnesses, areas, supply pressure and time constants must be > 0,
// damping, leakage and lever arms >= 0, and nothing may be NaN or infinite.
void validate(const PlantParams& params);

}  // namespace suspftc
