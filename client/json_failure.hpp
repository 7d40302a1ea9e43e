#pragma once
// susp --json's failure object (susp_main.cpp): the stream buffers that tell whether stdout got
// any data and what stderr's last line was.
#include <cstddef>
#include <mutex>
#include <streambuf>
#include <string>

namespace suspftc::cli {

// With --json, stdout carries data for a program. A failure that printed no data there (no
// server, a usage error, a refused option) is then also one JSON object on stdout:
// {"ok": false, "exit_code": N, "error": "the stderr line without its 'susp: ' prefix"}.
// CountingBuf tells whether stdout got anything; LastLineBuf remembers stderr's last line.
// Both are written by several threads at once (`susp record --all` runs a recorder per
// vehicle, each reporting on stderr), so each guards its state with a mutex: unguarded, two
// recorders' lines appended to the one string and freed its buffer twice (AddressSanitizer).
// A stream buffer that passes everything on to `inner` and shows each piece to seen() first,
// under one mutex (the two below differ only in what they keep of it).
class ObservingBuf : public std::streambuf {
 public:
  explicit ObservingBuf(std::streambuf* inner) : inner_(inner) {}

 protected:
  // Called with the mutex held.
  virtual void seen(const char* s, std::size_t n) = 0;
  int_type overflow(int_type c) override {
    if (c == traits_type::eof()) return traits_type::not_eof(c);
    const char ch = traits_type::to_char_type(c);
    const std::lock_guard<std::mutex> lock(m_);
    seen(&ch, 1);
    return inner_->sputc(ch);
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    const std::lock_guard<std::mutex> lock(m_);
    seen(s, static_cast<std::size_t>(n));
    return inner_->sputn(s, n);
  }
  int sync() override {
    const std::lock_guard<std::mutex> lock(m_);
    return inner_->pubsync();
  }
  mutable std::mutex m_;

 private:
  std::streambuf* inner_;
};

class CountingBuf final : public ObservingBuf {
 public:
  using ObservingBuf::ObservingBuf;
  std::size_t count() const {
    const std::lock_guard<std::mutex> lock(m_);
    return count_;
  }

 private:
  void seen(const char*, std::size_t n) override { count_ += n; }
  std::size_t count_ = 0;
};

class LastLineBuf final : public ObservingBuf {
 public:
  using ObservingBuf::ObservingBuf;
  std::string last_line() const {
    const std::lock_guard<std::mutex> lock(m_);
    return last_;
  }

 private:
  void seen(const char* s, std::size_t n) override {
    for (std::size_t i = 0; i < n; ++i) {
      if (s[i] == '\n') {
        if (!line_.empty()) last_ = line_;
        line_.clear();
      } else if (line_.size() < 4096) {
        line_ += s[i];
      }
    }
  }
  std::string line_, last_;
};

}  // namespace suspftc::cli
