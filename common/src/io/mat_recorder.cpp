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

#include "mat_impl.hpp"

namespace suspftc {

using namespace mat_io;  // the variables' makers, the HDF5 lock

[[noreturn]] void MatRecorder::Impl::fail(std::string_view what) const {
  throw std::runtime_error(fmt::format("write to record file {} failed: {}", path, what));
}

[[noreturn]] void MatRecorder::Impl::stop(std::string what) {
  failure = fmt::format("record file {}: {}", path, what);
  throw std::runtime_error(*failure);
}

double MatRecorder::Impl::instant(const Sample& s) const {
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

std::size_t MatRecorder::Impl::chunk_end() const {
  return version == MatRecorder::Version::kMat73 ? chunk_rows - written % chunk_rows : chunk_rows;
}

std::uint64_t MatRecorder::Impl::room_left() const {
  std::uint64_t room = UINT64_MAX;
  struct statvfs fs {};
  if (::statvfs(path.c_str(), &fs) == 0)
    room = static_cast<std::uint64_t>(fs.f_bavail) * fs.f_frsize;
  rlimit limit{};
  struct stat st {};
  if (::getrlimit(RLIMIT_FSIZE, &limit) == 0 && limit.rlim_cur != RLIM_INFINITY &&
      ::stat(path.c_str(), &st) == 0) {
    const std::uint64_t cap = static_cast<std::uint64_t>(limit.rlim_cur);
    // A 7.3 file is longer than HDF5's allocations by the part kept ahead of them.
    const std::uint64_t end = hdf5_end.load(std::memory_order_relaxed);
    const auto size = end > 0 ? end : static_cast<std::uint64_t>(st.st_size);
    room = std::min<std::uint64_t>(room, cap > size ? cap - size : 0);
  }
  return room;
}

std::uint64_t MatRecorder::Impl::row_bytes() const {
  std::uint64_t b = 8;
  for (const auto& c : reals) b += 8 * static_cast<std::uint64_t>(c.cols);
  return b + 4 * codes.size();
}

void MatRecorder::Impl::write_pending() {
  if (pending == 0 || failure) return;
  const std::size_t n = pending;
  pending = 0;  // a failed chunk is not written twice
  if (version == MatRecorder::Version::kMat5) {
    keep_pending(n);
    return;
  }
  append_pending(n);
}

void MatRecorder::Impl::write_var(VarPtr v, const char* name, matio_compression z) {
  if (version == MatRecorder::Version::kMat73) z = MAT_COMPRESSION_NONE;
  if (!v || Mat_VarWrite(mat, v.get(), z) != 0) {
    if (version == MatRecorder::Version::kMat73) broke(fmt::format("variable {}", name));
    fail(fmt::format("variable {}", name));
  }
}

template <typename T>
void MatRecorder::Impl::write_empty(const Column<T>& c) {
  std::size_t dims[2] = {0, static_cast<std::size_t>(c.cols)};
  write_var(VarPtr(Mat_VarCreate(c.name, c.cls, c.type, 2, dims, nullptr, 0)), c.name);
}

VarPtr MatRecorder::Impl::meta_var() const {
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
  if (m.broken) m.close_broken();
  if (m.version == Version::kMat5) {
    m.write_mat5_rows();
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
  if (m.version == Version::kMat73 && !m.broken)
    Impl::trim_to_allocation(m.path, m.eoa_field_offset);
  if (m.failure) throw std::runtime_error(*m.failure);
}

std::uint64_t MatRecorder::rows() const {
  return impl_->rows;
}

const std::string& MatRecorder::path() const {
  return impl_->path;
}

std::uint64_t MatRecorder::bytes() const {
  // Read on another thread than the writer's (a threaded recorder's owner): hdf5_end is atomic.
  const std::uint64_t end = impl_->hdf5_end.load(std::memory_order_acquire);
  return end > 0 && !impl_->closed ? end : Recorder::bytes();
}

std::optional<std::string> MatRecorder::failure() const {
  return impl_->failure;
}

}  // namespace suspftc
