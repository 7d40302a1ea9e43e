#pragma once
// Road height under each wheel, z_r,ij(t) [m], positive up, corners fr, fl, rr, rl.
#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <variant>
#include <vector>

#include "suspftc/model/parameters.hpp"
#include "suspftc/model/state.hpp"

namespace suspftc {

// How the rear wheels' input relates to the front ones.
enum class RearDelay {
  kAdvance,  // the paper's eq. (5) as printed: z_r,rear(t) = a sin(w (t + tau_d))
  kLag,      // physical: the rear wheel meets the front's road tau_d later, zero before
};

// The paper's eq. (5): z_r,ij = a_ij sin(w t) (front) and a_ij sin(w (t +/- tau_d)) (rear),
// tau_d = L / v.
struct SineRoad {
  CornerArray amplitude_m = {0.1, 0.05, 0.1, 0.05};
  double frequency_rad_s = 9.0;
  double speed_m_s = 20.0;  // [suggested]: the paper does not give v
  RearDelay rear_delay = RearDelay::kAdvance;
};

// A single obstacle met by the front wheels at start_s and by the rear ones L/v later.
// Shape kStep holds height_m after the edge; kCosine is a (1 - cos) bump of length_m.
struct BumpRoad {
  enum class Shape { kStep, kCosine };
  Shape shape = Shape::kCosine;
  CornerArray height_m = {0.05, 0.05, 0.05, 0.05};
  double start_s = 0.5;
  double length_m = 2.0;  // kCosine only
  double speed_m_s = 20.0;
};

// Samples (t, four heights) read from a CSV file, linearly interpolated, held at the ends.
struct TableRoad {
  std::vector<double> time_s;
  std::vector<Vector4> height_m;
};

// A random road of ISO 8608 (1995/2016): a displacement spectral density
//     G_d(n) = G_d(n0) (n / n0)^-2,   n0 = 0.1 cycle/m,   n in [n_min, n_max],
// with G_d(n0) the class's geometric mean (A: 16e-6 m^3, each class 4x the one before, H:
// 0.262 m^3), synthesised as a sum of cosines at n_k = k / length_m with amplitudes
// sqrt(2 G_d(n_k) dn) and uniform random phases (Shinozuka's harmonic superposition, by one
// inverse FFT), sampled every spacing_m and interpolated (Catmull-Rom). The profile is
// periodic with period length_m. Tracks: the right wheels (fr, rr) drive on one track, the
// left (fl, rl) on a second, z_left = rho z_right + sqrt(1 - rho^2) z_independent, so the two
// correlate by rho at every wavelength (a simplification: measured roads lose left/right
// coherence at short wavelengths). The rear wheels meet the front wheels' road
// wheelbase / speed later (the physical lag; at t = 0 they stand where the profile starts).
enum class IsoRoadClass { kA, kB, kC, kD, kE, kF, kG, kH };
// G_d(n0) [m^3] of a class: 16e-6 * 4^class.
double iso8608_reference_psd_m3(IsoRoadClass c);

struct RandomRoad {
  IsoRoadClass road_class = IsoRoadClass::kC;
  double speed_m_s = 20.0;
  std::uint64_t seed = 1;                 // the profile's own seed (road.seed)
  double left_right_correlation = 0.5;    // rho in [-1, 1] [suggested]
  double length_m = 13107.2;              // the period: 11 min at 20 m/s [suggested]
  double spacing_m = 0.025;               // 14 samples per shortest wavelength [suggested]
  double min_wavenumber_cycle_m = 0.011;  // ISO 8608's band [suggested]
  double max_wavenumber_cycle_m = 2.83;
};

// The sampled tracks of a RandomRoad, shared (read-only) by every Road made from the same
// spec in the process: a campaign's runs on one road compute it once.
struct RoadProfile {
  double spacing_m = 0.0;
  std::vector<double> right_m, left_m;  // samples at x = i * spacing_m, periodic
};
// Throws std::invalid_argument naming the bad field. Deterministic: the same spec gives the
// same profile bit for bit.
std::shared_ptr<const RoadProfile> iso8608_profile(const RandomRoad& spec);

using RoadSpec = std::variant<SineRoad, BumpRoad, TableRoad, RandomRoad>;

// Reads "t,fr,fl,rr,rl" rows (a header line is allowed). Throws std::runtime_error naming
// the file and line on malformed or non-increasing data.
TableRoad load_road_table(const std::string& path);

class Road {
 public:
  Road(RoadSpec spec, double wheelbase_m);
  Vector4 height_m(double t_s) const;
  const RoadSpec& spec() const { return spec_; }

 private:
  RoadSpec spec_;
  double wheelbase_m_;
  // Sine road: the rear wheels' time shift (+L/v advance, -L/v lag) and cos, sin of w times it.
  double rear_shift_s_ = 0.0;
  double rear_phase_cos_ = 1.0, rear_phase_sin_ = 0.0;
  // sin and cos of w t, rotated from a cached reference instant (a Road is used by one
  // thread: each Simulation owns its own).
  void sine_phase(double w_rad_s, double t_s, double& sin_wt, double& cos_wt) const;
  mutable double phase_ref_t_s_ = std::numeric_limits<double>::quiet_NaN();
  mutable double phase_ref_sin_ = 0.0, phase_ref_cos_ = 1.0;
  // Random road: the sampled tracks.
  std::shared_ptr<const RoadProfile> profile_;
};

}  // namespace suspftc
