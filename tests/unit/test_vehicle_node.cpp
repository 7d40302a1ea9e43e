// The vehicle's command handling through its port (server/vehicle_port.hpp), without DDS: an
// in-memory port (fake_vehicle_port.hpp) carries the commands in and the acks out. Every
// command is acked in the order it came, a malformed one with why, the acks of a batch only
// once send_acks says the status went out, a flood in batches; secure, a sender without the
// operator role is refused and an operator's accepted command is an event naming its role.
#include <gtest/gtest.h>

#include "command_intake.hpp"
#include "fake_vehicle_port.hpp"
#include "rejection_log.hpp"
#include "suspftc/config/scenario_loader.hpp"
#include "suspftc/service/world.hpp"

namespace suspftc {
namespace {

IncomingCommand command(std::uint64_t id, Decoded<Command> body) {
  return {CommandHeader{"car", id, "test-client"}, std::move(body)};
}

struct Vehicle {
  World world{parse_scenario("sample_period_s: 0.01\n", "node-test.yaml"), Pace::kFast, 1.0};
  FakeVehiclePort port;
  RejectionLog rejections;
  CommandIntake intake{port, world, rejections};
};

TEST(VehicleNodeCommands, EveryCommandIsAckedInOrderOnceTheStatusWentOut) {
  Vehicle v;
  v.port.push_command(command(1, Command{Pause{}}));
  v.port.push_command(command(2, Malformed{"mode 'fast' is not a mode"}));
  v.port.push_command(command(3, Command{SetMode{ControllerMode::kSmc}}));
  EXPECT_EQ(v.intake.process(), 2);
  EXPECT_TRUE(v.port.acks.empty()) << "acked before the status that shows the commands";
  v.intake.send_acks();
  ASSERT_EQ(v.port.acks.size(), 3u);
  EXPECT_EQ(v.port.acks[0].header.command_id, 1u);
  EXPECT_TRUE(v.port.acks[0].result.accepted);
  EXPECT_EQ(v.port.acks[1].header.command_id, 2u);
  EXPECT_FALSE(v.port.acks[1].result.accepted);
  EXPECT_EQ(v.port.acks[1].result.reason, "mode 'fast' is not a mode");
  EXPECT_EQ(v.port.acks[2].header.command_id, 3u);
  EXPECT_TRUE(v.port.acks[2].result.accepted) << v.port.acks[2].result.reason;
  EXPECT_TRUE(v.world.paused());
  EXPECT_EQ(v.world.counters().commands_accepted, 2u);
  EXPECT_EQ(v.world.counters().commands_rejected, 1u);
  EXPECT_TRUE(v.port.events.empty()) << "not secure: no event per command";
  v.intake.send_acks();
  EXPECT_EQ(v.port.acks.size(), 3u) << "an ack sent twice";
}

TEST(VehicleNodeCommands, AFloodIsDecidedInBatchesAndEveryCommandAcked) {
  Vehicle v;
  constexpr std::uint64_t kFlood = 600;
  for (std::uint64_t i = 0; i < kFlood; ++i) v.port.push_command(command(i, Command{Resume{}}));
  int accepted = 0;
  int calls = 0;
  for (int got = -1; got != 0; ++calls) {
    got = v.intake.process();
    accepted += got;
    // A batch is bounded: the loop gets back to its samples between batches.
    EXPECT_LE(got, 256);
    v.intake.send_acks();
  }
  EXPECT_EQ(accepted, static_cast<int>(kFlood));
  EXPECT_GE(calls, 3);
  ASSERT_EQ(v.port.acks.size(), kFlood);
  for (std::uint64_t i = 0; i < kFlood; ++i) EXPECT_EQ(v.port.acks[i].header.command_id, i);
}

TEST(VehicleNodeCommands, SecureTheSendersRoleDecidesAndAnAcceptedCommandIsAnEvent) {
  Vehicle v;
  Sender viewer{true, "alice", "viewer", std::nullopt};
  Sender op{true, "bob", "operator", std::nullopt};
  v.port.push_command(command(1, Command{Pause{}}), viewer);
  v.port.push_command(command(2, Command{Pause{}}), op);
  EXPECT_EQ(v.intake.process(), 1);
  v.intake.send_acks();
  ASSERT_EQ(v.port.acks.size(), 2u);
  EXPECT_FALSE(v.port.acks[0].result.accepted) << "a viewer paused the vehicle";
  EXPECT_NE(v.port.acks[0].result.reason.find("viewer"), std::string::npos)
      << v.port.acks[0].result.reason;
  EXPECT_TRUE(v.port.acks[1].result.accepted) << v.port.acks[1].result.reason;
  ASSERT_EQ(v.port.events.size(), 1u);
  EXPECT_EQ(v.port.events[0].vehicle_id, "car");
  EXPECT_NE(v.port.events[0].text.find("(by bob)"), std::string::npos) << v.port.events[0].text;
}

}  // namespace
}  // namespace suspftc
