#include "dds_vehicle_node.hpp"

#include <spdlog/spdlog.h>

namespace suspftc {
namespace {

// The vehicle's port: on the shared domain of a fleet, or on a domain of its own.
dds::ServerPort make_port(const DdsNodeOptions& o, double sample_period_s) {
  const dds::ServerOptions so{o.domain, o.vehicle_id, sample_period_s, o.state_writer_depth,
                              16,       o.security,   o.claim_window};
  return o.shared_domain ? dds::ServerPort(o.shared_domain, so) : dds::ServerPort(so);
}

}  // namespace

DdsVehicleNode::DdsVehicleNode(const Scenario& scenario, const DdsNodeOptions& options)
    : port_(options.domain, options.vehicle_id,
            [&] {
              // Bad input joins nothing: the publish rate is checked before the domain is
              // joined (the node checks it again; the recorder's options come after the join,
              // as before the node knew no DDS).
              (void)publish_stride(options.publish_rate_hz, scenario.sample_period_s);
              return make_port(options, scenario.sample_period_s);
            }),
      node_(scenario, options, port_) {
  if (!port_.claim_checked()) {
    spdlog::warn(
        "identity '{}' may not read the status topic: this server cannot see another server of "
        "vehicle '{}' (run scripts/make-pki.sh on its folder again: it signs the permissions "
        "again)",
        options.security.identity, options.vehicle_id);
  }
}

}  // namespace suspftc
