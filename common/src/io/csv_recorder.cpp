#include "suspftc/io/csv_recorder.hpp"

#include <fcntl.h>
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <utility>

#include "suspftc/io/instant_digits.hpp"
#include "suspftc/io/sample_columns.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc {
namespace {

// The numbers of one row take at most 24 characters each (shortest round trip of a double,
// a 20-digit step) and its commas; the texts are added to this.
constexpr std::size_t kNumericRowBytes = 32 * 160;

// The decimals of the sample instants the project prints (sample_instant: "0.0001" for 1e-4
// s), -1 when the period is unknown.
int instant_decimals(double sample_period_s) {
  if (!std::isfinite(sample_period_s) || sample_period_s <= 0.0) return -1;
  const std::string one = sample_instant(1, sample_period_s);
  const auto dot = one.find('.');
  return dot == std::string::npos ? 0 : static_cast<int>(one.size() - dot - 1);
}

// digits / 10^decimals as to_chars(fixed, decimals) prints it: "0.0007" for (7, 4).
char* put_fixed(char* p, std::uint64_t digits, int decimals) {
  char text[24];
  const auto n = static_cast<int>(std::to_chars(text, text + sizeof text, digits).ptr - text);
  const int whole = n - decimals;  // the digits before the point
  if (whole <= 0) {
    *p++ = '0';
    if (decimals > 0) *p++ = '.';
    for (int i = whole; i < 0; ++i) *p++ = '0';
    std::memcpy(p, text, static_cast<std::size_t>(n));
    return p + n;
  }
  std::memcpy(p, text, static_cast<std::size_t>(whole));
  p += whole;
  if (decimals == 0) return p;
  *p++ = '.';
  std::memcpy(p, text + whole, static_cast<std::size_t>(decimals));
  return p + decimals;
}

}  // namespace

std::vector<std::string> csv_columns() {
  std::vector<std::string> c;
  for (const auto& column : record_columns()) c.push_back(column.name);
  return c;
}

CsvRecorder::CsvRecorder(const std::string& path, const RecordingInfo& info,
                         std::size_t chunk_bytes, std::uint64_t max_bytes)
    : path_(path),
      max_bytes_(max_bytes),
      chunk_bytes_(std::max<std::size_t>(chunk_bytes, 1)),
      formatter_(info.sample_period_s) {
  fd_ = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
  if (fd_ < 0) {
    throw std::runtime_error(
        fmt::format("cannot open record file {}: {}", path, std::strerror(errno)));
  }
  buffer_.resize(chunk_bytes_ + 2 * kNumericRowBytes);
  std::string head;
  std::string units = "# units: ";
  for (const auto& c : record_columns()) {
    head += (head.empty() ? "" : ",") + c.name;
    units += (units.size() == 9 ? "" : ",") + c.unit;
  }
  head += '\n' + units + '\n';
  // With the first chunk: a file that takes no byte (/dev/full) fails at run time, as a
  // later chunk would.
  std::memcpy(buffer_.data(), head.data(), head.size());
  used_ = head.size();
}

CsvRecorder::~CsvRecorder() {
  try {
    close();
  } catch (const std::exception&) {
    // close() is where a caller hears of it; a destructor may not throw.
  }
}

void CsvRecorder::fail(const std::string& reason) {
  failure_ = fmt::format("write to record file {} failed: {}", path_, reason);
  throw std::runtime_error(*failure_);
}

void CsvRecorder::write_out() {
  std::size_t done = 0;
  int error = 0;
  while (done < used_) {
    std::size_t n = used_ - done;
    if (max_bytes_ > 0) {
      const std::uint64_t room = max_bytes_ > written_ ? max_bytes_ - written_ : 0;
      if (room == 0) {
        error = ENOSPC;
        break;
      }
      n = std::min<std::size_t>(n, room);
    }
    const ssize_t got = ::write(fd_, buffer_.data() + done, n);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) {
      error = got < 0 ? errno : ENOSPC;
      break;
    }
    done += static_cast<std::size_t>(got);
    written_ += static_cast<std::uint64_t>(got);
  }
  if (done == used_) {
    used_ = 0;
    return;
  }
  // A short write: what reached the file ends in a part of a row. The file is cut back to its
  // last whole line, and the reason goes where the part was (its blocks are the file's
  // already, so a full disk takes the line as long as it is no longer than the part).
  const char* const begin = buffer_.data();
  const char* const last_newline =
      std::find(std::make_reverse_iterator(begin + done), std::make_reverse_iterator(begin), '\n')
          .base();
  const std::size_t whole = static_cast<std::size_t>(last_newline - begin);
  const std::uint64_t keep = written_ - (done - whole);
  // The rows counted are those in the file (the lost lines that are no comment).
  for (const char* line = begin + whole; line < begin + used_;
       line = std::find(line, begin + used_, '\n') + 1) {
    if (*line != '#') --rows_;
  }
  used_ = 0;
  std::string reason = std::strerror(error);
  if (::ftruncate(fd_, static_cast<off_t>(keep)) == 0 &&
      ::lseek(fd_, static_cast<off_t>(keep), SEEK_SET) >= 0) {
    written_ = keep;
    const std::string line = fmt::format("# truncated: {} after {} rows\n", reason, rows_);
    if (max_bytes_ == 0 || keep + line.size() <= max_bytes_) {
      if (::write(fd_, line.data(), line.size()) == static_cast<ssize_t>(line.size())) {
        written_ += line.size();
      } else if (::ftruncate(fd_, static_cast<off_t>(keep)) == 0) {
        written_ = keep;  // no part of that line either
      }
    }
  } else {
    reason += fmt::format("; cutting the file back to its last whole row failed too: {}",
                          std::strerror(errno));
  }
  fail(reason);
}

