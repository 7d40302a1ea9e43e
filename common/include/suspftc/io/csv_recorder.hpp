#pragma once
// Writes samples as CSV, one row per recorded sample. Columns (documented in the README):
//   step, t, x1..x22 (true), y1..y22 (measured), zdd, thetadd, phidd,
//   f_fr..f_rl (S*P), fd_fr..fd_rl (S*P_d), u_fr..u_rl (servo inputs), zr_fr..zr_rl (road),
//   mode, zhat, zdhat (observer estimate), faults ("heave:breakdown;..." or "none"),
//   ftc ("off", "nominal", "heave->observer", "critical:force_fr"),
//   saturated (the sensors reading at a limit of their range, "spool_rr;force_fr" or "none")
// Numbers are written in shortest round-trip form, so a CSV reproduces doubles exactly.
#include <cstdio>
#include <string>
#include <vector>

#include "suspftc/io/recorder.hpp"
#include "suspftc/sim/simulation.hpp"

namespace suspftc {

std::vector<std::string> csv_columns();

class CsvRecorder final : public Recorder {
 public:
  explicit CsvRecorder(const std::string& path);  // throws std::runtime_error naming the path
  ~CsvRecorder() override;
  CsvRecorder(const CsvRecorder&) = delete;
  CsvRecorder& operator=(const CsvRecorder&) = delete;

  void write(const Sample& s) override;
  void comment(std::string_view text) override;  // a line "# text" (readers: comment='#')
  void flush() override;
  void close() override;
  std::uint64_t rows() const override { return rows_; }
  const std::string& path() const override { return path_; }

 private:
  std::FILE* file_ = nullptr;
  std::string path_;
  std::uint64_t rows_ = 0;
  std::vector<char> line_;  // reused row buffer: no allocation per row after the first
  FaultMask last_faults_{};
  ActuatorFaultMask last_actuator_faults_{};
  FtcStatus last_ftc_;
  SaturationMask last_saturated_ = 0;
  FdiStatus last_fdi_;
  std::string faults_text_, ftc_text_, saturated_text_, fdi_text_;
};

}  // namespace suspftc
