// Inputs that the libFuzzer targets (scripts/fuzz.sh) found, kept as regression tests; the
// sanitizer pass of scripts/test.sh runs them under UBSan and ASan.
#include <gtest/gtest.h>

#include <cstring>

#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/dds/messages.hpp"

namespace suspftc {
namespace {

TEST(FuzzRegressions, AComplexMappingKeyIsAScenarioErrorNamingTheLine) {
  // fuzz_scenario: a "? key" (a mapping key that is itself a node) escaped as a yaml-cpp
  // bad-conversion exception instead of a ScenarioError.
  const std::string text = "name: t\nroad:\n  kind: sine\n? [a, b]\n: 3\n";
  try {
    parse_scenario(text, "t.yaml");
    FAIL() << "accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("line 4"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("plain key"), std::string::npos) << e.what();
  }
}

TEST(FuzzRegressions, AWireBooleanThatIsNeitherZeroNorOneIsReadAsTrue) {
  // fuzz_messages: loading a bool holding 148 is undefined behaviour; flags are read as bytes.
  suspftc_msg_FaultCommand f{};
  std::memset(&f, 0, sizeof f);
  std::strcpy(f.sensor, "heave");
  std::strcpy(f.kind, "breakdown");
  const unsigned char bad = 148;
  std::memcpy(&f.start_now, &bad, 1);
  std::memcpy(&f.clear, &bad, 1);
  const IncomingCommand p = dds::from_msg(f);
  ASSERT_TRUE(p.body) << p.body.error();
  EXPECT_TRUE(std::holds_alternative<ClearFault>(*p.body));
}

}  // namespace
}  // namespace suspftc
