#pragma once
// The MAT recorder's state and its writers, shared by its three sources: the recorder and what
// both formats share (mat_recorder.cpp), MAT 5's rows kept until close (mat5_file.cpp) and
// 7.3's HDF5 datasets written chunk by chunk (mat73_file.cpp). Private to the io library.
#include <hdf5.h>
#include <matio.h>

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "suspftc/io/mat_recorder.hpp"

namespace suspftc {
namespace mat_io {

struct VarDeleter {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using VarPtr = std::unique_ptr<matvar_t, VarDeleter>;

// A char row vector (MATLAB's 'text'); matio copies the bytes.
inline VarPtr char_var(const char* name, std::string_view text) {
  std::size_t dims[2] = {1, text.size()};
  return VarPtr(
      Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UTF8, 2, dims, const_cast<char*>(text.data()), 0));
}

// A column cell array of char row vectors (MATLAB's cellstr, n x 1).
inline VarPtr cellstr_var(const char* name, const std::vector<std::string>& texts) {
  std::size_t dims[2] = {texts.size(), 1};
  VarPtr cell(Mat_VarCreate(name, MAT_C_CELL, MAT_T_CELL, 2, dims, nullptr, 0));
  for (std::size_t i = 0; i < texts.size(); ++i) {
    // The cell owns its elements from here (Mat_VarFree of the cell frees them).
    Mat_VarSetCell(cell.get(), static_cast<int>(i), char_var(nullptr, texts[i]).release());
  }
  return cell;
}

// The HDF5 that Debian ships is not built thread-safe: the recorders of one process (susp
// record --all runs one per vehicle, each on its own writer thread) take turns in it.
inline std::recursive_mutex g_hdf5_mutex;

// MATLAB's documented limit of a MAT 5 (-v7) variable.
inline constexpr std::uint64_t kMat5MaxVariableBytes = std::uint64_t{1} << 31;

template <typename T>
VarPtr scalar_var(const char* name, matio_classes cls, matio_types type, T value) {
  std::size_t dims[2] = {1, 1};
  return VarPtr(Mat_VarCreate(name, cls, type, 2, dims, &value, 0));
}

// The codes of a text column: 1-based indices into its legend, the texts in the order they
// first appeared (MATLAB: legend(code) is the row's text).
struct TextColumn {
  std::vector<std::string> legend;
  std::int32_t code_of(const std::string& text) {
    const auto it = std::find(legend.begin(), legend.end(), text);
    if (it != legend.end()) return static_cast<std::int32_t>(it - legend.begin()) + 1;
    legend.push_back(text);
    return static_cast<std::int32_t>(legend.size());
  }
};

}  // namespace mat_io

struct MatRecorder::Impl {
  using VarPtr = mat_io::VarPtr;
  using TextColumn = mat_io::TextColumn;

  // A variable of `cols` columns, its chunk buffered column-major (MATLAB's order): element
  // (row i, column j) at j * chunk_rows + i.
  template <typename T>
  struct Column {
    Column(const char* name_, int cols_, matio_classes cls_, matio_types type_)
        : name(name_), cols(cols_), cls(cls_), type(type_) {}
    const char* name;
    int cols;
    matio_classes cls;
    matio_types type;
    std::vector<T> data;
    // MAT 5: the chunks so far as they were filled (column j of a chunk at j * chunk_rows),
    // and the rows of each: kept whole, not copied into growing columns, until close.
    std::vector<std::vector<T>> stored;
    std::vector<std::size_t> stored_rows;
    std::size_t kept = 0;  // rows in `stored`
    hid_t dataset = -1;    // 7.3: open from its first chunk to close
  };

  std::string path;
  RecordingInfo info;
  std::size_t chunk_rows;
  MatRecorder::Version version = MatRecorder::Version::kMat73;
  int t_decimals = -1;  // the sample instants' decimals; -1: t as the sample says
  // Why the recording stopped, once it has. `broken`: the file refused a write, and nothing
  // more may reach it; otherwise (the disk about to be full, MAT 5's limit) the file is
  // completed at close.
  std::optional<std::string> failure;
  bool broken = false;
  mat_t* mat = nullptr;
  hid_t hdf5_file = -1;  // matio's own handle of the file (not ours to close)
  std::uint64_t rows = 0;
  std::size_t pending = 0;  // rows in the buffers
  bool closed = false;
  std::vector<std::string> comments, gaps;

  Column<std::uint64_t> step{"step", 1, MAT_C_UINT64, MAT_T_UINT64};
  std::vector<Column<double>> reals;  // t, x, y, ... in file order (see the constructor)
  std::vector<Column<std::int32_t>> codes;
  TextColumn faults, ftc, saturated, fdi;
  // The text columns change rarely: their codes are looked up only on change.
  FaultMask last_faults{};
  ActuatorFaultMask last_actuator_faults{};
  FtcStatus last_ftc;
  SaturationMask last_saturated = 0;
  FdiStatus last_fdi;
  std::int32_t faults_code = 0, ftc_code = 0, saturated_code = 0, fdi_code = 0;

  enum Real : std::size_t {
    kT,
    kX,
    kY,
    kZdd,
    kThetadd,
    kPhidd,
    kF,
    kFd,
    kU,
    kZr,
    kZhat,
    kZdhat,
    kResidual,
    kAirborne
  };
  enum Code : std::size_t { kMode, kFaults, kFtc, kSaturated, kFdi };

  [[noreturn]] void fail(std::string_view what) const;

