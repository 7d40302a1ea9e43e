#pragma once
// The value checks behind every validate() of the domain library. Each throws
// std::invalid_argument with one message shape,
//   "<field> = <value>: expected <what>"
// so a bad value names its field the same way wherever it came from (a scenario file, --set,
// a command): the loader and the daemon add the file, line or command around it. `field` is
// the full dotted name the user writes (e.g. "controller.smc.k1.heave").
#include <string_view>

namespace suspftc {

// The general form: throws unless ok, with `expected` completing "expected ...".
void require(bool ok, std::string_view field, double value, std::string_view expected);
void require_finite(std::string_view field, double value);        // a finite value
void require_positive(std::string_view field, double value);      // a finite value > 0
void require_non_negative(std::string_view field, double value);  // a finite value >= 0
void require_negative(std::string_view field, double value);      // a finite value < 0
// A finite value in the closed interval [lo, hi].
void require_in_range(std::string_view field, double value, double lo, double hi);
// An integer count >= min.
void require_at_least(std::string_view field, long long value, long long min);

}  // namespace suspftc
