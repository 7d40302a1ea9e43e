#pragma once
// The one mapping of a Sample onto the columns of record_columns() (io/recorder.hpp), in their
// order: the CSV recorder writes its rows through it and the Python API fills its arrays
// through it, so that a column means the same wherever it is read. A template, inlined into
// each caller's loop: the CSV recorder's row costs what its hand-written puts cost.
#include <cstdint>
#include <string>

#include "suspftc/sim/sample.hpp"

namespace suspftc {

// The columns holding a text, in the order they appear among the columns.
enum class TextColumn : std::uint8_t { kMode, kFaults, kFtc, kSaturated, kFdi };
inline constexpr int kNumTextColumns = 5;

// Calls, in the order of record_columns():
//   out.step(s.step)      the step column,
//   out.time(s)           the t column (the caller chooses how an instant is written),
//   out.number(double)    each numeric column,
//   out.text(TextColumn)  each text column (the caller keeps its texts: they change rarely).
template <class Out>
void for_each_column(const Sample& s, Out& out) {
  out.step(s.step);
  out.time(s);
  for (int i = 0; i < kNumStates; ++i) out.number(s.x[i]);
  for (int i = 0; i < kNumStates; ++i) out.number(s.y[i]);
  out.number(s.accel.heave_m_s2);
  out.number(s.accel.pitch_rad_s2);
  out.number(s.accel.roll_rad_s2);
  for (const Vector4* v :
       {&s.actuator_force_n, &s.desired_force_n, &s.servo_input_m, &s.road_height_m}) {
    for (int i = 0; i < kNumCorners; ++i) out.number((*v)[i]);
  }
  out.text(TextColumn::kMode);
  out.number(s.estimate.z_m);
  out.number(s.estimate.zd_m_s);
  out.text(TextColumn::kFaults);
  out.text(TextColumn::kFtc);
  out.text(TextColumn::kSaturated);
  out.text(TextColumn::kFdi);
  for (int r = 0; r < kNumResiduals; ++r) out.number(s.fdi.residual[r]);
  out.number(static_cast<double>(s.airborne));  // bit c = wheel c (fr, fl, rr, rl) in the air
}

// The text of column `c` for sample `s`, as a recording writes it.
inline std::string column_text(const Sample& s, TextColumn c) {
  switch (c) {
    case TextColumn::kMode:
      return std::string(to_string(s.mode));
    case TextColumn::kFaults:
      return describe_faults(s.faults, s.actuator_faults);
    case TextColumn::kFtc:
      return describe(s.ftc);
    case TextColumn::kSaturated:
      return describe_saturation(s.saturated_sensors);
    case TextColumn::kFdi:
      break;
  }
  return describe(s.fdi);
}

// Whether column `c` can differ between samples `a` and `b` (a cache of its text is still
// good when not): the fdi column's text is its alarms and isolations, not its residuals.
inline bool column_text_changed(const Sample& a, const Sample& b, TextColumn c) {
  switch (c) {
    case TextColumn::kMode:
      return a.mode != b.mode;
    case TextColumn::kFaults:
      return a.faults != b.faults || a.actuator_faults != b.actuator_faults;
    case TextColumn::kFtc:
      return !(a.ftc == b.ftc);
    case TextColumn::kSaturated:
      return a.saturated_sensors != b.saturated_sensors;
    case TextColumn::kFdi:
      break;
  }
  return !(a.fdi.alarms == b.fdi.alarms && a.fdi.isolated == b.fdi.isolated);
}

}  // namespace suspftc
