#pragma once
// Writes samples to a MATLAB MAT file, version 7.3 (HDF5), through libmatio. Every signal of
// the CSV is a variable of its own, N rows long, appended in chunks of `chunk_rows` rows
// (Mat_VarWriteAppend along the first dimension): a long recording holds one chunk in memory,
// never the run. The layout (t, step, x, y, the named columns, the text columns as codes with
// their legends, and the meta struct) is documented in docs/recordings.md.
#include <cstdint>
#include <memory>
#include <string>

#include "suspftc/io/recorder.hpp"

namespace suspftc {

class MatRecorder final : public Recorder {
 public:
  static constexpr std::size_t kDefaultChunkRows = 1000;
  // Throws std::runtime_error naming the path and why it cannot be created.
  MatRecorder(const std::string& path, const RecordingInfo& info,
              std::size_t chunk_rows = kDefaultChunkRows);
  ~MatRecorder() override;
  MatRecorder(const MatRecorder&) = delete;
  MatRecorder& operator=(const MatRecorder&) = delete;

  void write(const Sample& s) override;
  void comment(std::string_view text) override;  // meta.comments (and meta.gaps for "gap: ...")
  void flush() override;                         // the buffered rows, as a (short) chunk
  void close() override;                         // legends, meta, and the file closed
  std::uint64_t rows() const override;
  const std::string& path() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace suspftc
