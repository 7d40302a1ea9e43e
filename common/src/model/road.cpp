#include "suspftc/model/road.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "suspftc/util/log_text.hpp"
#include "suspftc/util/require.hpp"

namespace suspftc {
namespace {

bool is_front(int corner) {
  return corner < 2;
}

double bump_profile(const BumpRoad& b, double t_since_edge_s) {
  if (t_since_edge_s < 0.0) return 0.0;
  if (b.shape == BumpRoad::Shape::kStep) return 1.0;
  const double distance_m = t_since_edge_s * b.speed_m_s;
  if (distance_m > b.length_m) return 0.0;
  return 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * distance_m / b.length_m));
}

// Catmull-Rom between the samples around x of a periodic track: C1, exact for cubics, and
// within 0.3 % in amplitude at the shortest ISO wavelength with 14 samples per wavelength.
double interpolate_periodic(const std::vector<double>& z, double spacing_m, double x_m) {
  const auto n = static_cast<std::int64_t>(z.size());
  const double samples = static_cast<double>(n);
  double u = x_m / spacing_m;
  u -= samples * std::floor(u / samples);  // into [0, n): the profile is periodic
  std::int64_t i = static_cast<std::int64_t>(u);
  if (i >= n) i = n - 1;  // u rounded up to n
  const double f = u - static_cast<double>(i);
  double p0, p1, p2, p3;
  if (i >= 1 && i + 2 < n) {
    const double* q = z.data() + (i - 1);
    p0 = q[0], p1 = q[1], p2 = q[2], p3 = q[3];
  } else {
    auto at = [&](std::int64_t k) { return z[static_cast<std::size_t>(((k % n) + n) % n)]; };
    p0 = at(i - 1), p1 = at(i), p2 = at(i + 1), p3 = at(i + 2);
  }
  return p1 + 0.5 * f *
                  (p2 - p0 +
                   f * (2.0 * p0 - 5.0 * p1 + 4.0 * p2 - p3 + f * (3.0 * (p1 - p2) + p3 - p0)));
}

}  // namespace

namespace {
void require_finite_corners(std::string_view field, const CornerArray& v) {
  for (int i = 0; i < kNumCorners; ++i) {
    require_finite(fmt::format("{}.{}", field, kCornerNames[i]), v[i]);
  }
}
}  // namespace

Road::Road(RoadSpec spec, double wheelbase_m) : spec_(std::move(spec)), wheelbase_m_(wheelbase_m) {
  if (const auto* s = std::get_if<SineRoad>(&spec_)) {
    require_finite_corners("road.amplitude_m", s->amplitude_m);
    require_finite("road.frequency_rad_s", s->frequency_rad_s);
    require_positive("road.speed_m_s", s->speed_m_s);
    const double tau_d = wheelbase_m_ / s->speed_m_s;
    rear_shift_s_ = s->rear_delay == RearDelay::kAdvance ? tau_d : -tau_d;
    rear_phase_cos_ = std::cos(s->frequency_rad_s * rear_shift_s_);
    rear_phase_sin_ = std::sin(s->frequency_rad_s * rear_shift_s_);
  }
  if (const auto* b = std::get_if<BumpRoad>(&spec_)) {
    require_finite_corners("road.height_m", b->height_m);
    require_finite("road.start_s", b->start_s);
    require_positive("road.speed_m_s", b->speed_m_s);
    if (b->shape == BumpRoad::Shape::kCosine) require_positive("road.length_m", b->length_m);
  }
  if (const auto* r = std::get_if<RandomRoad>(&spec_)) profile_ = iso8608_profile(*r);
  if (const auto* t = std::get_if<TableRoad>(&spec_); t && t->time_s.empty()) {
    throw std::invalid_argument("road table: expected at least one sample");
  }
}

