#include "suspftc/io/recorder.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "suspftc/io/csv_recorder.hpp"
#include "suspftc/io/mat_recorder.hpp"
#include "suspftc/util/names.hpp"

namespace suspftc {

std::string_view to_string(RecordFormat format) {
  return name_of(format, kRecordFormatNames);
}

std::optional<RecordFormat> record_format_from_string(std::string_view name) {
  if (name == "mat73") return RecordFormat::kMat;  // the version's name, beside mat5
  return from_name<RecordFormat>(name, kRecordFormatNames);
}

RecordFormat record_format_for(const std::string& path,
                               const std::optional<std::string>& requested) {
  const bool mat_name = path.size() > 4 && path.ends_with(".mat");
  if (!requested) return mat_name ? RecordFormat::kMat : RecordFormat::kCsv;
  const auto format = record_format_from_string(*requested);
  if (!format) {
    throw std::invalid_argument(
        "--format: " + not_one_of(*requested, "a record format (or mat73)", kRecordFormatNames));
  }
  if (*format == RecordFormat::kCsv && mat_name) {
    throw std::invalid_argument(fmt::format(
        "--format csv: the file {} is named .mat; expected a CSV name or --format mat", path));
  }
  return *format;
}

const std::vector<RecordColumn>& record_columns() {
  static const std::vector<RecordColumn> columns = [] {
    std::vector<RecordColumn> c = {{"step", "-"}, {"t", "s"}};
    // x1..x22 in the paper's order (model/state.hpp): per corner z_u, dz_u, P, z_v; then the
    // body's z, dz, theta, dtheta, phi, dphi. The measured y has the units of the state it
    // measures.
    std::vector<std::string> state_units;
    for (int corner = 0; corner < kNumCorners; ++corner)
      state_units.insert(state_units.end(), {"m", "m/s", "Pa", "m"});
    state_units.insert(state_units.end(), {"m", "m/s", "rad", "rad/s", "rad", "rad/s"});
    for (const char* v : {"x", "y"}) {
      for (int i = 0; i < kNumStates; ++i)
        c.push_back({fmt::format("{}{}", v, i + 1), state_units[static_cast<std::size_t>(i)]});
    }
    c.insert(c.end(), {{"zdd", "m/s^2"}, {"thetadd", "rad/s^2"}, {"phidd", "rad/s^2"}});
    for (const auto& [prefix, unit] : {std::pair{"f_", "N"}, std::pair{"fd_", "N"},
                                       std::pair{"u_", "m"}, std::pair{"zr_", "m"}}) {
      for (auto corner : kCornerNames) c.push_back({fmt::format("{}{}", prefix, corner), unit});
    }
    c.insert(c.end(), {{"mode", "-"},
                       {"zhat", "m"},
                       {"zdhat", "m/s"},
                       {"faults", "-"},
                       {"ftc", "-"},
                       {"saturated", "-"},
                       {"fdi", "-"}});
    // The detector's residuals, each |r| / threshold (1 at its threshold).
    for (auto name : kResidualNames) c.push_back({fmt::format("r_{}", name), "1"});
    // The wheels in the air (a unilateral tyre's; docs/tyre.md): bit c = corner c.
    c.push_back({"airborne", "bits"});
    return c;
  }();
  return columns;
}

std::uint64_t Recorder::bytes() const {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path(), ec);
  return ec ? 0 : static_cast<std::uint64_t>(size);
}

namespace {

// The formatting and the file on a thread of their own. The loop thread only copies each
// sample into a chunk (a few hundred nanoseconds); whole chunks go to the writer through a
// queue of kQueueChunks. When the writer is that far behind, write() waits for it: a recorder
// never drops a sample to keep up, it slows the run instead. A CSV's loop thread formats the
// chunk itself instead of waiting (the writer then only copies its text): at full rate the
// CSV's formatting costs ~4 times the loop's sample, and the two threads share it.
class ThreadedRecorder final : public Recorder {
 public:
  static constexpr std::size_t kChunkRows = 1024;
  static constexpr std::size_t kQueueChunks = 8;

  ThreadedRecorder(std::unique_ptr<Recorder> sink, double sample_period_s)
      : sink_(std::move(sink)), path_(sink_->path()) {
    current_.reserve(kChunkRows);
    csv_ = dynamic_cast<CsvRecorder*>(sink_.get());
    if (csv_) loop_formatter_.emplace(sample_period_s);
    thread_ = std::thread([this] { run(); });
  }
  ~ThreadedRecorder() override {
    try {
      close();
    } catch (const std::exception&) {
      // close() is where a caller hears of it.
    }
  }

