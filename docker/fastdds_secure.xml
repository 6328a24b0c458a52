<?xml version="1.0" encoding="UTF-8"?>
<!-- The containers of docker/compose.secure.yaml: UDPv4 only (containers share no /dev/shm) and
     unicast-only discovery. The bridge network has no usable multicast and Fast DDS 2.9.1 no
     secure discovery server, so every node service's fixed address on the `ddc` network is an
     initial peer (test/static checks this list against compose.secure.yaml). Metatraffic is
     received on one unicast locator (every interface of the container), so one receive thread
     handles every newly discovered participant: Fast DDS 2.9.1's SecurityManager shares one
     proxy-data object between receive threads when it matches a new participant's handshake
     endpoints (fixed in 2.10, eProsima/Fast-DDS#3362), and two participants discovered at once
     on two threads left a pair unauthenticated. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="ddc_udp_secure" is_default_profile="true">
      <rtps>
        <builtin>
          <metatrafficUnicastLocatorList>
            <locator>
              <udpv4/>
            </locator>
          </metatrafficUnicastLocatorList>
          <initialPeersList>
            <locator>
              <udpv4>
                <address>10.211.11.10</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>10.211.11.11</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>10.211.11.12</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>10.211.11.13</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>10.211.11.14</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>10.211.11.15</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>10.211.11.16</address>
              </udpv4>
            </locator>
            <locator>
              <udpv4>
                <address>10.211.11.17</address>
              </udpv4>
            </locator>
          </initialPeersList>
        </builtin>
        <userTransports>
          <transport_id>udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
