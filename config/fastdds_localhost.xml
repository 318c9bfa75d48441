<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS restricted to the loopback interface. ros2-client sends large service replies as
     DATA_FRAG, which rmw_fastrtps clients do not accept; over loopback (MTU 65536) get_plan replies
     up to ~64 KB go out unfragmented. Use: FASTDDS_DEFAULT_PROFILES_FILE=config/fastdds_localhost.xml -->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>udp_localhost</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="localhost_only" is_default_profile="true">
      <rtps>
        <userTransports><transport_id>udp_localhost</transport_id></userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
      </rtps>
    </participant>
  </profiles>
</dds>
