#include "suspftc/io/recorder_decorators.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <stdexcept>

#include "suspftc/config/scenario.hpp"
#include "suspftc/util/sample_time.hpp"

namespace suspftc {

std::uint64_t parse_byte_size(std::string_view text, std::string_view option) {
  const auto refuse = [&] {
    return std::invalid_argument(fmt::format(
        "{} {}: expected a size in bytes, a number and a unit: 500000, 10M, 2G, 1.5GiB (K M G T "
        "or KiB MiB GiB TiB: powers of 1024; KB MB GB TB: powers of 1000), more than 0",
        option, text));
  };
  std::size_t digits = 0;
  while (digits < text.size() &&
         (std::isdigit(static_cast<unsigned char>(text[digits])) || text[digits] == '.'))
    ++digits;
  if (digits == 0) throw refuse();
  const std::string number(text.substr(0, digits));
  char* end = nullptr;
  const double value = std::strtod(number.c_str(), &end);
  if (end != number.c_str() + number.size()) throw refuse();
  std::string unit(text.substr(digits));
  for (char& c : unit) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  double scale = 0;
  if (unit.empty() || unit == "B") scale = 1;
  static constexpr std::string_view kPrefixes = "KMGT";
  for (std::size_t i = 0; i < kPrefixes.size(); ++i) {
    const std::string p(1, kPrefixes[i]);
    if (unit == p || unit == p + "IB") scale = std::pow(1024.0, static_cast<double>(i + 1));
    if (unit == p + "B") scale = std::pow(1000.0, static_cast<double>(i + 1));
  }
  const double bytes = std::floor(value * scale);
  if (scale == 0 || !(bytes >= 1) || bytes > 9e18) throw refuse();
  return static_cast<std::uint64_t>(bytes);
}

std::uint64_t decimation_steps(double rate_hz, double sample_period_s,
                               std::uint64_t source_every_steps, std::string_view option) {
  const double source_hz = 1.0 / (sample_period_s * static_cast<double>(source_every_steps));
  if (!(std::isfinite(rate_hz) && rate_hz > 0)) {
    throw std::invalid_argument(
        fmt::format("{} {}: expected a rate in Hz above 0, at most the stream's {} Hz", option,
                    rate_hz, source_hz));
  }
  // k: the stream's samples per recorded one.
  const double k_exact = source_hz / rate_hz;
  const double k = std::max(1.0, std::round(k_exact));
  const double reached_hz = source_hz / k;
  if (rate_hz > source_hz * (1 + kRateTolerance) ||
      std::abs(reached_hz - rate_hz) > kRateTolerance * rate_hz) {
    const double lo = std::max(1.0, std::floor(k_exact)), hi = std::max(1.0, std::ceil(k_exact));
    std::string nearest = fmt::format("{:.6g} Hz (one sample in {:.0f})", source_hz / lo, lo);
    if (hi != lo) nearest += fmt::format(" or {:.6g} Hz (one in {:.0f})", source_hz / hi, hi);
    throw std::invalid_argument(fmt::format(
        "{} {}: not reachable from the stream of {:.6g} Hz, whose rates are {:.6g} Hz divided "
        "by a whole number (within {}%); the nearest: {}",
        option, rate_hz, source_hz, source_hz, 100 * kRateTolerance, nearest));
  }
  return static_cast<std::uint64_t>(k) * source_every_steps;
}

RecordingInfo scenario_recording_info(const Scenario& scenario, std::string source,
                                      std::string scenario_file,
                                      std::vector<std::string> overrides) {
  RecordingInfo info;
  info.source = std::move(source);
  info.sample_period_s = scenario.sample_period_s;
  info.scenario = scenario.name;
  info.scenario_file = std::move(scenario_file);
  info.seed = scenario.seed;
  info.overrides = std::move(overrides);
  return info;
}

std::uint64_t scenario_record_stride(const Scenario& scenario, std::optional<double> rate_hz,
                                     std::string_view option) {
  // A rate replaces record_every: it decimates the simulation's own samples, one per step.
  return rate_hz ? decimation_steps(*rate_hz, scenario.sample_period_s, 1, option)
                 : static_cast<std::uint64_t>(scenario.record_every);
}

DecimatingRecorder::DecimatingRecorder(std::unique_ptr<Recorder> inner, std::uint64_t every_steps)
    : inner_(std::move(inner)), every_(std::max<std::uint64_t>(1, every_steps)) {}

void DecimatingRecorder::write(const Sample& s) {
  if (s.step % every_ == 0) inner_->write(s);
}

std::string SplittingRecorder::part_path(const std::string& path, std::size_t index) {
  const std::filesystem::path p(path);
  return (p.parent_path() /
          fmt::format("{}_{:04d}{}", p.stem().string(), index, p.extension().string()))
      .string();
}

std::string SplittingRecorder::index_path(const std::string& path) {
  const std::filesystem::path p(path);
  return (p.parent_path() / (p.stem().string() + "_index.csv")).string();
}

SplittingRecorder::SplittingRecorder(std::string path, RecordFormat format, RecordingInfo info,
                                     SplitOptions o)
    : path_(std::move(path)), format_(format), info_(std::move(info)), o_(o) {
  open_part();
}

SplittingRecorder::~SplittingRecorder() {
  try {
    close();
  } catch (...) {
    // The destructor swallows it, as every recorder's does (close() throws it).
  }
}

void SplittingRecorder::open_part() {
  const std::string p = o_.splits() ? part_path(path_, parts_.size()) : path_;
  part_ = suspftc::make_recorder(p, format_, info_);
  parts_.push_back({p});
  since_check_ = 0;
  check_every_ = 1;
  checked_rows_ = 0;
  checked_size_ = 0;
}

void SplittingRecorder::close_part() {
  if (!part_) return;
  const std::string next =
      roll_ ? std::filesystem::path(part_path(path_, parts_.size())).filename().string() : "";
  if (!next.empty()) part_->comment("continued in " + next);
  part_->close();
  closed_bytes_ += part_->bytes();
  part_.reset();
  if (o_.splits()) write_index();
}

void SplittingRecorder::write_index() const {
  const std::string ip = index_path(path_);
  const std::string tmp = ip + ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "w");
  if (!f) throw std::runtime_error(fmt::format("{}: cannot write the index of the parts", ip));
  bool ok = std::fputs("part,file,rows,first_step,last_step,first_t_s,last_t_s\n", f) >= 0;
  for (std::size_t i = 0; i < parts_.size(); ++i) {
    const RecordingPart& p = parts_[i];
    if (i + 1 == parts_.size() && part_ && !closed_) {
      // The open part: listed once it is closed (its last row may still change).
      break;
    }
    // The times as the sample instants they are ("0.2498", not 0.24980000000000002).
    const auto t = [&](std::uint64_t step, double t_s) {
      return info_.sample_period_s > 0 ? sample_instant(step, info_.sample_period_s)
                                       : fmt::format("{}", t_s);
    };
    ok = ok && std::fputs(fmt::format("{},{},{},{},{},{},{}\n", i,
                                      std::filesystem::path(p.path).filename().string(), p.rows,
                                      p.first_step, p.last_step, t(p.first_step, p.first_t_s),
                                      t(p.last_step, p.last_t_s))
                              .c_str(),
                          f) >= 0;
  }
  ok = std::fclose(f) == 0 && ok;
  // Renamed over the old one: a reader (or a crash) sees the previous index or this one whole.
  if (!ok || std::rename(tmp.c_str(), ip.c_str()) != 0) {
    throw std::runtime_error(fmt::format("{}: cannot write the index of the parts", ip));
  }
}