Vector4 Road::height_m(double t) const {
  Vector4 z;
  if (const auto* s = std::get_if<SineRoad>(&spec_)) {
    // Two phases, front and rear, from one sincos (the RHS evaluates this at every stage):
    // sin(w (t + d)) = sin(w t) cos(w d) + cos(w t) sin(w d), with d = +/- L/v.
    double sin_f, cos_f;
    sine_phase(s->frequency_rad_s, t, sin_f, cos_f);
    const double front = t < 0.0 ? 0.0 : sin_f;
    const double rear =
        t + rear_shift_s_ < 0.0 ? 0.0 : sin_f * rear_phase_cos_ + cos_f * rear_phase_sin_;
    for (int i = 0; i < kNumCorners; ++i) z[i] = s->amplitude_m[i] * (is_front(i) ? front : rear);
  } else if (const auto* b = std::get_if<BumpRoad>(&spec_)) {
    const double tau_d = wheelbase_m_ / b->speed_m_s;
    for (int i = 0; i < kNumCorners; ++i) {
      const double edge = b->start_s + (is_front(i) ? 0.0 : tau_d);
      z[i] = b->height_m[i] * bump_profile(*b, t - edge);
    }
  } else if (const auto* r = std::get_if<RandomRoad>(&spec_)) {
    // Positions along the profile: the rear axle at v t, the front axle a wheelbase ahead.
    const double rear_m = r->speed_m_s * t;
    const double front_m = rear_m + wheelbase_m_;
    const RoadProfile& p = *profile_;
    z[0] = interpolate_periodic(p.right_m, p.spacing_m, front_m);
    z[1] = interpolate_periodic(p.left_m, p.spacing_m, front_m);
    z[2] = interpolate_periodic(p.right_m, p.spacing_m, rear_m);
    z[3] = interpolate_periodic(p.left_m, p.spacing_m, rear_m);
  } else {
    const auto& tab = std::get<TableRoad>(spec_);
    const auto& ts = tab.time_s;
    if (t <= ts.front()) return tab.height_m.front();
    if (t >= ts.back()) return tab.height_m.back();
    const auto hi =
        static_cast<std::size_t>(std::upper_bound(ts.begin(), ts.end(), t) - ts.begin());
    const std::size_t lo = hi - 1;
    const double w = (t - ts[lo]) / (ts[hi] - ts[lo]);
    z = (1.0 - w) * tab.height_m[lo] + w * tab.height_m[hi];
  }
  return z;
}

void Road::sine_phase(double w_rad_s, double t_s, double& sin_wt, double& cos_wt) const {
  // The integrator asks for the road at several stage times inside each sample: rotate the
  // phase of a nearby reference time by w (t - t_ref) instead of calling libm each time.
  // |w (t - t_ref)| <= kMaxRotation_rad, where the degree-7/8 Taylor terms are exact to an ulp
  // (the first omitted, d^9/9!, is below 1e-24); the reference itself comes from libm, so
  // nothing accumulates.
  constexpr double kMaxRotation_rad = 0.01;
  double d = w_rad_s * (t_s - phase_ref_t_s_);
  if (!(std::abs(d) <= kMaxRotation_rad)) {
    phase_ref_t_s_ = t_s;
    phase_ref_sin_ = std::sin(w_rad_s * t_s);
    phase_ref_cos_ = std::cos(w_rad_s * t_s);
    d = 0.0;
  }
  const double d2 = d * d;
  const double sd = d * (1.0 - d2 / 6 * (1.0 - d2 / 20 * (1.0 - d2 / 42)));
  const double cd = 1.0 - d2 / 2 * (1.0 - d2 / 12 * (1.0 - d2 / 30 * (1.0 - d2 / 56)));
  sin_wt = phase_ref_sin_ * cd + phase_ref_cos_ * sd;
  cos_wt = phase_ref_cos_ * cd - phase_ref_sin_ * sd;
}

TableRoad load_road_table(const std::string& file) {
  // Every error names the file and quotes at most kRoadExcerpt bytes of a bad line, escaped:
  // a 50 MB line, or a line of a file that was never a road (/etc/shadow), is not echoed.
  constexpr std::size_t kRoadExcerpt = 40;
  const std::string path = log_safe(file);
  std::ifstream in(file);
  if (!in) throw std::runtime_error(fmt::format("road file {}: cannot open", path));
  TableRoad tab;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    const std::string excerpt = log_safe(line, kRoadExcerpt);
    std::replace(line.begin(), line.end(), ',', ' ');
    std::istringstream ss(line);
    double t;
    Vector4 z;
    std::string rest;
    if (!(ss >> t >> z[0] >> z[1] >> z[2] >> z[3]) || (ss >> rest)) {
      if (tab.time_s.empty() && line_no == 1) continue;  // a header row
      throw std::runtime_error(
          fmt::format("road file {} line {}: expected 5 numbers 't,fr,fl,rr,rl', got '{}'", path,
                      line_no, excerpt));
    }
    if (!std::isfinite(t) || !z.allFinite()) {
      throw std::runtime_error(
          fmt::format("road file {} line {}: non-finite value", path, line_no));
    }
    if (!tab.time_s.empty() && !(t > tab.time_s.back())) {
      throw std::runtime_error(
          fmt::format("road file {} line {}: time {} is not after the previous sample {}", path,
                      line_no, t, tab.time_s.back()));
    }
    tab.time_s.push_back(t);
    tab.height_m.push_back(z);
  }
  if (tab.time_s.empty()) throw std::runtime_error(fmt::format("road file {}: no samples", path));
  return tab;
}

}  // namespace suspftc
