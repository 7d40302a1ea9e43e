#pragma once
// State, input and output layout of the 22-state full-vehicle active suspension
// (Chamseddine, Noura, Ouladsine), in the paper's order x1..x22.
//
// Conventions (model-reference §2.2):
//   - Corners are taken in the order fr, fl, rr, rl (front/rear, right/left).
//   - z is positive up; every variable is a deviation from static equilibrium (no gravity).
//   - theta > 0 raises the front (nose up); phi > 0 raises the left side.
//   - Lever arms: lx = +a (front), -b (rear); ly = -c (right), +d (left).
//   - P_ij > 0 pushes the body up with force S * P_ij.
// All quantities are SI: m, m/s, Pa, rad, rad/s.
#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <string_view>

namespace suspftc {

inline constexpr int kNumStates = 22;
inline constexpr int kNumCorners = 4;

using State = Eigen::Matrix<double, kNumStates, 1>;
using Vector4 = Eigen::Matrix<double, kNumCorners, 1>;
using Vector3 = Eigen::Matrix<double, 3, 1>;

// v.allFinite() in one vectorised pass, for the integrators' per-stage check: v_i * 0 is +-0
// for a finite v_i and NaN for an infinite or NaN one, and one NaN makes the sum NaN.
// (Eigen's allFinite() tests the states one by one.) Not under -ffast-math, which may fold
// v_i * 0 to 0; the project never builds with it.
inline bool all_finite(const State& v) {
  return (v.array() * 0.0).sum() == 0.0;
}

enum class Corner : int { kFrontRight = 0, kFrontLeft = 1, kRearRight = 2, kRearLeft = 3 };
inline constexpr std::array<std::string_view, kNumCorners> kCornerNames = {"fr", "fl", "rr", "rl"};

// Zero-based indices into State. Per corner i (0..3): four consecutive states.
namespace idx {
constexpr int unsprung_height(int corner) {
  return 4 * corner + 0;
}  // z_u,ij [m]
constexpr int unsprung_velocity(int corner) {
  return 4 * corner + 1;
}  // dz_u,ij [m/s]
constexpr int load_pressure(int corner) {
  return 4 * corner + 2;
}  // P_ij [Pa]
constexpr int spool_position(int corner) {
  return 4 * corner + 3;
}  // z_v,ij [m]
inline constexpr int kHeave = 16;          // x17, z [m]
inline constexpr int kHeaveVelocity = 17;  // x18, dz [m/s]
inline constexpr int kPitch = 18;          // x19, theta [rad]
inline constexpr int kPitchRate = 19;      // x20, dtheta [rad/s]
inline constexpr int kRoll = 20;           // x21, phi [rad]
inline constexpr int kRollRate = 21;       // x22, dphi [rad/s]
}  // namespace idx

// Body accelerations, the quantities the paper's figures plot.
struct BodyAcceleration {
  double heave_m_s2 = 0.0;    // zdd
  double pitch_rad_s2 = 0.0;  // thetadd
  double roll_rad_s2 = 0.0;   // phidd
};

}  // namespace suspftc
