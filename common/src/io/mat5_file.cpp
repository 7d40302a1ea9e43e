// The MAT 5 file's writer: the rows kept chunk by chunk until close, then one variable each,
// compressed where that pays.
#include <fmt/format.h>
#include <matio.h>
#include <zlib.h>

#include <algorithm>
#include <vector>

#include "mat_impl.hpp"

namespace suspftc {

using namespace mat_io;  // kMat5MaxVariableBytes

template <typename T>
void MatRecorder::Impl::keep(Column<T>& c, std::size_t n) {
  c.stored.push_back(std::move(c.data));
  c.stored_rows.push_back(n);
  c.kept += n;
  c.data.resize(chunk_rows * static_cast<std::size_t>(c.cols));
}

template <typename T>
void MatRecorder::Impl::write_kept(const Column<T>& c) {
  // The first `rows` rows (fewer than kept when the disk has no room for all).
  const std::size_t n = std::min<std::size_t>(c.kept, rows);
  std::vector<T> all(n * static_cast<std::size_t>(c.cols));
  std::size_t row = 0;
  for (std::size_t k = 0; k < c.stored.size() && row < n; ++k) {
    const std::size_t take = std::min(c.stored_rows[k], n - row);
    for (std::size_t j = 0; j < static_cast<std::size_t>(c.cols); ++j) {
      const T* from = &c.stored[k][j * chunk_rows];
      std::copy(from, from + take, &all[j * n + row]);
    }
    row += take;
  }
  std::size_t dims[2] = {n, static_cast<std::size_t>(c.cols)};
  VarPtr v(Mat_VarCreate(c.name, c.cls, c.type, 2, dims, all.empty() ? nullptr : all.data(),
                         MAT_F_DONT_COPY_DATA));
  write_var(std::move(v), c.name,
            compression_pays(all.data(), all.size() * sizeof(T)) ? MAT_COMPRESSION_ZLIB
                                                                 : MAT_COMPRESSION_NONE);
}

bool MatRecorder::Impl::compression_pays(const void* data, std::size_t bytes) {
  constexpr std::size_t kPiece = 4096, kPieces = 4;
  const auto* begin = static_cast<const unsigned char*>(data);
  std::vector<unsigned char> out(compressBound(kPiece));
  std::size_t raw = 0, packed = 0;
  for (std::size_t i = 0; i < kPieces; ++i) {
    // Spread over the variable (its columns follow each other): a run's start is often
    // quieter than the rest.
    const std::size_t at = bytes > kPiece ? (bytes - kPiece) * (2 * i + 1) / (2 * kPieces) : 0;
    const std::size_t n = std::min(kPiece, bytes - at);
    uLongf got = out.size();
    if (n == 0 || compress2(out.data(), &got, begin + at, n, Z_BEST_SPEED) != Z_OK) return true;
    raw += n;
    packed += got;
    if (bytes <= kPiece) break;
  }
  return raw > 0 && 2 * packed <= raw;
}

void MatRecorder::Impl::keep_pending(std::size_t n) {
  if ((written + n) * 8 * kNumStates > kMat5MaxVariableBytes) {
    rows = written;
    stop(
        fmt::format("a MAT 5 variable holds at most 2 GiB, {} rows (--format mat for "
                    "longer runs)",
                    written));
  }
  keep(step, n);
  for (auto& c : reals) keep(c, n);
  for (auto& c : codes) keep(c, n);
  written += n;
}

void MatRecorder::Impl::write_mat5_rows() {
  // A MAT 5 file that a full disk cuts short loads nowhere: the rows that fit uncompressed
  // (compressed they take less) are written, and the file says it stopped.
  if (reserve_bytes > 0) {
    const std::uint64_t room = room_left();
    const std::uint64_t need = written * row_bytes() + reserve_bytes;
    if (room < need) {
      const std::uint64_t fit = room > reserve_bytes ? (room - reserve_bytes) / row_bytes() : 0;
      failure = fmt::format(
          "record file {}: its file system is almost full ({} bytes left, {} rows need {}): "
          "the first {} rows written",
          path, room, written, need, fit);
      rows = written = fit;
    }
  }
  write_kept(step);
  for (const auto& c : reals) write_kept(c);
  for (const auto& c : codes) write_kept(c);
}

}  // namespace suspftc
