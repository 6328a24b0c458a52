<?xml version="1.0" encoding="UTF-8"?>
<!-- The QoS profiles of DESIGN §3, identical to the constants in
     components/core/include/ddc/core/runtime/qos.hpp (test_integration checks that they agree).
     Every profile is KEEP_LAST. Use from any Fast DDS application with
     create_datawriter_with_profile(topic, "<name>_writer") / create_datareader_with_profile. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <profiles>
    <!-- sensor: high-rate streams (vehicle/state, joint_state, muscle_state) -->
    <data_writer profile_name="sensor_writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos></topic>
      <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
    </data_writer>
    <data_reader profile_name="sensor_reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>5</depth></historyQos></topic>
      <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
    </data_reader>
    <!-- command: commands and status -->
    <data_writer profile_name="command_writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos></topic>
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
    </data_writer>
    <data_reader profile_name="command_reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>10</depth></historyQos></topic>
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
    </data_reader>
    <!-- event: transition_event, parameter_events, diagnostics -->
    <data_writer profile_name="event_writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos></topic>
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
    </data_writer>
    <data_reader profile_name="event_reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos></topic>
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
    </data_reader>
    <!-- service: request and reply topics -->
    <data_writer profile_name="service_writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos></topic>
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
    </data_writer>
    <data_reader profile_name="service_reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>100</depth></historyQos></topic>
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
    </data_reader>
    <!-- latched: late-joining state (trainer/model) -->
    <data_writer profile_name="latched_writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>TRANSIENT_LOCAL</kind></durability></qos>
    </data_writer>
    <data_reader profile_name="latched_reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos><reliability><kind>RELIABLE</kind></reliability><durability><kind>TRANSIENT_LOCAL</kind></durability></qos>
    </data_reader>
    <!-- clock: only the newest sim time matters -->
    <data_writer profile_name="clock_writer">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
    </data_writer>
    <data_reader profile_name="clock_reader">
      <topic><historyQos><kind>KEEP_LAST</kind><depth>1</depth></historyQos></topic>
      <qos><reliability><kind>BEST_EFFORT</kind></reliability><durability><kind>VOLATILE</kind></durability></qos>
    </data_reader>
  </profiles>
</dds>
