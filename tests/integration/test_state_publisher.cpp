// The daemon's state writer thread (server/state_publisher): order kept, nothing dropped with
// a ring far smaller than the burst, write_now ordered after what is queued, the destructor
// writing what is left. Real Cyclone DDS, a reliable reader in the same process.
#include <gtest/gtest.h>

#include <chrono>
#include <optional>
#include <vector>

#include "state_publisher.hpp"

namespace suspftc {
namespace {

using namespace std::chrono_literals;

struct Endpoints {
  explicit Endpoints(int domain)
      : participant(domain),
        topic(participant, &suspftc_msg_VehicleState_desc, "suspftc/state", dds::TopicKind::kState),
        writer(participant, topic, dds::TopicKind::kState, 30000),
        reader(participant, topic, dds::TopicKind::kState, 30000) {}
  dds::Participant participant;
  dds::Topic topic;
  dds::Writer<suspftc_msg_VehicleState> writer;
  dds::Reader<suspftc_msg_VehicleState> reader;

  // Every step received until `count` came or a second passed with nothing new.
  std::vector<std::uint64_t> receive(std::size_t count) const {
    std::vector<std::uint64_t> steps;
    suspftc_msg_VehicleState m;
    auto last = std::chrono::steady_clock::now();
    while (steps.size() < count && std::chrono::steady_clock::now() - last < 1s) {
      if (reader.take(m)) {
        steps.push_back(m.step);
        last = std::chrono::steady_clock::now();
      } else {
        std::this_thread::sleep_for(100us);
      }
    }
    return steps;
  }
};

suspftc_msg_VehicleState sample(std::uint64_t step) {
  suspftc_msg_VehicleState m{};
  dds::put_string(m.vehicle_id, "car1");
  m.step = step;
  m.sim_time_s = 1e-4 * static_cast<double>(step);
  return m;
}

bool in_order(const std::vector<std::uint64_t>& steps, std::uint64_t first) {
  for (std::size_t i = 0; i < steps.size(); ++i)
    if (steps[i] != first + i) return false;
  return true;
}

TEST(StatePublisher, ABurstFarLargerThanTheRingArrivesWholeAndInOrder) {
  Endpoints e(146);
  ASSERT_TRUE(e.writer.wait_for_readers(5s));
  const std::uint64_t n = 20000;
  StatePublisher::Counters c;
  {
    StatePublisher pub(e.writer, 4);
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
  ASSERT_TRUE(e.writer.wait_for_readers(5s));
  StatePublisher pub(e.writer, 64);
  for (std::uint64_t k = 0; k < 500; ++k) pub.push(sample(k));
  pub.write_now(sample(500));  // lockstep takes over from realtime mid-stream
  for (std::uint64_t k = 501; k < 600; ++k) pub.push(sample(k));
  const auto steps = e.receive(600);
  ASSERT_EQ(steps.size(), 600u);
  EXPECT_TRUE(in_order(steps, 0));
}

TEST(StatePublisher, TheDestructorWritesWhatIsStillQueued) {
  Endpoints e(148);
  ASSERT_TRUE(e.writer.wait_for_readers(5s));
  {
    StatePublisher pub(e.writer, 4096);
    for (std::uint64_t k = 0; k < 3000; ++k) pub.push(sample(k));
  }  // no drain: shutdown must not lose the tail
  const auto steps = e.receive(3000);
  ASSERT_EQ(steps.size(), 3000u);
  EXPECT_TRUE(in_order(steps, 0));
}

}  // namespace
}  // namespace suspftc
