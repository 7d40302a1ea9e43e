// Domain values as Python objects, for both modules (_core and _live).
#include "core.hpp"
#include "suspftc/io/recorder.hpp"
#include "suspftc/io/sample_columns.hpp"

namespace suspftc::python {
namespace {

constexpr std::array<std::string_view, 10> kEventTypeNames = {
    "mode_changed",        "fault_started", "fault_ended",
    "ftc_changed",         "fallback",      "input_held",
    "external_clipped",    "fdi_changed",   "actuator_fault_started",
    "actuator_fault_ended"};

}  // namespace

py::dict sample_dict(const Sample& s, double sample_period_s) {
  // The columns in record_columns()' order, through the recorders' own mapping.
  struct Out {
    py::dict d;
    const std::vector<RecordColumn>& names = record_columns();
    const Sample& s;
    Instants instant;
    std::size_t j = 0;
    void step(std::uint64_t k) { d[names[j++].name.c_str()] = k; }
    void time(const Sample& x) { d[names[j++].name.c_str()] = instant(x.step); }
    void number(double v) { d[names[j++].name.c_str()] = v; }
    void text(TextColumn c) { d[names[j++].name.c_str()] = column_text(s, c); }
  } out{py::dict(), record_columns(), s, Instants(sample_period_s)};
  for_each_column(s, out);
  return out.d;
}

py::dict run_stats_dict(const RunStats& st) {
  py::dict d;
  const Vector3 rms = st.accel_rms();
  d["samples"] = st.samples;
  d["zdd_rms_m_s2"] = rms[0];
  d["thetadd_rms_rad_s2"] = rms[1];
  d["phidd_rms_rad_s2"] = rms[2];
  d["zdd_peak_m_s2"] = st.accel_peak[0];
  d["thetadd_peak_rad_s2"] = st.accel_peak[1];
  d["phidd_peak_rad_s2"] = st.accel_peak[2];
  d["max_abs_pressure_pa"] = st.max_abs_pressure_pa;
  d["max_abs_spool_m"] = st.max_abs_spool_m;
  d["max_abs_servo_input_m"] = st.max_abs_servo_input_m;
  d["pressure_clip_samples"] = st.pressure_clip_samples;
  d["spool_clip_samples"] = st.spool_clip_samples;
  d["pressure_over_supply_samples"] = st.pressure_over_supply_samples;
  d["saturated_reading_samples"] = st.saturated_reading_samples;
  d["servo_input_clip_samples"] = st.servo_input_clip_samples;
  d["external_clip_samples"] = st.external_clip_samples;
  d["held_input_samples"] = st.held_input_samples;
  d["fdi_alarm_samples"] = st.fdi_alarm_samples;
  py::dict residual;
  for (int r = 0; r < kNumResiduals; ++r)
    residual[std::string(kResidualNames[r]).c_str()] = st.max_armed_residual[r];
  d["max_armed_residual"] = residual;
  return d;
}

py::dict event_dict(const SimEvent& e, double sample_period_s) {
  py::dict d;
  d["step"] = e.step;
  d["t"] = Instants(sample_period_s)(e.step);
  // A type added to SimEvent after this list is "other"; its description still says it all.
  const auto type = static_cast<std::size_t>(e.type);
  d["type"] = std::string(type < kEventTypeNames.size() ? kEventTypeNames[type] : "other");
  d["description"] = describe(e);
  return d;
}

}  // namespace suspftc::python
