<?xml version="1.0" encoding="UTF-8" ?>
<!-- Cyclone DDS for the simulated hosts of scripts/netns-hosts.sh: each host's one veth
     (eth0), with multicast discovery, so servers and clients on different hosts find each
     other as they would on a LAN. -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <General>
      <Interfaces>
        <NetworkInterface name="eth0" multicast="true" />
      </Interfaces>
    </General>
  </Domain>
</CycloneDDS>
