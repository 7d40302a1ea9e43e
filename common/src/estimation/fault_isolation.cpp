// The fault detector's evaluation and isolation (estimation/fault_detector.hpp: "Validity",
// "Evaluation", "Isolation"): each residual against its adaptive threshold, the readings that
// have stopped living, the alarms with their hysteresis, and the pattern read into the
// sensors it points to. The models and their bounds are in fault_detector.cpp.
#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#include "suspftc/estimation/fault_detector.hpp"

namespace suspftc {
namespace {

constexpr std::uint16_t kBodyBits = 0b111;
constexpr std::uint16_t kForceBits = 0b1111 << kFirstForceResidual;
constexpr std::uint16_t kAmbiguousBit = 1u << 15;  // decide(): no fault or pair explains it

}  // namespace

SaturationMask FaultDetector::plausibly_saturated(const State& y, SaturationMask saturated) const {
  if (!saturated) return 0;
  // What the models say of each state a sensor gives: nothing for the wheel sensors.
  auto model_of = [&](int state) -> std::optional<double> {
    switch (state) {
      case idx::kHeave:
        return est_.z_m;
      case idx::kHeaveVelocity:
        return est_.dz_m_s;
      case idx::kPitch:
        return est_.theta_rad;
      case idx::kPitchRate:
        return est_.dtheta_rad_s;
      case idx::kRoll:
        return est_.phi_rad;
      case idx::kRollRate:
        return est_.dphi_rad_s;
      default:
        break;
    }
    for (int i = 0; i < kNumCorners; ++i) {
      if (state == idx::spool_position(i)) return est_.spool_m[i];
      if (state == idx::load_pressure(i)) return est_.pressure_pa[i];
    }
    return std::nullopt;
  };
  SaturationMask out = 0;
  for (int i = 0; i < kNumSensors; ++i) {
    if (!(saturated & (1u << i))) continue;
    const SensorStates st = states_of(static_cast<SensorId>(i));
    bool plausible = true;
    for (int j = 0; j < st.count; ++j) {
      const double limit = ranges_[i].limit[j];
      if (std::abs(y[st.index[j]]) < limit) continue;  // this state is not the one at a limit
      const std::optional<double> m = model_of(st.index[j]);
      if (m && std::abs(*m) < 0.5 * limit) plausible = false;
    }
    if (plausible) out = static_cast<SaturationMask>(out | (1u << i));
  }
  return out;
}

void FaultDetector::mark_stopped_readings(const State& y, SaturationMask saturated,
                                          const std::array<double, 3>& pos_base,
                                          const std::array<double, 3>& rate_base) {
  FdiStatus& s = status_;
  // A reading that has stopped living (a plausibility test before the model-based one, as a
  // frozen-signal monitor): its residual (a wheel sensor's: its corner's load cell's) counts as
  // kStoppedResidual thresholds off, whatever its model says, after kFrozenSamples samples in a
  // row.
  //   - A sensor with a stated noise never reads the same value twice: one that reads bit for
  //     bit what it read before, in every state that has a noise, has broken down or is stuck.
  //   - A noise-free body or wheel sensor reads states the car integrates continuously (a
  //     position and a velocity, the body's or the wheel's), which repeat bit for bit only
  //     where the motion has stopped. One that repeats while the motion it reads goes on has
  //     stopped: a body sensor while the body model's state of its axis moves (so that an
  //     axis at rest, a roll of exactly 0 on a symmetric road, is not taken for one), a wheel
  //     sensor while the body model moves (the wheels hang from it). Noise-free LVDTs and load
  //     cells are left out: the hydraulics hold their true values exactly (a spool at its stop
  //     or stuck, an actuator fault; a bypassed actuator's pressure).
  // This catches a breakdown whose reading of 0 is close to the truth, which no model-based
  // residual can (a car at rest on a smooth road), and a reading stuck where the pulls would
  // follow it, or where the residuals would see it first as a fault elsewhere (a stuck wheel
  // sensor moves the body model along its corner's direction before its load cell alarms).
  if (started_) {
    const std::array<double, 6> body = {est_.z_m,          est_.dz_m_s,  est_.theta_rad,
                                        est_.dtheta_rad_s, est_.phi_rad, est_.dphi_rad_s};
    std::array<bool, 3> axis_moves{};
    for (int j = 0; j < 3; ++j) {
      // A change the numbers tell from none: a millionth of the axis's fixed threshold.
      axis_moves[j] = std::abs(body[2 * j] - last_body_model_[2 * j]) > 1e-6 * pos_base[j] ||
                      std::abs(body[2 * j + 1] - last_body_model_[2 * j + 1]) > 1e-6 * rate_base[j];
    }
    const bool body_moves = axis_moves[0] || axis_moves[1] || axis_moves[2];
    for (int i = 0; i < kNumSensors; ++i) {
      const auto sensor = static_cast<SensorId>(i);
      const SensorStates st = states_of(sensor);
      bool noisy = false, same = true, all_same = true;
      for (int j = 0; j < st.count; ++j) {
        const bool repeats = y[st.index[j]] == last_y_[st.index[j]];
        all_same = all_same && repeats;
        if (noise_[i].sigma[j] <= 0.0) continue;
        noisy = true;
        same = same && repeats;
      }
      const int body_axis = i <= static_cast<int>(SensorId::kRoll) ? i : -1;
      const bool wheel =
          i >= static_cast<int>(SensorId::kWheelFr) && i < static_cast<int>(SensorId::kSpoolFr);
      bool stopped = noisy && same;
      if (!noisy && body_axis >= 0) stopped = all_same && axis_moves[body_axis];
      if (!noisy && wheel) stopped = all_same && body_moves;
      // A reading held at its range limit repeats too: saturated, not dead.
      const bool at_limit = (saturated & (1u << i)) != 0;
      frozen_samples_[i] = stopped && !at_limit ? frozen_samples_[i] + 1 : 0;
      if (frozen_samples_[i] < kFrozenSamples) continue;
      int r = residual_index(sensor);
      if (r < 0) r = kFirstForceResidual + (i - static_cast<int>(SensorId::kWheelFr));
      s.residual[r] = std::max(s.residual[r], kStoppedResidual);
    }
    last_body_model_ = body;
  }
}

void FaultDetector::evaluate(double t_s, const State& y, SaturationMask clipped) {
  FdiStatus& s = status_;
  // A reading at its range where the model is far inside it is impossible, not saturated.
  const SaturationMask saturated = plausibly_saturated(y, clipped);
  const double scale = config_.threshold_scale;
  // Each threshold: the fixed part, the noise part and the model-error part.
  const std::array<double, 3> pos_base = {config_.heave_threshold_m, config_.pitch_threshold_rad,
                                          config_.roll_threshold_rad};
  const std::array<double, 3> rate_base = {config_.heave_rate_threshold_m_s,
                                           config_.pitch_rate_threshold_rad_s,
                                           config_.roll_rate_threshold_rad_s};
  constexpr std::array<int, 3> kPos = {idx::kHeave, idx::kPitch, idx::kRoll};
  constexpr std::array<int, 3> kRate = {idx::kHeaveVelocity, idx::kPitchRate, idx::kRollRate};
  const std::array<double, 3> pos_model = {est_.z_m, est_.theta_rad, est_.phi_rad};
  const std::array<double, 3> rate_model = {est_.dz_m_s, est_.dtheta_rad_s, est_.dphi_rad_s};
  for (int j = 0; j < 3; ++j) {
    const bool free_axis = config_.body_correction_s > 0.0 && !body_pulled_[j];
    threshold_[j] =
        scale * (pos_base[j] + noise_floor_[j] + (free_axis ? held_bound_pos_[j] : bound_pos_[j]));
    rate_threshold_[j] = scale * (rate_base[j] + rate_noise_floor_[j] +
                                  (free_axis ? held_bound_rate_[j] : bound_rate_[j]));
    s.residual[j] = std::max(std::abs(y[kPos[j]] - pos_model[j]) / threshold_[j],
                             std::abs(y[kRate[j]] - rate_model[j]) / rate_threshold_[j]);
  }
  for (int i = 0; i < kNumCorners; ++i) {
    const int rs = kFirstSpoolResidual + i, rf = kFirstForceResidual + i;
    threshold_[rs] = scale * (config_.spool_threshold_m + noise_floor_[rs] + bound_spool_m_[i]);
    threshold_[rf] =
        scale * (config_.force_threshold_pa + noise_floor_[rf] + bound_pressure_pa_[i]);
    s.residual[rs] = std::abs(y[idx::spool_position(i)] - est_.spool_m[i]) / threshold_[rs];
    s.residual[rf] = std::abs(y[idx::load_pressure(i)] - est_.pressure_pa[i]) / threshold_[rf];
  }

  mark_stopped_readings(y, saturated, pos_base, rate_base);
  last_y_ = y;

  // Saturation: a reading at its range limit is not valid, and no fault either. Its own
  // residual is not evaluated, nor those of the models it feeds: a wheel sensor or a load cell
  // drives the body model, and through it every pressure model.
  s.saturated = saturated;
  auto sat = [&](SensorId sensor) { return (saturated & (1u << static_cast<int>(sensor))) != 0; };
  bool corner_input = false;
  for (int i = 0; i < kNumCorners; ++i) {
    corner_input = corner_input ||
                   sat(static_cast<SensorId>(static_cast<int>(SensorId::kWheelFr) + i)) ||
                   sat(static_cast<SensorId>(static_cast<int>(SensorId::kForceFr) + i));
  }
  for (int r = 0; r < kNumResiduals; ++r) {
    const bool body_or_force = r < kFirstSpoolResidual || r >= kFirstForceResidual;
    if (sat(kResidualSensor[r]) || (corner_input && body_or_force)) {
      held_samples_[r] = recovery_samples_ + 1;
    }
  }

  const bool armed = t_s >= armed_at_s_ - 1e-12;
  for (int r = 0; r < kNumResiduals; ++r) {
    if (held_samples_[r] > 0) {
      --held_samples_[r];  // counters held: no new alarm, none cleared
      above_[r] = 0;
      continue;
    }
    // A reading that is no number (the ranges hold the last good one, so this is defensive)
    // counts as far above the threshold.
    const double v = std::isnan(s.residual[r]) ? 1e300 : s.residual[r];
    above_[r] = v > 1.0 ? above_[r] + 1 : 0;
    below_[r] = v < config_.clear_fraction ? below_[r] + 1 : 0;
    const auto bit = static_cast<std::uint16_t>(1u << r);
    if (!(s.alarms & bit)) {
      if (armed && above_[r] >= config_.hold_samples) s.alarms |= bit;
    } else if (below_[r] >= config_.clear_samples) {
      s.alarms = static_cast<std::uint16_t>(s.alarms & ~bit);
    }
  }
}

void FaultDetector::isolate(const State& y) {
  FdiStatus& s = status_;
  s.isolated.fill(0);
  for (int i = 0; i < kNumCorners; ++i) {
    if (s.alarms & (1u << (kFirstSpoolResidual + i)))
      s.isolated[static_cast<int>(kResidualSensor[kFirstSpoolResidual + i])] = kIsolated;
  }
  const std::uint16_t others = s.alarms & (kBodyBits | kForceBits);
  if (!others) {  // the episode is over when all its alarms have cleared
    pattern_ = decided_pattern_ = first_ = 0;
    episode_samples_ = 0;
    decision_ = 0;
    ambiguous_ = false;
    s.ambiguous = false;
    return;
  }
  if (!pattern_) first_ = others;
  pattern_ |= others;
  ++episode_samples_;
  // The decision is made once the pattern has lasted isolation_samples, and made again each
  // time the pattern grows: a set that only grows within the episode (two faults at once).
  if (episode_samples_ >= config_.isolation_samples && !ambiguous_ &&
      (pattern_ != decided_pattern_ || !decision_)) {
    const std::uint16_t d = decide(y);
    decided_pattern_ = pattern_;
    if (d & kAmbiguousBit) {
      ambiguous_ = true;
    } else {
      decision_ |= d;
    }
  }
  s.ambiguous = ambiguous_;
  for (int r = 0; r < kFirstSpoolResidual; ++r) {
    if (decision_ & (1u << r)) s.isolated[static_cast<int>(kResidualSensor[r])] = kIsolated;
  }
  for (int corner = 0; corner < kNumCorners; ++corner) {
    if (!(decision_ & (1u << (kFirstForceResidual + corner)))) continue;
    // One corner's load-cell residual: that corner's wheel sensor or load cell.
    s.isolated[static_cast<int>(SensorId::kWheelFr) + corner] = kCandidate;
    s.isolated[static_cast<int>(SensorId::kForceFr) + corner] = kCandidate;
  }
}

std::uint16_t FaultDetector::decide(const State& y) const {
  const auto forces = static_cast<unsigned>(pattern_ & kForceBits);
  const auto bodies = static_cast<unsigned>(pattern_ & kBodyBits);
  // The body residuals already held as their sensors' own faults stay so.
  unsigned body_faulty = decision_ & kBodyBits;
  if (!forces) {
    // No load-cell residual: a body sensor's fault moves its own residual only. One or two
    // of them: those sensors. All three and no corner: no single fault or pair explains it.
    // Unless they lie along a corner's direction: then that corner's wheel sensor or load cell
    // (one fault) explains them better than their own sensors (one to three), and before its
    // load cell's residual, whose threshold carries the hydraulics' uncertainty, can alarm.
    // A body residual at kStoppedResidual (a reading that stopped) is its own sensor's.
    bool frozen = false;
    for (int b = 0; b < 3; ++b) frozen = frozen || status_.residual[b] >= kStoppedResidual;
    // (Only with the body model pulled: open loop, each axis's error rings at its own mode.)
    const int along =
        frozen || config_.body_correction_s <= 0.0 ? -1 : corner_along_body_residuals(y);
    if (along >= 0) return static_cast<std::uint16_t>(1u << (kFirstForceResidual + along));
    if (std::popcount(bodies) == 3) return kAmbiguousBit;
    return static_cast<std::uint16_t>(bodies);
  }
  int corner = -1;
  const auto decided_corner = static_cast<unsigned>(decision_ & kForceBits);
  corner = decided_corner ? std::countr_zero(decided_corner) - kFirstForceResidual
                          : faulty_corner(y, forces, body_faulty);
  // A corner's fault moves the body model (held to its sensors) along d = (1/M, l_x/I_yy,
  // l_y/I_xx) at that corner: the body residuals in the order of their sensitivity |d_b| /
  // threshold_b. A body residual in the pattern while one at least 1.5 times as sensitive to
  // that corner is not is beyond what the corner explains: its own sensor is faulty too.
  const VehicleParams& v = plant_.params().vehicle;
  const std::array<double, 3> d = {1.0 / v.sprung_mass_kg,
                                   std::abs(plant_.lever_x_m()[corner]) / v.pitch_inertia_kg_m2,
                                   std::abs(plant_.lever_y_m()[corner]) / v.roll_inertia_kg_m2};
  std::array<double, 3> sensitivity{};
  for (int b = 0; b < 3; ++b) sensitivity[b] = d[b] / rate_threshold_[b];
  for (int b = 0; b < 3; ++b) {
    if (!(bodies & (1u << b)) || (body_faulty & (1u << b))) continue;
    for (int other = 0; other < 3; ++other) {
      if (other != b && !(bodies & (1u << other)) && sensitivity[other] >= 1.5 * sensitivity[b])
        body_faulty |= 1u << b;
    }
  }
  if (std::popcount(body_faulty) > 1) return kAmbiguousBit;  // a corner and two body sensors
  return static_cast<std::uint16_t>(body_faulty | (1u << (kFirstForceResidual + corner)));
}

int FaultDetector::corner_along_body_residuals(const State& y) const {
  // Directional residuals (Gertler and Monajemy 1995): a fault at corner c (its wheel sensor
  // or its load cell) drives the body model with a wrong force there, so the body residuals
  // (model less sensor, each over its threshold) lie along d_c = (1/M, l_x,c/I_yy, l_y,c/I_xx)
  // over the thresholds, in position and in rate alike (the pulls, 20 ms against the body's
  // 1 s modes, hold each axis's error at its pull's time constant times its acceleration
  // error). A body sensor's fault moves its own axis only. The residuals point to corner c
  // when both vectors lie within half the angle between d_c and the body axis nearest to it
  // (roll: about 30 degrees away, so within 15): nearer to the corner than to that axis, by
  // a margin of the half-angle for the model error's own part of the residuals.
  const VehicleParams& v = plant_.params().vehicle;
  using Vec3 = std::array<double, 3>;
  const Vec3 rate = {(est_.dz_m_s - y[idx::kHeaveVelocity]) / rate_threshold_[0],
                     (est_.dtheta_rad_s - y[idx::kPitchRate]) / rate_threshold_[1],
                     (est_.dphi_rad_s - y[idx::kRollRate]) / rate_threshold_[2]};
  const Vec3 pos = {(est_.z_m - y[idx::kHeave]) / threshold_[0],
                    (est_.theta_rad - y[idx::kPitch]) / threshold_[1],
                    (est_.phi_rad - y[idx::kRoll]) / threshold_[2]};
  auto cosine = [](const Vec3& a, const Vec3& b) {
    const double ab = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    const double aa = a[0] * a[0] + a[1] * a[1] + a[2] * a[2];
    const double bb = b[0] * b[0] + b[1] * b[1] + b[2] * b[2];
    return aa > 0.0 && bb > 0.0 ? std::abs(ab) / std::sqrt(aa * bb) : 0.0;
  };
  // The cosine of half the angle whose cosine is c (cos(a/2) = sqrt((1 + cos a) / 2)).
  auto half_angle = [](double c) { return std::sqrt(0.5 * (1.0 + c)); };
  int best = -1;
  double best_cos = 0.0;
  for (int c = 0; c < kNumCorners; ++c) {
    const Vec3 d = {1.0 / v.sprung_mass_kg, plant_.lever_x_m()[c] / v.pitch_inertia_kg_m2,
                    plant_.lever_y_m()[c] / v.roll_inertia_kg_m2};
    const Vec3 d_rate = {d[0] / rate_threshold_[0], d[1] / rate_threshold_[1],
                         d[2] / rate_threshold_[2]};
    const Vec3 d_pos = {d[0] / threshold_[0], d[1] / threshold_[1], d[2] / threshold_[2]};
    auto nearest_axis = [&](const Vec3& dc) {
      double m = 0.0;
      for (int b = 0; b < 3; ++b) {
        Vec3 axis{};
        axis[b] = 1.0;
        m = std::max(m, cosine(dc, axis));
      }
      return m;
    };
    const double cr = cosine(rate, d_rate), cp = cosine(pos, d_pos);
    if (cr >= half_angle(nearest_axis(d_rate)) && cp >= half_angle(nearest_axis(d_pos)) &&
        cr > best_cos) {
      best_cos = cr;
      best = c;
    }
  }
  return best;
}

int FaultDetector::faulty_corner(const State& y, unsigned forces, unsigned body_faulty) const {
  // One load-cell residual: its corner. Several: a corner's fault moves its own at once and the
  // others later through the body model, which it drives with a wrong force at that corner.
  // The body model then moves most at that corner (early, as d_i = (1/M, l_x,i/I_yy,
  // l_y,i/I_xx) integrated; late, as a plate on four springs tilting towards it): the corner
  // where the body model has left the body sensors furthest (the axes whose sensors are held
  // faulty left out), when it has left them clearly; else the load cell that alarmed first.
  if (std::popcount(forces) == 1) return std::countr_zero(forces) - kFirstForceResidual;
  const Vector4& lx = plant_.lever_x_m();
  const Vector4& ly = plant_.lever_y_m();
  auto keep = [&](int axis) { return (body_faulty & (1u << axis)) ? 0.0 : 1.0; };
  const double dz = keep(0) * (est_.z_m - y[idx::kHeave]);
  const double dzd = keep(0) * (est_.dz_m_s - y[idx::kHeaveVelocity]);
  const double dth = keep(1) * (est_.theta_rad - y[idx::kPitch]);
  const double dthd = keep(1) * (est_.dtheta_rad_s - y[idx::kPitchRate]);
  const double dph = keep(2) * (est_.phi_rad - y[idx::kRoll]);
  const double dphd = keep(2) * (est_.dphi_rad_s - y[idx::kRollRate]);
  int best = -1;
  double best_score = 0.0;
  for (int i = 0; i < kNumCorners; ++i) {
    if (!(forces & (1u << (kFirstForceResidual + i)))) continue;
    const double height = dz + lx[i] * dth + ly[i] * dph;
    const double rate = dzd + lx[i] * dthd + ly[i] * dphd;
    const double score = std::abs(height) / threshold_[0] + std::abs(rate) / rate_threshold_[0];
    if (score > best_score) {
      best_score = score;
      best = i;
    }
  }
  constexpr double kClearly = 0.05;  // of a threshold: fault-free, the model stays within 1e-3
  if (best >= 0 && best_score >= kClearly) return best;
  const unsigned first = static_cast<unsigned>(first_ & kForceBits);
  return std::countr_zero(first ? first : forces) - kFirstForceResidual;
}

}  // namespace suspftc
