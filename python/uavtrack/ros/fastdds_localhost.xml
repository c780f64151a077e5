<?xml version="1.0" encoding="UTF-8"?>
<!--
  Fast DDS profile of the uavtrack ROS nodes and their tests: DDS traffic
  stays on this machine. One UDPv4 transport bound to the loopback address
  (127.0.0.1) replaces Fast DDS's built-in transports (UDP on every
  interface, shared memory), and discovery goes to the loopback peer only,
  no multicast. Selected by FASTDDS_DEFAULT_PROFILES_FILE (the tests and
  `python -m uavtrack.ros.env` set it) with RMW_IMPLEMENTATION=rmw_fastrtps_cpp
  and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST.
-->
<dds xmlns="http://www.eprosima.com">
  <profiles>
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>uavtrack_udp_loopback</transport_id>
        <type>UDPv4</type>
        <interfaceWhiteList>
          <address>127.0.0.1</address>
        </interfaceWhiteList>
      </transport_descriptor>
    </transport_descriptors>
    <participant profile_name="uavtrack_localhost" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>uavtrack_udp_loopback</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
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
        <defaultUnicastLocatorList>
          <locator>
            <udpv4>
              <address>127.0.0.1</address>
            </udpv4>
          </locator>
        </defaultUnicastLocatorList>
      </rtps>
    </participant>
  </profiles>
</dds>
