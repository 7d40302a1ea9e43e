#pragma once
// Road height under each wheel, z_r,ij(t) [m], positive up, corners fr, fl, rr, rl.
#include <limits>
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

using RoadSpec = std::variant<SineRoad, BumpRoad, TableRoad>;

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
};

}  // namespace suspftc
