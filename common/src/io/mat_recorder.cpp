#include "suspftc/io/mat_recorder.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <hdf5.h>
#include <matio.h>
#include <sys/mman.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <stdexcept>
#include <utility>
#include <vector>

#include "suspftc/io/instant_digits.hpp"
#include "suspftc/util/sample_time.hpp"

#if __has_include("suspftc_version.hpp")
#include "suspftc_version.hpp"
#endif
#ifndef SUSPFTC_CODE_VERSION
#define SUSPFTC_CODE_VERSION "unknown"
#endif

namespace suspftc {
namespace {

struct VarDeleter {
  void operator()(matvar_t* v) const { Mat_VarFree(v); }
};
using VarPtr = std::unique_ptr<matvar_t, VarDeleter>;

// A char row vector (MATLAB's 'text'); matio copies the bytes.
VarPtr char_var(const char* name, std::string_view text) {
  std::size_t dims[2] = {1, text.size()};
  return VarPtr(
      Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UTF8, 2, dims, const_cast<char*>(text.data()), 0));
}

// A column cell array of char row vectors (MATLAB's cellstr, n x 1).
VarPtr cellstr_var(const char* name, const std::vector<std::string>& texts) {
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
std::recursive_mutex g_hdf5_mutex;

// MATLAB's documented limit of a MAT 5 (-v7) variable.
constexpr std::uint64_t kMat5MaxVariableBytes = std::uint64_t{1} << 31;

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

}  // namespace

struct MatRecorder::Impl {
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

  [[noreturn]] void fail(std::string_view what) const {
    throw std::runtime_error(fmt::format("write to record file {} failed: {}", path, what));
  }

  // A write of the file failed inside HDF5 (the space check below did not see it coming: a
  // quota, another writer filling the disk). HDF5 may have written part of its metadata: the
  // file may not be readable (docs/formats.md). What follows must not make it worse nor crash:
  // HDF5 retries its caches at close, and a close that failed left the file open for HDF5's
  // exit handler, which crashed the process (SIGSEGV in H5F__close_cb). The descriptor is
  // pointed at an anonymous memory file from here: nothing more reaches the file, and HDF5's
  // close (its writes, its truncation) succeeds.
  [[noreturn]] void broke(std::string_view what) {
    broken = true;
    rows = written;
    failure = fmt::format("write to record file {} failed: {}", path, what);
    void* handle = nullptr;
    if (hdf5_file >= 0 && H5Fget_vfd_handle(hdf5_file, H5P_DEFAULT, &handle) >= 0 && handle) {
      const int fd = *static_cast<int*>(handle);
      const int sink = ::memfd_create("suspftc-record-failed", MFD_CLOEXEC);
      if (sink >= 0) {
        ::dup3(sink, fd, O_CLOEXEC);
        ::close(sink);
      }
    }
    throw std::runtime_error(*failure);
  }

  // The recording stops with its file whole: close() writes the rest.
  [[noreturn]] void stop(std::string what) {
    failure = fmt::format("record file {}: {}", path, what);
    throw std::runtime_error(*failure);
  }

  // The sample instant as the project prints it ("10.0964"), read back: the double nearest
  // to step * Ts, as the CSV's text gives it.
  double instant(const Sample& s) const {
    if (t_decimals < 0) return s.t_s;
    if (const auto digits = instant_digits(s.step, info.sample_period_s, t_decimals))
      return static_cast<double>(*digits) / kPow10[t_decimals];
    char text[64];
    const auto printed =
        std::to_chars(text, text + sizeof text, static_cast<double>(s.step) * info.sample_period_s,
                      std::chars_format::fixed, t_decimals);
    double t = s.t_s;
    std::from_chars(text, printed.ptr, t);
    return t;
  }

  template <typename T>
  void keep(Column<T>& c, std::size_t n) {
    c.stored.push_back(std::move(c.data));
    c.stored_rows.push_back(n);
    c.kept += n;
    c.data.resize(chunk_rows * static_cast<std::size_t>(c.cols));
  }

