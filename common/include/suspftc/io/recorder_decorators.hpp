#pragma once
// What a user chooses of a recording beside its format (docs/recording.md): its rate (every
// k-th sample), a size at which it stops, and parts by size or by sim time with an index.
// Decorators of a Recorder, shared by suspd --record and susp record.
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "suspftc/io/recorder.hpp"

namespace suspftc {

// "10M" -> 10 * 2^20 bytes. A number (decimals allowed) and a unit: none or B (bytes), K, M,
// G, T or KiB, MiB, GiB, TiB (powers of 1024, as split(1) reads them), KB, MB, GB, TB (powers
// of 1000). Throws std::invalid_argument naming `option` for anything else or for 0.
std::uint64_t parse_byte_size(std::string_view text, std::string_view option);

// The decimation of a stream to `rate_hz`: one sample in k, k = round(source rate / rate_hz),
// as a stride in steps (the recorded samples are those whose step is a multiple of it, so
// their step numbers are kept). The stream has one sample every `source_every_steps` steps of
// `sample_period_s`. Refused (std::invalid_argument naming `option`, the rate and the nearest
// reachable ones) when rate_hz is not positive, above the stream's rate, or more than 1% away
// from the stream's rate divided by an integer.
inline constexpr double kRateTolerance = 0.01;
std::uint64_t decimation_steps(double rate_hz, double sample_period_s,
                               std::uint64_t source_every_steps, std::string_view option);

struct Scenario;  // config/scenario.hpp

// A run of `scenario` as its recording's meta describes it, the same for suspd --record and
// suspsim run --record: the scenario's name, seed and sample period, the file it came from ("" for
// the built-in default) and the --set overrides in order. vehicle_id is left for the caller.
RecordingInfo scenario_recording_info(const Scenario& scenario, std::string source,
                                      std::string scenario_file,
                                      std::vector<std::string> overrides);

// The stride in steps of a scenario's recording: decimation_steps of `rate_hz` when the user gave
// one (`option` names the flag in its error), else the scenario's record_every.
std::uint64_t scenario_record_stride(const Scenario& scenario, std::optional<double> rate_hz,
                                     std::string_view option);

// Writes the samples whose step is a multiple of every_steps; everything else goes through.
class DecimatingRecorder final : public Recorder {
 public:
  DecimatingRecorder(std::unique_ptr<Recorder> inner, std::uint64_t every_steps);
  void write(const Sample& s) override;
  void comment(std::string_view text) override { inner_->comment(text); }
  void flush() override { inner_->flush(); }
  void close() override { inner_->close(); }
  std::uint64_t rows() const override { return inner_->rows(); }
  const std::string& path() const override { return inner_->path(); }
  bool full() const override { return inner_->full(); }
  std::uint64_t bytes() const override { return inner_->bytes(); }
  std::optional<std::string> failure() const override { return inner_->failure(); }

 private:
  std::unique_ptr<Recorder> inner_;
  std::uint64_t every_;
};

struct SplitOptions {
  std::optional<std::uint64_t> part_bytes;  // --split-size: a new part once a part reaches it
  std::optional<double> part_duration_s;    // --split-duration: a new part every D sim seconds
  std::optional<std::uint64_t> max_bytes;   // --max-size: all parts together; the end
  bool splits() const { return part_bytes.has_value() || part_duration_s.has_value(); }
};

// One part of a split recording, as its index lists it.
struct RecordingPart {
  std::string path;
  std::uint64_t rows = 0;
  std::uint64_t first_step = 0, last_step = 0;
  double first_t_s = 0.0, last_t_s = 0.0;
};

// A recording in numbered parts (run.csv -> run_0000.csv, run_0001.csv, ...) each opened
// through make_recorder with the same format and info, listed in an index (run_index.csv:
// part, file, rows, first and last step and time), rewritten whenever a part is closed, so a
// recording cut short still lists its finished parts. A part is closed after the row that
// brings it to --split-size, or before the first row D sim seconds after its own first row; the
// next part opens with the next row (a part is never empty, but for part 0 of a recording
// without rows). With only max_bytes, one file at `path` itself and no index. Sizes are the
// files' sizes on disk, read after a flush at rows chosen so that a part or the recording
// passes its limit by less than one row (a MAT file: one flushed chunk).
class SplittingRecorder final : public Recorder {
 public:
  // Opens the first part; throws as make_recorder does.
  SplittingRecorder(std::string path, RecordFormat format, RecordingInfo info, SplitOptions o);
  ~SplittingRecorder() override;
  void write(const Sample& s) override;
  void comment(std::string_view text) override;
  void flush() override;
  void close() override;
  std::uint64_t rows() const override { return rows_; }
  const std::string& path() const override { return path_; }
  bool full() const override { return full_; }
  std::uint64_t bytes() const override { return closed_bytes_ + (part_ ? part_->bytes() : 0); }
  // The open part's failure (a part that failed stops the recording: no part opens after it).
  std::optional<std::string> failure() const override {
    return part_ ? part_->failure() : std::nullopt;
  }
  const std::vector<RecordingPart>& parts() const { return parts_; }

  static std::string part_path(const std::string& path, std::size_t index);
  static std::string index_path(const std::string& path);

 private:
  void open_part();
  void close_part();
  void write_index() const;
  void check_size(const Sample& s);

  std::string path_;
  RecordFormat format_;
  RecordingInfo info_;
  SplitOptions o_;
  std::unique_ptr<Recorder> part_;
  std::vector<RecordingPart> parts_;
  std::uint64_t rows_ = 0;
  std::uint64_t closed_bytes_ = 0;  // of the parts closed
  std::uint64_t since_check_ = 0, check_every_ = 1;
  std::uint64_t checked_rows_ = 0, checked_size_ = 0;  // the part at the last look
  bool roll_ = false;  // the part is complete: the next row opens the next one
  bool full_ = false;
  bool closed_ = false;
};

// A recording as the user chose it: make_recorder's file, split or bounded (SplittingRecorder)
// when `split` asks for it, thinned to every `every_steps`-th step (DecimatingRecorder) when
// that is more than 1.
std::unique_ptr<Recorder> make_recorder(const std::string& path, RecordFormat format,
                                        const RecordingInfo& info, std::uint64_t every_steps,
                                        const SplitOptions& split);

}  // namespace suspftc
