#pragma once
// What the unit tests of the scenario loader, the faults and the road share: matching a
// message, reading the line number it reports, and catching the ScenarioError a YAML text
// must raise.
#include <gtest/gtest.h>

#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "suspftc/config/scenario_loader.hpp"

namespace suspftc::testing {

inline ::testing::AssertionResult Contains(const std::string& haystack, const std::string& needle) {
  if (haystack.find(needle) != std::string::npos) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "'" << needle << "' not found in: " << haystack;
}

// The line number a message reports ("... line N: ..."), if any.
inline std::optional<int> reported_line(const std::string& message) {
  static const std::regex kLine(R"(\bline (\d+)\b)");
  std::smatch m;
  if (!std::regex_search(message, m, kLine)) return std::nullopt;
  return std::stoi(m[1].str());
}

// The message of the ScenarioError that parsing `yaml` (named `origin`) throws; a test
// failure if it throws nothing or something else.
inline std::string scenario_error_of(const std::string& yaml, const std::string& origin,
                                     const std::vector<Override>& overrides = {}) {
  try {
    parse_scenario(yaml, origin, overrides);
  } catch (const ScenarioError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected a ScenarioError, got another exception: " << e.what();
    return {};
  }
  ADD_FAILURE() << "expected a ScenarioError, but the scenario loaded:\n" << yaml;
  return {};
}

}  // namespace suspftc::testing
