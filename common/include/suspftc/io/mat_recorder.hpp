#pragma once
// Writes samples to a MATLAB MAT file through libmatio (layout: docs/formats.md; t, step, x,
// y, the named columns, the text columns as codes with their legends, `columns` and `units`
// naming every column, and the meta struct).
// Version 7.3 (HDF5): every variable N rows long, appended in chunks of `chunk_rows` rows
// (one HDF5 chunk each, written as it is) and flushed at each: a long recording holds one
// chunk in memory, and a killed one keeps its chunks. A chunk that cannot be written
// stops the recording; the file keeps the chunks before it (HDF5 is kept from writing its
// caches over them, docs/formats.md), and a file system about to be full stops it before,
// with room left for the legends and meta.
// Version 5 ("-v7", what scipy.io.loadmat and Octave read): the same variables, compressed
// where zlib at least halves them (steps, instants, codes; not the measured signals);
// MAT 5 cannot grow a variable, so the run is held in memory and written at close (at most
// 2 GiB per variable: the recording stops there).
#include <cstdint>
#include <memory>
#include <string>

#include "suspftc/io/recorder.hpp"

namespace suspftc {

class MatRecorder final : public Recorder {
 public:
  static constexpr std::size_t kDefaultChunkRows = 1000;
  // 7.3: the room a file keeps on its file system beside the next chunk (for HDF5's metadata,
  // the legends and meta); 0: no check (tests of a failure HDF5 meets itself).
  static constexpr std::uint64_t kDefaultReserveBytes = 256 * 1024;
  enum class Version : std::uint8_t { kMat73, kMat5 };
  // Throws std::runtime_error naming the path and why it cannot be created.
  MatRecorder(const std::string& path, const RecordingInfo& info,
              std::size_t chunk_rows = kDefaultChunkRows, Version version = Version::kMat73,
              std::uint64_t reserve_bytes = kDefaultReserveBytes);
  ~MatRecorder() override;
  MatRecorder(const MatRecorder&) = delete;
  MatRecorder& operator=(const MatRecorder&) = delete;

  void write(const Sample& s) override;
  void comment(std::string_view text) override;  // meta.comments (and meta.gaps for "gap: ...")
  void flush() override;                         // the buffered rows, as a (short) chunk
  void close() override;                         // legends, meta, and the file closed
  std::uint64_t rows() const override;
  const std::string& path() const override;
  std::optional<std::string> failure() const override;
  std::uint64_t bytes() const override;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace suspftc