  void write(const Sample& s) override {
    if (closed_) throw std::logic_error(fmt::format("record file {} written after close", path_));
    if (failed_.load(std::memory_order_relaxed)) {
      // The file refused a chunk: the recording has stopped. Said at every write from here,
      // as a direct recorder says it (the caller's loop halts the vehicle on it).
      ++lost_;
      std::lock_guard lock(mutex_);
      throw std::runtime_error(*failure_);
    }
    current_.push_back(s);
    ++rows_;
    if (current_.size() == kChunkRows) hand_over({});
  }
  void comment(std::string_view text) override {
    if (closed_) return;
    hand_over(std::string(text));
  }
  std::uint64_t bytes() const override { return sink_->bytes(); }
  void flush() override {
    if (closed_) return;
    hand_over({}, true);
    std::unique_lock lock(mutex_);
    progress_.wait(lock, [&] { return done_ == pushed_; });
  }
  void close() override {
    if (closed_) return;
    closed_ = true;
    hand_over({});
    {
      std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    work_.notify_one();
    thread_.join();
    // The writer is gone: the sink is this thread's now.
    try {
      sink_->close();
    } catch (const std::exception& e) {
      if (!failure_) failure_ = e.what();
    }
    if (!failure_) return;
    const std::uint64_t lost = rows_ + lost_ - std::min(rows_, sink_->rows());
    if (lost > 0)
      failure_ = fmt::format("{}; the recording stopped after {} rows: {} samples not recorded",
                             *failure_, sink_->rows(), lost);
    throw std::runtime_error(*failure_);
  }
  std::uint64_t rows() const override { return closed_ ? sink_->rows() : rows_; }
  const std::string& path() const override { return path_; }
  std::optional<std::string> failure() const override {
    if (!failed_.load()) return std::nullopt;
    std::lock_guard lock(mutex_);
    return failure_;
  }

 private:
  struct Item {
    std::vector<Sample> rows;
    std::optional<std::string> comment;
    bool flush = false;
    std::vector<char> text;  // CSV: rows formatted by the loop thread, before `rows`
    std::size_t text_bytes = 0;
    std::uint64_t text_rows = 0;
  };

  void hand_over(std::optional<std::string> comment, bool flush = false) {
    if (current_.empty() && !comment && !flush) return;
    std::unique_lock lock(mutex_);
    Item item;
    if (loop_formatter_ && !current_.empty() && queue_.size() >= kQueueChunks && !failed_.load()) {
      // The writer is a whole queue behind: this thread would wait for it, it formats its
      // chunk instead (same bytes: a formatter of the same sample period).
      if (!spare_text_.empty()) {
        item.text = std::move(spare_text_.back());
        spare_text_.pop_back();
      }
      lock.unlock();
      for (const Sample& s : current_)
        item.text_bytes = loop_formatter_->append(item.text, item.text_bytes, s);
      item.text_rows = current_.size();
      current_.clear();  // this chunk's buffer stays this thread's
      lock.lock();
    }
    progress_.wait(lock, [&] { return queue_.size() < kQueueChunks || failed_.load(); });
    const bool formatted = item.text_rows > 0;
    if (!formatted) item.rows = std::move(current_);
    item.comment = std::move(comment);
    item.flush = flush;
    queue_.push_back(std::move(item));
    ++pushed_;
    if (formatted) {
      // current_ was emptied above and keeps its room.
    } else if (spare_.empty()) {
      current_ = {};
      current_.reserve(kChunkRows);
    } else {
      current_ = std::move(spare_.back());
      spare_.pop_back();
    }
    lock.unlock();
    work_.notify_one();
  }

  void run() {
    std::unique_lock lock(mutex_);
    for (;;) {
      work_.wait(lock, [&] { return !queue_.empty() || stopping_; });
      if (queue_.empty()) return;  // stopping, and everything written
      Item item = std::move(queue_.front());
      queue_.pop_front();
      const bool failed = failed_.load();
      lock.unlock();
      std::optional<std::string> error;
      if (!failed) {
        try {
          if (item.text_rows > 0) csv_->write_rows_text(item.text, item.text_bytes, item.text_rows);
          for (const Sample& s : item.rows) sink_->write(s);
          if (item.comment) sink_->comment(*item.comment);
          if (item.flush) sink_->flush();
        } catch (const std::exception& e) {
          error = e.what();
        }
      }
      lock.lock();
      if (error) {
        failure_ = std::move(error);
        failed_.store(true);
      }
      if (item.text_rows > 0) {
        spare_text_.push_back(std::move(item.text));
      } else {
        item.rows.clear();
        spare_.push_back(std::move(item.rows));
      }
      ++done_;
      progress_.notify_all();
    }
  }

  std::unique_ptr<Recorder> sink_;
  std::string path_;
  std::vector<Sample> current_;  // the chunk being filled (loop thread)
  std::uint64_t rows_ = 0;       // handed to the writer
  std::uint64_t lost_ = 0;       // refused after the failure (loop thread)
  bool closed_ = false;
  std::thread thread_;

  mutable std::mutex mutex_;
  std::condition_variable work_, progress_;
  std::deque<Item> queue_;
  std::vector<std::vector<Sample>> spare_;  // the chunks written, for reuse
  std::vector<std::vector<char>> spare_text_;
  CsvRecorder* csv_ = nullptr;                     // the sink, when it is a CSV
  std::optional<CsvRowFormatter> loop_formatter_;  // CSV: the loop thread's own
  std::uint64_t pushed_ = 0, done_ = 0;
  bool stopping_ = false;
  std::optional<std::string> failure_;
  std::atomic<bool> failed_{false};
};

}  // namespace

std::unique_ptr<Recorder> make_direct_recorder(const std::string& path, RecordFormat format,
                                               const RecordingInfo& info) {
  switch (format) {
    case RecordFormat::kMat:
      return std::make_unique<MatRecorder>(path, info, MatRecorder::kDefaultChunkRows,
                                           MatRecorder::Version::kMat73);
    case RecordFormat::kMat5:
      return std::make_unique<MatRecorder>(path, info, MatRecorder::kDefaultChunkRows,
                                           MatRecorder::Version::kMat5);
    case RecordFormat::kCsv:
      break;
  }
  return std::make_unique<CsvRecorder>(path, info);
}

std::unique_ptr<Recorder> make_recorder(const std::string& path, RecordFormat format,
                                        const RecordingInfo& info) {
  return std::make_unique<ThreadedRecorder>(make_direct_recorder(path, format, info),
                                            info.sample_period_s);
}

}  // namespace suspftc
