<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS (eProsima, 2.9) on loopback only, to meet a Cyclone DDS that runs with
     scripts/dds-loopback.xml: UDPv4 on 127.0.0.1, no shared memory (Cyclone does not speak
     Fast DDS's), no multicast (dds-loopback.xml turns it off), and unicast discovery to the
     well-known ports of the participant indices Cyclone may use there (0..50: its
     MaxAutoParticipantIndex). Use it with FASTRTPS_DEFAULT_PROFILES_FILE=<this file>. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>suspftc_udp_lo</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      <maxInitialPeersRange>51</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="suspftc_loopback" is_default_profile="true">
    <rtps>
      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports><transport_id>suspftc_udp_lo</transport_id></userTransports>
      <builtin>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
      </builtin>
      <defaultUnicastLocatorList>
        <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
      </defaultUnicastLocatorList>
    </rtps>
  </participant>
</profiles>
