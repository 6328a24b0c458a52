<?xml version="1.0" encoding="UTF-8"?>
<!-- Shared-memory-only transport (discovery included; no UDP socket at all), for tests and
     benches on one host: export FASTRTPS_DEFAULT_PROFILES_FILE=<this file>. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>shm_only</transport_id>
        <type>SHM</type>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="ddc_shm" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>shm_only</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
