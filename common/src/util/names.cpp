#include "suspftc/util/names.hpp"

#include <fmt/format.h>

namespace suspftc {

std::string not_one_of(std::string_view name, std::string_view what,
                       std::span<const std::string_view> allowed) {
  std::string list;
  for (std::string_view a : allowed) {
    if (!list.empty()) list += ", ";
    list += a;
  }
  return fmt::format("'{}' is not {}; expected one of: {}", name, what, list);
}

std::string not_one_of(std::string_view name, std::string_view what,
                       std::initializer_list<std::string_view> allowed) {
  return not_one_of(name, what, std::span<const std::string_view>(allowed.begin(), allowed.size()));
}

}  // namespace suspftc
