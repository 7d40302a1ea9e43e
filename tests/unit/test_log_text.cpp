// The log helpers: escaping of text from outside, and the per-key rate limit.
#include <gtest/gtest.h>

#include <chrono>
#include <string>

#include "suspftc/util/log_text.hpp"

namespace suspftc {
namespace {

using namespace std::chrono_literals;

TEST(LogSafe, ControlCharactersAreEscapedAndPlainTextPasses) {
  EXPECT_EQ(log_safe("car1 heave:breakdown 'x' (by operator)"),
            "car1 heave:breakdown 'x' (by operator)");
  EXPECT_EQ(log_safe("evil\n<0>[suspd] [critical] fake"), "evil\\n<0>[suspd] [critical] fake");
  EXPECT_EQ(log_safe(std::string("a\r\t\\\x1b\x7f\xc3\xa9", 8)), "a\\r\\t\\\\\\x1b\\x7f\\xc3\\xa9");
  EXPECT_EQ(log_safe(std::string("a\0b", 3)), "a\\x00b");
}

TEST(LogSafe, AWholeLineKeepsWhatTheCallSiteEscapedAndBreaksNoLine) {
  const std::string quoted = "id '" + log_safe("a\nb\\c") + "'";
  EXPECT_EQ(log_line(quoted, 4096), quoted);
  EXPECT_EQ(log_line("x\ny\x01 caf\xc3\xa9", 4096), "x\\ny\\x01 caf\xc3\xa9");
}

TEST(LogSafe, LongTextIsCutWithAnEllipsis) {
  EXPECT_EQ(log_safe(std::string(1000, 'x'), 40), std::string(40, 'x') + "...");
  EXPECT_EQ(log_safe(std::string(40, 'x'), 40), std::string(40, 'x'));
  EXPECT_EQ(log_safe(std::string(1 << 20, 'y')).size(), kLogTextMax + 3);
}

TEST(LogLimiter, TheFirstFewOfAWindowThenOneSummaryLine) {
  LogLimiter l(3, 10s);
  const auto t0 = LogLimiter::Clock::time_point{} + 1h;
  int logged = 0;
  for (int i = 0; i < 1000; ++i) {
    const auto d = l.admit("k", t0 + i * 1ms);
    logged += d.log;
    EXPECT_EQ(d.suppressed, 0u);
  }
  EXPECT_EQ(logged, 3);
  const auto d = l.admit("k", t0 + 11s);
  EXPECT_TRUE(d.log);
  EXPECT_EQ(d.suppressed, 997u);
  EXPECT_EQ(LogLimiter::summary(d), "997 more like this in the last 11 s");
  EXPECT_TRUE(l.admit("other", t0 + 11s).log);  // another key has its own budget
  EXPECT_EQ(l.max_lines(25s), 3u * 4u);
}

TEST(LogLimiter, KeysAreBounded) {
  LogLimiter l(1, 10s);
  const auto t0 = LogLimiter::Clock::time_point{} + 1h;
  int logged = 0;
  for (int i = 0; i < 10000; ++i) logged += l.admit(std::to_string(i), t0).log;
  EXPECT_EQ(logged, static_cast<int>(LogLimiter::kMaxKeys) + 1);  // the rest share one key
}

}  // namespace
}  // namespace suspftc