  // MAT 5: one variable, the rows kept, compressed where that pays.
  template <typename T>
  void write_kept(const Column<T>& c) {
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

  // MAT 5: whether zlib at least halves a variable, judged on a few pieces of it. zlib takes
  // ~30 ms a MB (35 MB/s on this project's machine) and shrinks a measured signal by ~7%
  // (x, y, the forces: full 64-bit doubles): compressing them made a run's close 20 times
  // longer than the run for a file 16% smaller. The steps, sample instants and text codes
  // shrink to a fifth or less: those are compressed (readers take either in one file).
  static bool compression_pays(const void* data, std::size_t bytes) {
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
  void create(Column<T>& c) {
    const hsize_t cols = static_cast<hsize_t>(c.cols);
    const hsize_t dims[2] = {cols, 0}, max_dims[2] = {cols, H5S_UNLIMITED};
    const hsize_t chunk[2] = {cols, chunk_rows};
    const hid_t space = H5Screate_simple(2, dims, max_dims);
    const hid_t dcpl = H5Pcreate(H5P_DATASET_CREATE);
    H5Pset_chunk(dcpl, 2, chunk);
    c.dataset = H5Dcreate2(hdf5_file, c.name, h5_type(c), space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
    H5Pclose(dcpl);
    H5Sclose(space);
    if (c.dataset < 0) broke(fmt::format("variable {}: cannot create its dataset", c.name));
    const char* cls = matlab_class(c);
    const hid_t text = H5Tcopy(H5T_C_S1);
    H5Tset_size(text, std::strlen(cls));
    const hid_t scalar = H5Screate(H5S_SCALAR);
    const hid_t attr =
        H5Acreate2(c.dataset, "MATLAB_class", text, scalar, H5P_DEFAULT, H5P_DEFAULT);
    const herr_t wrote = attr < 0 ? -1 : H5Awrite(attr, text, cls);
    if (attr >= 0) H5Aclose(attr);
    H5Sclose(scalar);
    H5Tclose(text);
    if (wrote < 0) broke(fmt::format("variable {}: cannot write its MATLAB_class", c.name));
  }

  template <typename T>
  void append(Column<T>& c, std::size_t n) {
    if (c.dataset < 0) create(c);
    const hsize_t cols = static_cast<hsize_t>(c.cols);
    const hsize_t size[2] = {cols, written + n};
    if (H5Dset_extent(c.dataset, size) < 0)
      broke(fmt::format("variable {}: growing it to {} rows{}", c.name, written + n,
                        errno != 0 ? fmt::format(" ({})", std::strerror(errno)) : ""));
    herr_t wrote = 0;
    if (n == chunk_rows && written % chunk_rows == 0) {
      // The buffer is the chunk: element (row i, column j) at j * chunk_rows + i.
      const hsize_t offset[2] = {0, written};
      wrote =
          H5Dwrite_chunk(c.dataset, H5P_DEFAULT, 0, offset, n * cols * sizeof(T), c.data.data());
    } else {
      // A short chunk (flush, close) or the rest of the HDF5 chunk one began: the first n
      // rows of the buffer to rows written.. of the file.
      const hsize_t buffer[2] = {cols, chunk_rows}, zero[2] = {0, 0}, count[2] = {cols, n};
      const hsize_t start[2] = {0, written};
      const hid_t memory = H5Screate_simple(2, buffer, nullptr);
      H5Sselect_hyperslab(memory, H5S_SELECT_SET, zero, nullptr, count, nullptr);
      const hid_t file = H5Dget_space(c.dataset);
      H5Sselect_hyperslab(file, H5S_SELECT_SET, start, nullptr, count, nullptr);
      wrote = H5Dwrite(c.dataset, h5_type(c), memory, file, H5P_DEFAULT, c.data.data());
      H5Sclose(file);
      H5Sclose(memory);
    }
    if (wrote < 0)
      broke(fmt::format("variable {}: appending {} rows after row {}{}", c.name, n, written,
                        errno != 0 ? fmt::format(" ({})", std::strerror(errno)) : ""));
  }

  // 7.3: the rows that end the HDF5 chunk being filled (a whole chunk but after a flush).
  std::size_t chunk_end() const {
    return version == MatRecorder::Version::kMat73 ? chunk_rows - written % chunk_rows : chunk_rows;
  }

  // 7.3: the datasets closed (before matio closes the file, and after a failure).
  void close_datasets() {
    auto close = [](auto& c) {
      if (c.dataset >= 0) H5Dclose(std::exchange(c.dataset, -1));
    };
    close(step);
    for (auto& c : reals) close(c);
    for (auto& c : codes) close(c);
  }

  std::uint64_t written = 0;  // rows in the file (7.3) or kept for it (MAT 5)
  // Room a 7.3 file keeps on its file system beside the chunk to write, for HDF5's metadata,
  // the legends and meta: a chunk that would leave less is not written (0: no check).
  std::uint64_t reserve_bytes = MatRecorder::kDefaultReserveBytes;

  // The bytes the file may still grow by: its file system's room for this user, and the
  // process's file size limit (RLIMIT_FSIZE).
  std::uint64_t room_left() const {
    std::uint64_t room = UINT64_MAX;
    struct statvfs fs {};
    if (::statvfs(path.c_str(), &fs) == 0)
      room = static_cast<std::uint64_t>(fs.f_bavail) * fs.f_frsize;
    rlimit limit{};
    struct stat st {};
    if (::getrlimit(RLIMIT_FSIZE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY &&
        ::stat(path.c_str(), &st) == 0) {
      const std::uint64_t cap = static_cast<std::uint64_t>(limit.rlim_cur);
      const auto size = static_cast<std::uint64_t>(st.st_size);
      room = std::min<std::uint64_t>(room, cap > size ? cap - size : 0);
    }
    return room;
  }

  // The bytes of a row: 8 per real or step, 4 per code.
  std::uint64_t row_bytes() const {
    std::uint64_t b = 8;
    for (const auto& c : reals) b += 8 * static_cast<std::uint64_t>(c.cols);
    return b + 4 * codes.size();
  }

  void write_pending() {
    if (pending == 0 || failure) return;
    const std::size_t n = pending;
    pending = 0;  // a failed chunk is not written twice
    if (version == MatRecorder::Version::kMat5) {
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
      return;
    }
    // The disk about to be full (or the process's file size limit): the recording stops
    // while the file can still be completed. HDF5 meeting a full disk itself leaves a file
    // that no reader opens ("truncated file": its superblock written, its data not).
    if (reserve_bytes > 0) {
      const std::uint64_t room = room_left();
      const std::uint64_t need = n * row_bytes() + reserve_bytes;
      if (room < need) {
        rows = written;
        stop(
            fmt::format("its file system is almost full ({} bytes left, the next chunk and the "
                        "file's end need {})",
                        room, need));
      }
    }
    errno = 0;
    const std::lock_guard hdf5(g_hdf5_mutex);
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // this thread's errors: exceptions too
    append(step, n);
    for (auto& c : reals) append(c, n);
    for (auto& c : codes) append(c, n);
    // HDF5 keeps the file's metadata in memory until it is flushed: a recorder killed without
    // a flush (SIGKILL, a crash) left a file with no variable at all. Flushed at each chunk, it
    // keeps every chunk written (without the legends and meta, which close() writes).
    if (hdf5_file >= 0 && H5Fflush(hdf5_file, H5F_SCOPE_LOCAL) < 0)
      broke(fmt::format("flushing a chunk after row {}", written));
    written += n;
  }

  // matio keeps its HDF5 file to itself (mat_t is opaque); HDF5 lists the files open in the
  // process, and this recorder's is the one with its name.
  static hid_t open_hdf5_file(const std::string& name) {
    const ssize_t count = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_FILE);
    if (count <= 0) return -1;
    std::vector<hid_t> ids(static_cast<std::size_t>(count));
    const ssize_t got = H5Fget_obj_ids(H5F_OBJ_ALL, H5F_OBJ_FILE, ids.size(), ids.data());
    for (ssize_t i = 0; i < got; ++i) {
      std::string file(1024, '\0');
      const ssize_t length =
          H5Fget_name(ids[static_cast<std::size_t>(i)], file.data(), file.size());
      if (length > 0 && file.compare(0, static_cast<std::size_t>(length), name) == 0 &&
          static_cast<std::size_t>(length) == name.size())
        return ids[static_cast<std::size_t>(i)];
    }
    return -1;
  }

  // MAT 5 compresses a variable unless told not to (its rows: compression_pays); 7.3 never.
  void write_var(VarPtr v, const char* name, matio_compression z = MAT_COMPRESSION_ZLIB) {
    if (version == MatRecorder::Version::kMat73) z = MAT_COMPRESSION_NONE;
    if (!v || Mat_VarWrite(mat, v.get(), z) != 0) {
      if (version == MatRecorder::Version::kMat73) broke(fmt::format("variable {}", name));
      fail(fmt::format("variable {}", name));
    }
  }

  // A recording with no rows still has every variable, 0 rows long.
  template <typename T>
  void write_empty(const Column<T>& c) {
    std::size_t dims[2] = {0, static_cast<std::size_t>(c.cols)};
    write_var(VarPtr(Mat_VarCreate(c.name, c.cls, c.type, 2, dims, nullptr, 0)), c.name);
  }

  VarPtr meta_var() const {
    // Null-terminated, as Mat_VarCreateStruct2 takes it.
    static constexpr const char* kFields[] = {
        "format",   "source",        "version", "vehicle",   "sample_period_s",
        "scenario", "scenario_file", "seed",    "overrides", "comments",
        "gaps",     "rows",          "stopped", nullptr};
    std::size_t dims[2] = {1, 1};
    VarPtr meta(Mat_VarCreateStruct2("meta", 2, dims, kFields));
    auto set = [&](const char* field, VarPtr v) {
      Mat_VarSetStructFieldByName(meta.get(), field, 0, v.release());
    };
    set("format", char_var(nullptr, "suspftc recording 1"));
    set("source", char_var(nullptr, info.source));
    set("version", char_var(nullptr, SUSPFTC_CODE_VERSION));
    set("vehicle", char_var(nullptr, info.vehicle_id));
    set("sample_period_s", scalar_var(nullptr, MAT_C_DOUBLE, MAT_T_DOUBLE, info.sample_period_s));
    set("scenario", char_var(nullptr, info.scenario));
    set("scenario_file", char_var(nullptr, info.scenario_file));
    if (info.seed) {
      set("seed", scalar_var(nullptr, MAT_C_UINT64, MAT_T_UINT64, *info.seed));
    } else {
      std::size_t none[2] = {0, 0};
      set("seed", VarPtr(Mat_VarCreate(nullptr, MAT_C_UINT64, MAT_T_UINT64, 2, none, nullptr, 0)));
    }
    set("overrides", cellstr_var(nullptr, info.overrides));
    set("comments", cellstr_var(nullptr, comments));
    set("gaps", cellstr_var(nullptr, gaps));
    set("rows", scalar_var(nullptr, MAT_C_UINT64, MAT_T_UINT64, rows));
    set("stopped", char_var(nullptr, failure ? *failure : std::string()));
    return meta;
  }
};

MatRecorder::MatRecorder(const std::string& path, const RecordingInfo& info, std::size_t chunk_rows,
                         Version version, std::uint64_t reserve_bytes)
    : impl_(std::make_unique<Impl>()) {
  const std::lock_guard hdf5(g_hdf5_mutex);
  // HDF5's exit handler closes the files still open at exit; one whose close had failed (a
  // full disk) crashed it (SIGSEGV in H5F__close_cb). Every file this recorder opens is closed
  // by it, or abandoned after a failure: HDF5 stays out of the exit. Before HDF5's first use.
  static const bool no_atexit [[maybe_unused]] = (H5dont_atexit(), true);
  Impl& m = *impl_;
  m.reserve_bytes = reserve_bytes;
  m.path = path;
  m.info = info;
  m.chunk_rows = std::max<std::size_t>(chunk_rows, 1);
  m.version = version;
  if (std::isfinite(info.sample_period_s) && info.sample_period_s > 0.0) {
    const std::string one = sample_instant(1, info.sample_period_s);
    const auto dot = one.find('.');
    m.t_decimals = dot == std::string::npos ? 0 : static_cast<int>(one.size() - dot - 1);
  }
  // The C library's own answer first: HDF5's refusal would say only "unable to create file".
  if (std::FILE* probe = std::fopen(path.c_str(), "w")) {
    std::fclose(probe);
  } else {
    throw std::runtime_error(
        fmt::format("cannot open record file {}: {}", path, std::strerror(errno)));
  }
  // HDF5 prints its error stack on stderr by default; every failure here is an exception
  // with the file's name instead.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (version == Version::kMat5) {
    m.mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT5);
    if (!m.mat)
      throw std::runtime_error(
          fmt::format("cannot open record file {}: not writable as a MAT 5 file", path));
  } else {
    m.mat = Mat_CreateVer(path.c_str(), nullptr, MAT_FT_MAT73);
  }
  if (!m.mat) {
    throw std::runtime_error(
        fmt::format("cannot open record file {}: not writable as a MAT 7.3 (HDF5) file", path));
  }
  // Found when HDF5 holds the file open; a device such as /dev/full takes matio's header but
  // not HDF5.
  if (version == Version::kMat73) m.hdf5_file = Impl::open_hdf5_file(path);
  if (version == Version::kMat73 && m.hdf5_file < 0) {
    Mat_Close(std::exchange(m.mat, nullptr));
    throw std::runtime_error(
        fmt::format("cannot open record file {}: not writable as a MAT 7.3 (HDF5) file", path));
  }
  const auto real = [&](const char* name, int cols) {
    m.reals.emplace_back(name, cols, MAT_C_DOUBLE, MAT_T_DOUBLE);
  };
  // In Impl::Real's order.
  real("t", 1);
  real("x", kNumStates);
  real("y", kNumStates);
  real("zdd", 1);
  real("thetadd", 1);
  real("phidd", 1);
  real("f", kNumCorners);
  real("fd", kNumCorners);
  real("u", kNumCorners);
  real("zr", kNumCorners);
  real("zhat", 1);
  real("zdhat", 1);
  real("residual", kNumResiduals);  // the detector's |r| / threshold, residual_names' order
  real("airborne", 1);              // bit c = wheel c (corners' order) in the air
  for (const char* name : {"mode", "faults", "ftc", "saturated", "fdi"})
    m.codes.emplace_back(name, 1, MAT_C_INT32, MAT_T_INT32);
  // Every buffer at its chunk's size now: no allocation per row.
  m.step.data.resize(m.chunk_rows);
  for (auto& c : m.reals) c.data.resize(m.chunk_rows * static_cast<std::size_t>(c.cols));
  for (auto& c : m.codes) c.data.resize(m.chunk_rows);
  // Every column named with its unit from the start: a file cut short has them too.
  std::vector<std::string> names, units;
  for (const auto& c : record_columns()) {
    names.push_back(c.name);
    units.push_back(c.unit);
  }
  try {
    m.write_var(cellstr_var("columns", names), "columns");
    m.write_var(cellstr_var("units", units), "units");
  } catch (const std::runtime_error& e) {
    Mat_Close(std::exchange(m.mat, nullptr));
    throw std::runtime_error(fmt::format("cannot open record file {}: {}", path, e.what()));
  }
}

MatRecorder::~MatRecorder() {
  try {
    close();
  } catch (const std::exception&) {
    // close() is where a caller hears of it; a destructor may not throw.
  }
}

void MatRecorder::write(const Sample& s) {
  Impl& m = *impl_;
  if (m.closed) throw std::logic_error(fmt::format("record file {} written after close", m.path));
  if (m.failure) throw std::runtime_error(*m.failure);
  const std::size_t i = m.pending, n = m.chunk_rows;
  auto& r = m.reals;
  m.step.data[i] = s.step;
  r[Impl::kT].data[i] = m.instant(s);
  for (int j = 0; j < kNumStates; ++j) {
    r[Impl::kX].data[static_cast<std::size_t>(j) * n + i] = s.x[j];
    r[Impl::kY].data[static_cast<std::size_t>(j) * n + i] = s.y[j];
  }
  r[Impl::kZdd].data[i] = s.accel.heave_m_s2;
  r[Impl::kThetadd].data[i] = s.accel.pitch_rad_s2;
  r[Impl::kPhidd].data[i] = s.accel.roll_rad_s2;
  for (int j = 0; j < kNumCorners; ++j) {
    const std::size_t at = static_cast<std::size_t>(j) * n + i;
    r[Impl::kF].data[at] = s.actuator_force_n[j];
    r[Impl::kFd].data[at] = s.desired_force_n[j];
    r[Impl::kU].data[at] = s.servo_input_m[j];
    r[Impl::kZr].data[at] = s.road_height_m[j];
  }
  r[Impl::kZhat].data[i] = s.estimate.z_m;
  r[Impl::kZdhat].data[i] = s.estimate.zd_m_s;
  for (int j = 0; j < kNumResiduals; ++j)
    r[Impl::kResidual].data[static_cast<std::size_t>(j) * n + i] = s.fdi.residual[j];
  r[Impl::kAirborne].data[i] = static_cast<double>(s.airborne);
  // The mode's legend is every mode (kModeNames' order), so codes mean the same in every file.
  m.codes[Impl::kMode].data[i] = static_cast<std::int32_t>(s.mode) + 1;
  if (s.faults != m.last_faults || s.actuator_faults != m.last_actuator_faults || m.rows == 0) {
    m.last_faults = s.faults;
    m.last_actuator_faults = s.actuator_faults;
    m.faults_code = m.faults.code_of(describe_faults(s.faults, s.actuator_faults));
  }
  if (!(s.ftc == m.last_ftc) || m.rows == 0) {
    m.last_ftc = s.ftc;
    m.ftc_code = m.ftc.code_of(describe(s.ftc));
  }
  if (s.saturated_sensors != m.last_saturated || m.rows == 0) {
    m.last_saturated = s.saturated_sensors;
    m.saturated_code = m.saturated.code_of(describe_saturation(s.saturated_sensors));
  }
  m.codes[Impl::kFaults].data[i] = m.faults_code;
  m.codes[Impl::kFtc].data[i] = m.ftc_code;
  m.codes[Impl::kSaturated].data[i] = m.saturated_code;
  if (!(s.fdi.alarms == m.last_fdi.alarms && s.fdi.isolated == m.last_fdi.isolated) ||
      m.rows == 0) {
    m.last_fdi = s.fdi;
    m.fdi_code = m.fdi.code_of(describe(s.fdi));
  }
  m.codes[Impl::kFdi].data[i] = m.fdi_code;
  ++m.rows;
  if (++m.pending == m.chunk_end()) m.write_pending();
}

void MatRecorder::comment(std::string_view text) {
  Impl& m = *impl_;
  m.comments.emplace_back(text);
  if (text.starts_with("gap:")) m.gaps.emplace_back(text);  // not "gaps: none"
}

void MatRecorder::flush() {
  if (!impl_->closed && !impl_->failure) impl_->write_pending();
}

void MatRecorder::close() {
  Impl& m = *impl_;
  if (m.closed) return;
  m.closed = true;  // once, whatever happens below
  const std::lock_guard hdf5(g_hdf5_mutex);
  // Closed on every path; a failure to close (HDF5 writes its caches then) is an error too.
  struct Closer {
    mat_t*& mat;
    ~Closer() {
      if (mat) Mat_Close(mat);
    }
  } closer{m.mat};
  if (!m.failure) {
    try {
      m.write_pending();
    } catch (const std::runtime_error&) {
      // m.failure says it; a file that stopped whole is completed below.
    }
  }
  // Every row is in the file now (or will not be): HDF5's datasets are done with.
  m.close_datasets();
  if (m.broken) {
    // Nothing more reaches the file (its descriptor is the memory file's). A failed write may
    // leave an object of the file open (matio's failed appends left their dataset open),
    // which kept the file open past Mat_Close for HDF5's exit handler to crash on: every
    // object of the file is closed here, then the file.
    if (m.hdf5_file >= 0) {
      const ssize_t count =
          H5Fget_obj_count(m.hdf5_file, H5F_OBJ_LOCAL | H5F_OBJ_DATASET | H5F_OBJ_GROUP |
                                            H5F_OBJ_DATATYPE | H5F_OBJ_ATTR);
      if (count > 0) {
        std::vector<hid_t> ids(static_cast<std::size_t>(count));
        const ssize_t got = H5Fget_obj_ids(
            m.hdf5_file,
            H5F_OBJ_LOCAL | H5F_OBJ_DATASET | H5F_OBJ_GROUP | H5F_OBJ_DATATYPE | H5F_OBJ_ATTR,
            ids.size(), ids.data());
        for (ssize_t i = 0; i < got; ++i) {
          const hid_t id = ids[static_cast<std::size_t>(i)];
          switch (H5Iget_type(id)) {
            case H5I_DATASET:
              H5Dclose(id);
              break;
            case H5I_GROUP:
              H5Gclose(id);
              break;
            case H5I_DATATYPE:
              H5Tclose(id);
              break;
            case H5I_ATTR:
              H5Aclose(id);
              break;
            default:
              break;
          }
        }
      }
    }
    // A close may fail still (the memory file under a file size limit refuses HDF5 too): the
    // file is left to the process's exit then, which H5dont_atexit keeps HDF5 out of.
    m.hdf5_file = -1;
    Mat_Close(std::exchange(m.mat, nullptr));
    throw std::runtime_error(*m.failure);
  }
  if (m.version == Version::kMat5) {
    // A MAT 5 file that a full disk cuts short loads nowhere: the rows that fit uncompressed
    // (compressed they take less) are written, and the file says it stopped.
    if (m.reserve_bytes > 0) {
      const std::uint64_t room = m.room_left();
      const std::uint64_t need = m.written * m.row_bytes() + m.reserve_bytes;
      if (room < need) {
        const std::uint64_t fit =
            room > m.reserve_bytes ? (room - m.reserve_bytes) / m.row_bytes() : 0;
        m.failure = fmt::format(
            "record file {}: its file system is almost full ({} bytes left, {} rows need {}): "
            "the first {} rows written",
            m.path, room, m.written, need, fit);
        m.rows = m.written = fit;
      }
    }
    m.write_kept(m.step);
    for (const auto& c : m.reals) m.write_kept(c);
    for (const auto& c : m.codes) m.write_kept(c);
  } else if (m.rows == 0) {
    m.write_empty(m.step);
    for (const auto& c : m.reals) m.write_empty(c);
    for (const auto& c : m.codes) m.write_empty(c);
  }
  m.write_var(cellstr_var("corners", {kCornerNames.begin(), kCornerNames.end()}), "corners");
  m.write_var(cellstr_var("mode_legend", {kModeNames.begin(), kModeNames.end()}), "mode_legend");
  m.write_var(cellstr_var("faults_legend", m.faults.legend), "faults_legend");
  m.write_var(cellstr_var("ftc_legend", m.ftc.legend), "ftc_legend");
  m.write_var(cellstr_var("saturated_legend", m.saturated.legend), "saturated_legend");
  m.write_var(cellstr_var("fdi_legend", m.fdi.legend), "fdi_legend");
  m.write_var(cellstr_var("residual_names", {kResidualNames.begin(), kResidualNames.end()}),
              "residual_names");
  m.write_var(m.meta_var(), "meta");
  m.hdf5_file = -1;
  mat_t* const mat = std::exchange(m.mat, nullptr);
  if (Mat_Close(mat) != 0) m.fail("closing the file");
  if (m.failure) throw std::runtime_error(*m.failure);
}

std::uint64_t MatRecorder::rows() const {
  return impl_->rows;
}

const std::string& MatRecorder::path() const {
  return impl_->path;
}

std::optional<std::string> MatRecorder::failure() const {
  return impl_->failure;
}

}  // namespace suspftc
