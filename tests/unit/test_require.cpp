// The shared value checks (suspftc/util/require.hpp): what each accepts, what it refuses, and
// the one message shape every validate() reports with, "<field> = <value>: expected <what>".
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "suspftc/util/require.hpp"

namespace suspftc {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// The message of what f throws; fails the test if it throws nothing or something else.
template <typename F>
std::string refusal(F f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected std::invalid_argument";
  return {};
}

TEST(Require, FiniteRefusesNanAndBothInfinities) {
  EXPECT_NO_THROW(require_finite("a.b", -1e300));
  EXPECT_NO_THROW(require_finite("a.b", 0.0));
  EXPECT_EQ(refusal([] { require_finite("road.start_s", kNan); }),
            "road.start_s = nan: expected a finite value");
  EXPECT_EQ(refusal([] { require_finite("road.start_s", kInf); }),
            "road.start_s = inf: expected a finite value");
  EXPECT_EQ(refusal([] { require_finite("road.start_s", -kInf); }),
            "road.start_s = -inf: expected a finite value");
}

TEST(Require, PositiveRefusesZeroNegativeAndNonFinite) {
  EXPECT_NO_THROW(require_positive("x", 5e-324));  // the smallest denormal is > 0
  EXPECT_EQ(refusal([] { require_positive("solver.rk4_step_s", 0.0); }),
            "solver.rk4_step_s = 0: expected a finite value > 0");
  EXPECT_EQ(refusal([] { require_positive("solver.rk4_step_s", -0.0); }),
            "solver.rk4_step_s = -0: expected a finite value > 0");
  EXPECT_EQ(refusal([] { require_positive("solver.rk4_step_s", -2.5); }),
            "solver.rk4_step_s = -2.5: expected a finite value > 0");
  EXPECT_EQ(refusal([] { require_positive("solver.rk4_step_s", kInf); }),
            "solver.rk4_step_s = inf: expected a finite value > 0");
  EXPECT_EQ(refusal([] { require_positive("solver.rk4_step_s", kNan); }),
            "solver.rk4_step_s = nan: expected a finite value > 0");
}

TEST(Require, NonNegativeTakesZeroAndRefusesNegativeAndNonFinite) {
  EXPECT_NO_THROW(require_non_negative("x", 0.0));
  EXPECT_NO_THROW(require_non_negative("x", -0.0));  // -0 == 0
  EXPECT_EQ(refusal([] { require_non_negative("controller.smc.k1.heave", -1.0); }),
            "controller.smc.k1.heave = -1: expected a finite value >= 0");
  EXPECT_EQ(refusal([] { require_non_negative("controller.smc.k1.heave", kNan); }),
            "controller.smc.k1.heave = nan: expected a finite value >= 0");
}

TEST(Require, NegativeRefusesZeroAndPositive) {
  EXPECT_NO_THROW(require_negative("x", -1e-9));
  EXPECT_EQ(refusal([] { require_negative("p", 0.0); }), "p = 0: expected a finite value < 0");
  EXPECT_EQ(refusal([] { require_negative("p", -kInf); }), "p = -inf: expected a finite value < 0");
}

TEST(Require, InRangeIsClosedAtBothEnds) {
  EXPECT_NO_THROW(require_in_range("f", 0.0, 0.0, 1.0));
  EXPECT_NO_THROW(require_in_range("f", 1.0, 0.0, 1.0));
  EXPECT_EQ(refusal([] { require_in_range("solver.initial_step_fraction", 1.5, 0.0, 1.0); }),
            "solver.initial_step_fraction = 1.5: expected a finite value in [0, 1]");
  EXPECT_EQ(refusal([] { require_in_range("solver.initial_step_fraction", kNan, 0.0, 1.0); }),
            "solver.initial_step_fraction = nan: expected a finite value in [0, 1]");
}

TEST(Require, AtLeastCountsIntegers) {
  EXPECT_NO_THROW(require_at_least("record_every", 1, 1));
  EXPECT_EQ(refusal([] { require_at_least("record_every", 0, 1); }),
            "record_every = 0: expected an integer >= 1");
  EXPECT_EQ(refusal([] { require_at_least("record_every", -7, 1); }),
            "record_every = -7: expected an integer >= 1");
}

TEST(Require, GeneralFormCompletesTheSentence) {
  EXPECT_NO_THROW(require(true, "x", kNan, "anything"));
  EXPECT_EQ(refusal([] { require(false, "fault.sigma", -1.0, "a finite standard deviation > 0"); }),
            "fault.sigma = -1: expected a finite standard deviation > 0");
}

}  // namespace
}  // namespace suspftc
