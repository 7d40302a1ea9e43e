#pragma once
// Writes samples as CSV, one row per recorded sample (docs/formats.md). Line 1 is the header,
//   step, t, x1..x22 (true), y1..y22 (measured), zdd, thetadd, phidd,
//   f_fr..f_rl (S*P), fd_fr..fd_rl (S*P_d), u_fr..u_rl (servo inputs), zr_fr..zr_rl (road),
//   mode, zhat, zdhat (observer estimate), faults ("heave:breakdown;..." or "none"),
//   ftc ("off", "nominal", "heave->observer", "critical:force_fr"),
//   saturated (the sensors reading at a limit of their range, "spool_rr;force_fr" or "none"),
//   fdi, r_* (the detector's residuals),
// line 2 "# units: -,s,m,..." (one per column). Numbers are written in shortest round-trip
// form, so a CSV reproduces doubles exactly; t is the sample instant ("10.0964", as the
// project prints times: util/sample_time.hpp) when the sample period is known.
// Rows are formatted into a chunk buffer and written a chunk at a time. A write that fails
// (a full disk) leaves no partial row: the file is cut back to its last whole row, and a line
// "# truncated: REASON" ends it where one still fits.
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "suspftc/io/recorder.hpp"
#include "suspftc/sim/sample.hpp"

namespace suspftc {

std::vector<std::string> csv_columns();

// The text of rows, as a CsvRecorder writes them: also for a thread that formats rows beside
// the writer's (io/recorder.cpp). Each formatter keeps the texts of the columns that change
// rarely; two formatters of one recording write the same bytes for the same sample.
class CsvRowFormatter {
 public:
  explicit CsvRowFormatter(double sample_period_s);
  // The row of `s` with its newline at buffer[used..], the buffer grown as needed; returns
  // the bytes used after it.
  std::size_t append(std::vector<char>& buffer, std::size_t used, const Sample& s);

 private:
  double sample_period_s_ = 0.0;
  int t_decimals_ = -1;  // the sample instant's decimals; -1: t in shortest form
  bool first_ = true;
  FaultMask last_faults_{};
  ActuatorFaultMask last_actuator_faults_{};
  FtcStatus last_ftc_;
  SaturationMask last_saturated_ = 0;
  FdiStatus last_fdi_;
  std::string faults_text_, ftc_text_, saturated_text_, fdi_text_;
};

class CsvRecorder final : public Recorder {
 public:
  static constexpr std::size_t kDefaultChunkBytes = 1 << 20;
  // Throws std::runtime_error naming the path. `chunk_bytes`: the rows are written once the
  // buffer holds that much. `max_bytes`: a test's full disk, the file refuses bytes past it
  // (0: no limit but the file system's).
  explicit CsvRecorder(const std::string& path, const RecordingInfo& info = {},
                       std::size_t chunk_bytes = kDefaultChunkBytes, std::uint64_t max_bytes = 0);
  ~CsvRecorder() override;
  CsvRecorder(const CsvRecorder&) = delete;
  CsvRecorder& operator=(const CsvRecorder&) = delete;

  // Throws std::runtime_error naming the file when a chunk cannot be written; the recording
  // has stopped then (later writes are refused with the same error).
  void write(const Sample& s) override;
  // Whole rows formatted elsewhere (a CsvRowFormatter of this recording's sample period):
  // text[0, bytes), `rows` of them, written as write() writes its own. Not copied: `text`
  // becomes the recorder's buffer, and the caller gets the recorder's old one for its next
  // rows.
  void write_rows_text(std::vector<char>& text, std::size_t bytes, std::uint64_t rows);
  void comment(std::string_view text) override;  // a line "# text" (readers: comment='#')
  void flush() override;
  void close() override;
  std::uint64_t rows() const override { return rows_; }
  const std::string& path() const override { return path_; }
  std::optional<std::string> failure() const override { return failure_; }

 private:
  void write_out();  // the buffer to the file, whole rows only
  [[noreturn]] void fail(const std::string& reason);

  int fd_ = -1;
  std::string path_;
  std::uint64_t rows_ = 0;     // rows in the file or in the buffer
  std::uint64_t written_ = 0;  // bytes in the file
  std::uint64_t max_bytes_ = 0;
  std::size_t chunk_bytes_;
  CsvRowFormatter formatter_;
  std::vector<char> buffer_;  // whole lines; capacity chunk_bytes_ + a row
  std::size_t used_ = 0;
  std::optional<std::string> failure_;
};

}  // namespace suspftc
