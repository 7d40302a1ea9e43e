#include "suspftc/io/csv_recorder.hpp"

#include <fmt/format.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <stdexcept>

namespace suspftc {

std::vector<std::string> csv_columns() {
  std::vector<std::string> c = {"step", "t"};
  for (int i = 1; i <= kNumStates; ++i) c.push_back(fmt::format("x{}", i));
  for (int i = 1; i <= kNumStates; ++i) c.push_back(fmt::format("y{}", i));
  c.insert(c.end(), {"zdd", "thetadd", "phidd"});
  for (const char* prefix : {"f_", "fd_", "u_", "zr_"}) {
    for (auto corner : kCornerNames) c.push_back(fmt::format("{}{}", prefix, corner));
  }
  c.insert(c.end(), {"mode", "zhat", "zdhat", "faults", "ftc", "saturated", "fdi"});
  // The detector's residuals, each |r| / threshold (1 at its threshold).
  for (auto name : kResidualNames) c.push_back(fmt::format("r_{}", name));
  return c;
}

CsvRecorder::CsvRecorder(const std::string& path) : path_(path) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) {
    throw std::runtime_error(
        fmt::format("cannot open record file {}: {}", path, std::strerror(errno)));
  }
  std::string header;
  for (const auto& c : csv_columns()) header += (header.empty() ? "" : ",") + c;
  header += '\n';
  std::fputs(header.c_str(), file_);
  line_.resize(64 * 1024);
}

CsvRecorder::~CsvRecorder() {
  if (file_) std::fclose(file_);
}

void CsvRecorder::write(const Sample& s) {
  if (!file_) throw std::logic_error(fmt::format("record file {} written after close", path_));
  char* p = line_.data();
  char* const end = line_.data() + line_.size() - 2;
  auto put = [&](double v) {
    p = std::to_chars(p, end, v).ptr;
    *p++ = ',';
  };
  p = std::to_chars(p, end, s.step).ptr;
  *p++ = ',';
  put(s.t_s);
  for (int i = 0; i < kNumStates; ++i) put(s.x[i]);
  for (int i = 0; i < kNumStates; ++i) put(s.y[i]);
  put(s.accel.heave_m_s2);
  put(s.accel.pitch_rad_s2);
  put(s.accel.roll_rad_s2);
  for (const Vector4* v :
       {&s.actuator_force_n, &s.desired_force_n, &s.servo_input_m, &s.road_height_m}) {
    for (int i = 0; i < kNumCorners; ++i) put((*v)[i]);
  }
  auto put_text = [&](std::string_view text) {
    std::memcpy(p, text.data(), text.size());
    p += text.size();
    *p++ = ',';
  };
  put_text(to_string(s.mode));
  put(s.estimate.z_m);
  put(s.estimate.zd_m_s);
  // Fault and supervisor columns change rarely: their text is rebuilt only on change.
  if (s.faults != last_faults_ || s.actuator_faults != last_actuator_faults_ || rows_ == 0) {
    last_faults_ = s.faults;
    last_actuator_faults_ = s.actuator_faults;
    faults_text_ = describe_faults(s.faults, s.actuator_faults);
  }
  if (!(s.ftc == last_ftc_) || rows_ == 0) {
    last_ftc_ = s.ftc;
    ftc_text_ = describe(s.ftc);
  }
  if (s.saturated_sensors != last_saturated_ || rows_ == 0) {
    last_saturated_ = s.saturated_sensors;
    saturated_text_ = describe_saturation(s.saturated_sensors);
  }
  put_text(faults_text_);
  put_text(ftc_text_);
  put_text(saturated_text_);
  if (!(s.fdi.alarms == last_fdi_.alarms && s.fdi.isolated == last_fdi_.isolated) || rows_ == 0) {
    last_fdi_ = s.fdi;
    fdi_text_ = describe(s.fdi);
  }
  put_text(fdi_text_);
  for (int r = 0; r < kNumResiduals; ++r) put(s.fdi.residual[r]);
  p[-1] = '\n';
  if (std::fwrite(line_.data(), 1, static_cast<std::size_t>(p - line_.data()), file_) !=
      static_cast<std::size_t>(p - line_.data())) {
    throw std::runtime_error(
        fmt::format("write to record file {} failed: {}", path_, std::strerror(errno)));
  }
  ++rows_;
}

void CsvRecorder::comment(std::string_view text) {
  if (!file_) return;
  std::fprintf(file_, "# %.*s\n", static_cast<int>(text.size()), text.data());
}

void CsvRecorder::flush() {
  if (file_) std::fflush(file_);
}

void CsvRecorder::close() {
  if (!file_) return;
  const bool ok = std::fflush(file_) == 0;
  const int error = errno;
  std::fclose(file_);
  file_ = nullptr;
  if (!ok) {
    throw std::runtime_error(
        fmt::format("write to record file {} failed: {}", path_, std::strerror(error)));
  }
}

}  // namespace suspftc