CsvRowFormatter::CsvRowFormatter(double sample_period_s)
    : sample_period_s_(sample_period_s), t_decimals_(instant_decimals(sample_period_s)) {}

std::size_t CsvRowFormatter::append(std::vector<char>& buffer, std::size_t used, const Sample& s) {
  // Fault and supervisor columns change rarely: their text is rebuilt only on change.
  if (s.faults != last_faults_ || s.actuator_faults != last_actuator_faults_ || first_) {
    last_faults_ = s.faults;
    last_actuator_faults_ = s.actuator_faults;
    faults_text_ = describe_faults(s.faults, s.actuator_faults);
  }
  if (!(s.ftc == last_ftc_) || first_) {
    last_ftc_ = s.ftc;
    ftc_text_ = describe(s.ftc);
  }
  if (s.saturated_sensors != last_saturated_ || first_) {
    last_saturated_ = s.saturated_sensors;
    saturated_text_ = describe_saturation(s.saturated_sensors);
  }
  if (!(s.fdi.alarms == last_fdi_.alarms && s.fdi.isolated == last_fdi_.isolated) || first_) {
    last_fdi_ = s.fdi;
    fdi_text_ = describe(s.fdi);
  }
  first_ = false;
  const std::string_view mode = to_string(s.mode);
  const std::size_t need = kNumericRowBytes + mode.size() + faults_text_.size() + ftc_text_.size() +
                           saturated_text_.size() + fdi_text_.size();
  if (used + need > buffer.size()) buffer.resize(std::max(used + need, 2 * buffer.size()));
  char* p = buffer.data() + used;
  char* const end = buffer.data() + buffer.size();
  // The row's cells in record_columns()' order (io/sample_columns.hpp), each with its comma.
  struct Row {
    char*& p;
    char* const end;
    const CsvRowFormatter& r;
    std::string_view mode;
    void number(double v) {
      p = std::to_chars(p, end, v).ptr;
      *p++ = ',';
    }
    void step(std::uint64_t k) {
      p = std::to_chars(p, end, k).ptr;
      *p++ = ',';
    }
    void time(const Sample& x) {
      if (r.t_decimals_ < 0) return number(x.t_s);
      // The sample instant, as printed everywhere else ("10.0964", not 10.096400000000001):
      // its digits with the decimal point put in (io/instant_digits.hpp), or printed.
      if (const auto digits = instant_digits(x.step, r.sample_period_s_, r.t_decimals_)) {
        p = put_fixed(p, *digits, r.t_decimals_);
      } else {
        p = std::to_chars(p, end, static_cast<double>(x.step) * r.sample_period_s_,
                          std::chars_format::fixed, r.t_decimals_)
                .ptr;
      }
      *p++ = ',';
    }
    void text(TextColumn c) {
      const std::string_view t = c == TextColumn::kMode        ? mode
                                 : c == TextColumn::kFaults    ? std::string_view(r.faults_text_)
                                 : c == TextColumn::kFtc       ? std::string_view(r.ftc_text_)
                                 : c == TextColumn::kSaturated ? std::string_view(r.saturated_text_)
                                                               : std::string_view(r.fdi_text_);
      std::memcpy(p, t.data(), t.size());
      p += t.size();
      *p++ = ',';
    }
  } row{p, end, *this, mode};
  for_each_column(s, row);
  p[-1] = '\n';
  return static_cast<std::size_t>(p - buffer.data());
}

void CsvRecorder::write(const Sample& s) {
  if (failure_) throw std::runtime_error(*failure_);
  if (fd_ < 0) throw std::logic_error(fmt::format("record file {} written after close", path_));
  used_ = formatter_.append(buffer_, used_, s);
  ++rows_;
  if (used_ >= chunk_bytes_) write_out();
}

void CsvRecorder::write_rows_text(std::vector<char>& text, std::size_t bytes, std::uint64_t rows) {
  if (failure_) throw std::runtime_error(*failure_);
  if (fd_ < 0) throw std::logic_error(fmt::format("record file {} written after close", path_));
  // The lines before go first; then the text is the buffer (a chunk of text is larger than a
  // chunk: it is written at once), and the caller has the old buffer for its next rows.
  if (used_ > 0) write_out();
  std::swap(buffer_, text);
  used_ = bytes;
  rows_ += rows;
  if (used_ >= chunk_bytes_) write_out();
}

void CsvRecorder::comment(std::string_view text) {
  if (fd_ < 0 || failure_) return;
  const std::size_t need = text.size() + 3;
  if (used_ + need > buffer_.size()) buffer_.resize(used_ + need);
  char* p = buffer_.data() + used_;
  *p++ = '#';
  *p++ = ' ';
  std::memcpy(p, text.data(), text.size());
  p += text.size();
  *p++ = '\n';
  used_ += need;
}

void CsvRecorder::flush() {
  if (fd_ >= 0 && !failure_ && used_ > 0) write_out();
}

void CsvRecorder::close() {
  if (fd_ < 0) return;
  struct Closer {
    int& fd;
    ~Closer() { ::close(std::exchange(fd, -1)); }
  } closer{fd_};
  if (failure_) throw std::runtime_error(*failure_);
  if (used_ > 0) write_out();
  // Where a network file system says it at last.
  if (::close(std::exchange(fd_, -1)) != 0) fail(std::strerror(errno));
}

}  // namespace suspftc
