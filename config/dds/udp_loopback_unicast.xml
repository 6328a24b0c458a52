<?xml version="1.0" encoding="UTF-8"?>
<!-- Loopback-only UDPv4 with unicast-only discovery: no multicast locator, the initial peers are
     127.0.0.1's first 32 participant ports. Every discovery and handshake message of a participant
     then arrives on its one metatraffic unicast socket, so one receive thread processes every
     newly discovered participant. For DDS-Security on Fast DDS 2.9.1: its SecurityManager matches
     a new participant's handshake endpoints through one proxy-data object shared between the
     receive threads (fixed in 2.10, eProsima/Fast-DDS#3362); with the default multicast and
     unicast sockets, two participants discovered at the same moment made one pair of secure
     participants match the wrong endpoint and never authenticate. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>udp_loopback_unicast</transport_id>
        <type>UDPv4</type>
        <maxInitialPeersRange>32</maxInitialPeersRange>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="ddc_udp_loopback_unicast" is_default_profile="true">
      <rtps>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>127.0.0.1</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>udp_loopback_unicast</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
