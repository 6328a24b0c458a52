<?xml version="1.0" encoding="UTF-8"?>
<!-- Loopback-only UDPv4 for tests and benches: export FASTRTPS_DEFAULT_PROFILES_FILE=<this file>.
     Discovery (multicast 239.255.0.1 joined on lo) and data stay on 127.0.0.1. Data-sharing is a
     DataWriter/DataReader QoS: ddc::core::ContextOptions::data_sharing = false turns it off. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="ddc_udp_loopback" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
