#pragma once
// A recording of the sampled run: one row per recorded sample, in CSV or in a MATLAB file
// (docs/formats.md: the columns, their units, the layouts, who reads what, what a full disk
// or a kill leaves). suspd --record and susp record write through this interface and do not
// know which format they write.
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "suspftc/sim/sample.hpp"

namespace suspftc {

// kMat: MAT 7.3 (HDF5), appended chunk by chunk: any length, survives a kill up to its last
// chunk; h5py and MATLAB read it. kMat5: MAT 5 ("-v7"), the variables that zlib at least
// halves compressed: scipy.io.loadmat, Octave and MATLAB read it; at most 2 GiB per variable,
// held in memory and written at close.
enum class RecordFormat : std::uint8_t { kCsv, kMat, kMat5 };
inline constexpr std::array<std::string_view, 3> kRecordFormatNames = {"csv", "mat", "mat5"};
std::string_view to_string(RecordFormat format);
// "csv", "mat" (or its other name "mat73") or "mat5"; nothing for any other name.
std::optional<RecordFormat> record_format_from_string(std::string_view name);
// The format a record file is written in: `requested` when given (--format), else the path's
// extension (".mat" for MAT 7.3, anything else CSV, the default). Throws std::invalid_argument
// naming the option for an unknown --format, and for a requested format that contradicts the
// extension (--format csv --out run.mat), so a file is never named for what it is not.
RecordFormat record_format_for(const std::string& path,
                               const std::optional<std::string>& requested);

// One column of a recording: its CSV name and its unit ("1" for a ratio, "-" for a count or
// a text). The CSV's header and its "# units:" line, and a MAT file's `columns` and `units`.
struct RecordColumn {
  std::string name;
  std::string unit;
};
const std::vector<RecordColumn>& record_columns();

// What a file says about the run beside its rows. The CSV carries none of it (so that susp
// record and suspd --record stay the same bytes); the MAT file keeps it in its `meta` struct.
struct RecordingInfo {
  std::string source;  // "suspd" or "susp record"
  std::string vehicle_id;
  double sample_period_s = 0.0;
  std::string scenario;                // its name ("" when the writer does not know it)
  std::string scenario_file;           // "" for the built-in default
  std::optional<std::uint64_t> seed;   // the scenario seed
  std::vector<std::string> overrides;  // suspd --set key=value, in order
};

class Recorder {
 public:
  virtual ~Recorder() = default;
  // One sample as a row. Throws std::runtime_error naming the file when it cannot be written.
  virtual void write(const Sample& s) = 0;
  // A note about the recording ("gaps: none", "gap: after step A came step B", "halted ..."):
  // a "# text" line in a CSV, an entry of meta.comments in a MAT file.
  virtual void comment(std::string_view text) = 0;
  // Everything written so far reaches the file (a MAT file: the rows buffered for the next
  // chunk).
  virtual void flush() = 0;
  // The file is complete (a MAT file: its legends and meta written, the file closed); throws
  // when that fails. The destructor closes a recorder not closed, swallowing the error.
  virtual void close() = 0;
  virtual std::uint64_t rows() const = 0;
  virtual const std::string& path() const = 0;
  // The bytes the recording has written to its file so far, as --split-size and --max-size
  // count them (after a flush()): the file's size (0 before it exists), but for a MAT 7.3 file
  // the end of HDF5's allocations, which an open file runs past by the part kept ahead of them
  // (docs/formats.md).
  virtual std::uint64_t bytes() const;
  // True once a size limit (--max-size, io/recorder_decorators.hpp) was reached: the file
  // says so in a comment, and rows are not written from there on; comments still are.
  virtual bool full() const { return false; }
  // Why the recording stopped early (a full disk: "write to record file F failed: ..."), once
  // it has; close() throws the same text. Nothing while every row reached the file.
  virtual std::optional<std::string> failure() const { return std::nullopt; }
};

// Opens `path` for writing in `format`; throws std::runtime_error naming the path and why it
// cannot be opened (nothing is recorded then). The recorder formats and writes on a thread of
// its own, fed chunks of samples through a bounded queue: write() copies the sample and
// returns; when the writer falls behind by the whole queue, write() waits (a sample is never
// dropped), or for a CSV formats that chunk itself on the caller's thread. A write that fails
// stops the recording: the file keeps what was written before (docs/formats.md), and from then
// on write() throws the failure (the writer's, a few chunks after the row that met it),
// failure() says it, and close() throws it again.
std::unique_ptr<Recorder> make_recorder(const std::string& path, RecordFormat format,
                                        const RecordingInfo& info = {});
// The same recorder on the caller's thread (each write() formats and writes; a failed write
// throws): for tests and for the writer thread itself.
std::unique_ptr<Recorder> make_direct_recorder(const std::string& path, RecordFormat format,
                                               const RecordingInfo& info = {});

}  // namespace suspftc
