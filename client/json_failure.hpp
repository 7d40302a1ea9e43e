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
class CountingBuf : public std::streambuf {
 public:
  explicit CountingBuf(std::streambuf* inner) : inner_(inner) {}
  std::size_t count() const {
    const std::lock_guard<std::mutex> lock(m_);
    return count_;
  }

 protected:
  int_type overflow(int_type c) override {
    if (c == traits_type::eof()) return traits_type::not_eof(c);
    const std::lock_guard<std::mutex> lock(m_);
    ++count_;
    return inner_->sputc(traits_type::to_char_type(c));
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    const std::lock_guard<std::mutex> lock(m_);
    count_ += static_cast<std::size_t>(n);
    return inner_->sputn(s, n);
  }
  int sync() override {
    const std::lock_guard<std::mutex> lock(m_);
    return inner_->pubsync();
  }

 private:
  mutable std::mutex m_;
  std::streambuf* inner_;
  std::size_t count_ = 0;
};

class LastLineBuf : public std::streambuf {
 public:
  explicit LastLineBuf(std::streambuf* inner) : inner_(inner) {}
  std::string last_line() const {
    const std::lock_guard<std::mutex> lock(m_);
    return last_;
  }

 protected:
  int_type overflow(int_type c) override {
    if (c == traits_type::eof()) return traits_type::not_eof(c);
    const std::lock_guard<std::mutex> lock(m_);
    put(traits_type::to_char_type(c));
    return inner_->sputc(traits_type::to_char_type(c));
  }
  std::streamsize xsputn(const char* s, std::streamsize n) override {
    const std::lock_guard<std::mutex> lock(m_);
    for (std::streamsize i = 0; i < n; ++i) put(s[i]);
    return inner_->sputn(s, n);
  }
  int sync() override {
    const std::lock_guard<std::mutex> lock(m_);
    return inner_->pubsync();
  }

 private:
  void put(char c) {
    if (c == '\n') {
      if (!line_.empty()) last_ = line_;
      line_.clear();
    } else if (line_.size() < 4096) {
      line_ += c;
    }
  }
  mutable std::mutex m_;
  std::streambuf* inner_;
  std::string line_, last_;
};

}  // namespace suspftc::cli
