#pragma once
// The result of reading a message from outside: the value, or why it cannot be read (an
// unknown name or enumeration value, a malformed field). Never a silent default: whoever
// decodes says what was wrong, and the caller answers or counts it.
#include <string>
#include <utility>
#include <variant>

namespace suspftc {

// Why a message cannot be read; converts to any Decoded<T>.
struct Malformed {
  std::string reason;
};

template <typename T>
class Decoded {
 public:
  Decoded(T value) : v_(std::in_place_index<0>, std::move(value)) {}         // NOLINT: implicit
  Decoded(Malformed m) : v_(std::in_place_index<1>, std::move(m.reason)) {}  // NOLINT: implicit

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  const T& value() const { return std::get<0>(v_); }
  T& value() { return std::get<0>(v_); }
  const T& operator*() const { return value(); }
  const T* operator->() const { return &value(); }
  const std::string& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, std::string> v_;
};

}  // namespace suspftc
