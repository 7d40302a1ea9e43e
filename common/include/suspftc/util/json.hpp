#pragma once
// The one JSON string escaper of the project (campaign.json, susp --json, susp web's frames).
#include <string>
#include <string_view>

namespace suspftc {

// s with '"', '\\' and the control characters escaped, for the inside of a JSON string.
std::string json_escape(std::string_view s);
// s as a JSON string: json_escape(s) in quotes.
std::string json_string(std::string_view s);

}  // namespace suspftc
