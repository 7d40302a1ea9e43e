#pragma once
// The one wording of a name that is not one of an allowed set, wherever the name came from
// (a scenario file, a DDS command, a susp option): the caller puts where it was in front.
//   "'heavy' is not a sensor; expected one of: heave, pitch, ..."
#include <array>
#include <cstddef>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace suspftc {

std::string not_one_of(std::string_view name, std::string_view what,
                       std::span<const std::string_view> allowed);
std::string not_one_of(std::string_view name, std::string_view what,
                       std::initializer_list<std::string_view> allowed);

// An enumeration's names, in a table in the enumerators' order: the name of a value ("unknown"
// outside the table), and the value a name stands for.
template <typename Enum, std::size_t N>
constexpr std::string_view name_of(Enum value, const std::array<std::string_view, N>& names) {
  const auto i = static_cast<std::size_t>(value);
  return i < N ? names[i] : std::string_view("unknown");
}
template <typename Enum, std::size_t N>
std::optional<Enum> from_name(std::string_view name, const std::array<std::string_view, N>& names) {
  for (std::size_t i = 0; i < N; ++i)
    if (names[i] == name) return static_cast<Enum>(i);
  return std::nullopt;
}

}  // namespace suspftc
