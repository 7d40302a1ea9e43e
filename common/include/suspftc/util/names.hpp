#pragma once
// The one wording of a name that is not one of an allowed set, wherever the name came from
// (a scenario file, a DDS command, a susp option): the caller puts where it was in front.
//   "'heavy' is not a sensor; expected one of: heave, pitch, ..."
#include <initializer_list>
#include <span>
#include <string>
#include <string_view>

namespace suspftc {

std::string not_one_of(std::string_view name, std::string_view what,
                       std::span<const std::string_view> allowed);
std::string not_one_of(std::string_view name, std::string_view what,
                       std::initializer_list<std::string_view> allowed);

}  // namespace suspftc