  // A write of the file failed inside HDF5 (the space check below did not see it coming: a
  // quota, another writer filling the disk). HDF5 may have written part of its metadata: the
  // file may not be readable (docs/formats.md). What follows must not make it worse nor crash:
  // HDF5 retries its caches at close, and a close that failed left the file open for HDF5's
  // exit handler, which crashed the process (SIGSEGV in H5F__close_cb). The descriptor is
  // pointed at an anonymous memory file from here: nothing more reaches the file, and HDF5's
  // close (its writes, its truncation) succeeds.
  [[noreturn]] void broke(std::string_view what);

  // The recording stops with its file whole: close() writes the rest.
  [[noreturn]] void stop(std::string what);

  // The sample instant as the project prints it ("10.0964"), read back: the double nearest
  // to step * Ts, as the CSV's text gives it.
  double instant(const Sample& s) const;

  template <typename T>
  void keep(Column<T>& c, std::size_t n);

  // MAT 5: one variable, the rows kept, compressed where that pays.
  template <typename T>
  void write_kept(const Column<T>& c);

  // MAT 5: whether zlib at least halves a variable, judged on a few pieces of it. zlib takes
  // ~30 ms a MB (35 MB/s on this project's machine) and shrinks a measured signal by ~7%
  // (x, y, the forces: full 64-bit doubles): compressing them made a run's close 20 times
  // longer than the run for a file 16% smaller. The steps, sample instants and text codes
  // shrink to a fifth or less: those are compressed (readers take either in one file).
  static bool compression_pays(const void* data, std::size_t bytes);

  // 7.3: the HDF5 type and MATLAB class of a column's elements.
  static hid_t h5_type(const Column<double>&) { return H5T_NATIVE_DOUBLE; }
  static hid_t h5_type(const Column<std::uint64_t>&) { return H5T_NATIVE_UINT64; }
  static hid_t h5_type(const Column<std::int32_t>&) { return H5T_NATIVE_INT32; }
  static const char* matlab_class(const Column<double>&) { return "double"; }
  static const char* matlab_class(const Column<std::uint64_t>&) { return "uint64"; }
  static const char* matlab_class(const Column<std::int32_t>&) { return "int32"; }

  // 7.3: a variable's dataset, as matio lays one out (HDF5 holds MATLAB's N x cols array
  // transposed, cols x N, with its class in the attribute MATLAB_class), but chunked one
  // recorder chunk per HDF5 chunk (cols x chunk_rows): an append of a whole chunk is one
  // chunk written as it is (H5Dwrite_chunk), with nothing read back and no part of a chunk
  // left empty. matio's appends (Mat_VarWriteAppend) chunk by at most 4 096 elements
  // whatever the append: a 1 000-row chunk of x took parts of eight HDF5 chunks, half of
  // them read back and written twice, and x's 22 columns filled 32 (a third of the file
  // empty); and each append opened and closed its dataset.
  template <typename T>
  void create(Column<T>& c);

  template <typename T>
  void append(Column<T>& c, std::size_t n);

  // 7.3: the rows that end the HDF5 chunk being filled (a whole chunk but after a flush).
  std::size_t chunk_end() const;

  // 7.3: the datasets closed (before matio closes the file, and after a failure).
  void close_datasets();

  std::uint64_t written = 0;  // rows in the file (7.3) or kept for it (MAT 5)
  // Room a 7.3 file keeps on its file system beside the chunk to write, for HDF5's metadata,
  // the legends and meta: a chunk that would leave less is not written (0: no check).
  std::uint64_t reserve_bytes = MatRecorder::kDefaultReserveBytes;

  // The bytes the file may still grow by: its file system's room for this user, and the
  // process's file size limit (RLIMIT_FSIZE).
  std::uint64_t room_left() const;

  // The bytes of a row: 8 per real or step, 4 per code.
  std::uint64_t row_bytes() const;

  void write_pending();
  void keep_pending(std::size_t n);    // MAT 5 (mat5_file.cpp)
  void append_pending(std::size_t n);  // 7.3 (mat73_file.cpp)
  // MAT 5 at close: the rows kept, as many as the file system takes (mat5_file.cpp).
  void write_mat5_rows();
  // 7.3 at close after a failed write: every object of the file closed, then the file; throws
  // the failure (mat73_file.cpp).
  [[noreturn]] void close_broken();

  // 7.3: the superblock's end of allocation kept ahead of the next chunk set (mat73_file.cpp).
  // HDF5 flushes a chunk's index before the superblock that records where the file's
  // allocations end, so a kill inside that flush left the newest chunk past the recorded end,
  // and readers refused it ("addr overflow"). After each flush the recorder writes a later end
  // into the superblock and extends the file to it (sparse), so that whatever HDF5 writes of
  // the next chunk set lies inside it; close() trims the file to HDF5's own end.
  // eoa_field_offset: where the superblock's end-of-allocation field is (0: not kept, the
  // superblock is not the version 0 one this knows).
  std::uint64_t eoa_field_offset = 0;
  bool superblock_probed = false;
  // HDF5's end of allocation at the last flush: the file's size as HDF5 sees it (the
  // file itself is longer by the part kept ahead), for the room check (0: not yet known).
  std::atomic<std::uint64_t> hdf5_end{0};
  void find_superblock(int fd);
  void keep_allocation_ahead();
  static void trim_to_allocation(const std::string& path, std::uint64_t eoa_field_offset);

  // matio keeps its HDF5 file to itself (mat_t is opaque); HDF5 lists the files open in the
  // process, and this recorder's is the one with its name.
  static hid_t open_hdf5_file(const std::string& name);

  // MAT 5 compresses a variable unless told not to (its rows: compression_pays); 7.3 never.
  void write_var(VarPtr v, const char* name, matio_compression z = MAT_COMPRESSION_ZLIB);

  // A recording with no rows still has every variable, 0 rows long.
  template <typename T>
  void write_empty(const Column<T>& c);

  VarPtr meta_var() const;
};

}  // namespace suspftc
