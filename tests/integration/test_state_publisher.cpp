// The daemon's state writer thread (server/state_publisher): order kept, nothing dropped with
// a ring far smaller than the burst, write_now ordered after what is queued, the destructor
// writing what is left. Real Cyclone DDS, a reliable reader in the same process.
#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <thread>
#include <vector>

#include "state_publisher.hpp"
#include "suspftc/dds/client.hpp"
#include "suspftc/dds/server.hpp"

namespace suspftc {
namespace {

using namespace std::chrono_literals;

// The server's port as the publisher's sink, and a client's reliable reader, in one process.
struct Endpoints {
  explicit Endpoints(int domain)
      : port(dds::ServerOptions{domain, "car1", 1e-4, 30000, 16, {}}),
        client(client_options(domain)) {}
  static dds::ClientOptions client_options(int domain) {
    dds::ClientOptions o;
    o.domain = domain;
    o.state_depth = 30000;
    return o;
  }
  StatePublisher::Sink sink() {
    return [this](const Sample& s) { return port.write_state(s); };
  }
  bool matched() {
    for (int i = 0; i < 500 && port.state_readers() == 0; ++i) std::this_thread::sleep_for(10ms);
    return port.state_readers() > 0;
  }
  dds::ServerPort port;
  dds::ServiceClient client;

  // Every step received until `count` came or a second passed with nothing new.
  std::vector<std::uint64_t> receive(std::size_t count) {
    std::vector<std::uint64_t> steps;
    StateSample m;
    while (steps.size() < count && client.wait_state(m, 1s)) steps.push_back(m.sample.step);
    return steps;
  }
};

Sample sample(std::uint64_t step) {
  Sample s;
  s.step = step;
  s.t_s = 1e-4 * static_cast<double>(step);
  return s;
}

bool in_order(const std::vector<std::uint64_t>& steps, std::uint64_t first) {
  for (std::size_t i = 0; i < steps.size(); ++i)
    if (steps[i] != first + i) return false;
  return true;
}

TEST(StatePublisher, ABurstFarLargerThanTheRingArrivesWholeAndInOrder) {
  Endpoints e(146);
  ASSERT_TRUE(e.matched());
  const std::uint64_t n = 20000;
  StatePublisher::Counters c;
  {
    StatePublisher pub(e.sink(), 4);
    for (std::uint64_t k = 0; k < n; ++k) pub.push(sample(k));
    pub.drain();
    c = pub.counters();
  }
  EXPECT_EQ(c.written, n);
  EXPECT_EQ(c.failures, 0u);
  std::printf("ring of 4, %llu pushes: the loop waited %llu times\n",
              static_cast<unsigned long long>(n), static_cast<unsigned long long>(c.full_waits));
  const auto steps = e.receive(n);
  ASSERT_EQ(steps.size(), n);
  EXPECT_TRUE(in_order(steps, 0));
}

TEST(StatePublisher, WriteNowComesAfterWhatIsQueued) {
  Endpoints e(147);
  ASSERT_TRUE(e.matched());
  StatePublisher pub(e.sink(), 64);
  for (std::uint64_t k = 0; k < 500; ++k) pub.push(sample(k));
  pub.write_now(sample(500));  // lockstep takes over from realtime mid-stream
  for (std::uint64_t k = 501; k < 600; ++k) pub.push(sample(k));
  const auto steps = e.receive(600);
  ASSERT_EQ(steps.size(), 600u);
  EXPECT_TRUE(in_order(steps, 0));
}

TEST(StatePublisher, TheDestructorWritesWhatIsStillQueued) {
  Endpoints e(148);
  ASSERT_TRUE(e.matched());
  {
    StatePublisher pub(e.sink(), 4096);
    for (std::uint64_t k = 0; k < 3000; ++k) pub.push(sample(k));
  }  // no drain: shutdown must not lose the tail
  const auto steps = e.receive(3000);
  ASSERT_EQ(steps.size(), 3000u);
  EXPECT_TRUE(in_order(steps, 0));
}

}  // namespace
}  // namespace suspftc
