<?xml version="1.0" encoding="UTF-8"?>
<!-- UDPv4 only, every interface: the transport of the containers (FASTRTPS_DEFAULT_PROFILES_FILE in
     compose.yaml). Containers do not share /dev/shm, so Fast DDS's builtin shared-memory transport
     must not be offered between them. Discovery comes from ROS_DISCOVERY_SERVER (a CLIENT of the
     `discovery` service); without it this profile falls back to multicast discovery. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="ddc_udp" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