void SplittingRecorder::write(const Sample& s) {
  if (full_ || closed_) return;
  if (o_.part_duration_s && parts_.back().rows > 0 &&
      s.t_s - parts_.back().first_t_s >= *o_.part_duration_s - 1e-9 * info_.sample_period_s)
    roll_ = true;
  if (roll_) {
    close_part();
    roll_ = false;
    open_part();
  }
  part_->write(s);
  RecordingPart& p = parts_.back();
  if (p.rows == 0) {
    p.first_step = s.step;
    p.first_t_s = s.t_s;
  }
  p.last_step = s.step;
  p.last_t_s = s.t_s;
  ++p.rows;
  ++rows_;
  if (o_.part_bytes || o_.max_bytes) check_size(s);
}

void SplittingRecorder::check_size(const Sample& s) {
  if (++since_check_ < check_every_) return;
  since_check_ = 0;
  part_->flush();
  const std::uint64_t size = part_->bytes();
  if (size == 0) return;  // nothing to measure (not created yet): measured at the next row
  const std::uint64_t total = closed_bytes_ + size;
  if (o_.max_bytes && total >= *o_.max_bytes) {
    full_ = true;
    part_->comment(fmt::format(
        "max-size reached: {} bytes (--max-size {}) after step {} (t = {} s); the recording "
        "stops here",
        total, *o_.max_bytes, s.step,
        info_.sample_period_s > 0 ? sample_instant(s.step, info_.sample_period_s)
                                  : fmt::format("{}", s.t_s)));
    return;
  }
  if (o_.part_bytes && size >= *o_.part_bytes) {
    roll_ = true;
    return;
  }
  // The next look when half of what is left may be filled, at the bytes per row since the
  // last look (the first rows and the header say little: a run's first row is mostly
  // zeros), and after at most as many rows again as the part has: the limit is passed by
  // less than a row while the rows' length does not double, with a few dozen looks (flushes)
  // per part.
  std::uint64_t left = std::numeric_limits<std::uint64_t>::max();
  if (o_.part_bytes) left = *o_.part_bytes - size;
  if (o_.max_bytes) left = std::min(left, *o_.max_bytes - total);
  const std::uint64_t part_rows = parts_.back().rows;
  const std::uint64_t per_row =
      std::max<std::uint64_t>(1, part_rows > checked_rows_ && size > checked_size_
                                     ? (size - checked_size_) / (part_rows - checked_rows_)
                                     : size / part_rows);
  checked_rows_ = part_rows;
  checked_size_ = size;
  check_every_ = std::clamp<std::uint64_t>(left / per_row / 2, 1, part_rows);
}

void SplittingRecorder::comment(std::string_view text) {
  if (part_) part_->comment(text);
}

void SplittingRecorder::flush() {
  if (part_) part_->flush();
}

void SplittingRecorder::close() {
  if (closed_) return;
  roll_ = false;
  closed_ = true;
  close_part();
}

std::unique_ptr<Recorder> make_recorder(const std::string& path, RecordFormat format,
                                        const RecordingInfo& info, std::uint64_t every_steps,
                                        const SplitOptions& split) {
  std::unique_ptr<Recorder> r;
  if (split.splits() || split.max_bytes) {
    r = std::make_unique<SplittingRecorder>(path, format, info, split);
  } else {
    r = make_recorder(path, format, info);
  }
  if (every_steps > 1) r = std::make_unique<DecimatingRecorder>(std::move(r), every_steps);
  return r;
}

}  // namespace suspftc
