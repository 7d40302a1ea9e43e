// The state message's conversion, both ways, for what a client must see of a sample: here the
// sensors that read at a limit of their range (the last field of VehicleState).
#include <gtest/gtest.h>

#include "suspftc/dds/messages.hpp"

namespace suspftc {
namespace {

TEST(StateMessage, SaturatedSensorsRoundTrip) {
  Sample s;
  s.step = 12;
  s.saturated_sensors = static_cast<SaturationMask>((1u << static_cast<int>(SensorId::kSpoolRr)) |
                                                    (1u << static_cast<int>(SensorId::kHeave)));
  suspftc_msg_VehicleState m{};
  dds::to_msg(s, "car1", 1e-4, m);
  EXPECT_EQ(m.saturated_sensors, s.saturated_sensors);
  EXPECT_EQ(dds::from_msg(m).saturated_sensors, s.saturated_sensors);
}

TEST(StateMessage, SaturationBitsBeyondTheFifteenSensorsAreDropped) {
  suspftc_msg_VehicleState m{};
  m.saturated_sensors = 0xffff;  // a malformed writer: bit 15 names no sensor
  EXPECT_EQ(dds::from_msg(m).saturated_sensors, 0x7fff);
}

}  // namespace
}  // namespace suspftc
