<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Localhost-only discovery for the test harness and `make demo` (test/ros_harness.py applies it
  together with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST; measured: with this profile a fresh
  participant sees all 40 participants of a crowded domain in about 1 s, without it 31 of 40).
  It is what the LOCALHOST range configures (shared memory + UDP on 127.0.0.1, no multicast, initial
  peers on 127.0.0.1) with two differences that make a fresh participant see a busy graph at once:
  * initial peers cover participant ids 0..99 (LOCALHOST covers 0..31: a participant that got a
    higher id, the 33rd on a domain, is never discovered by a participant started after it);
  * participants re-announce every 0.5 s (default 3 s): a fresh participant often learns an existing
    one only from that periodic announcement, so its graph stayed partial for seconds.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <transport_descriptors>
    <transport_descriptor>
      <transport_id>loopback_shm</transport_id>
      <type>SHM</type>
    </transport_descriptor>
    <transport_descriptor>
      <transport_id>loopback_udp</transport_id>
      <type>UDPv4</type>
      <interfaceWhiteList><address>127.0.0.1</address></interfaceWhiteList>
      <maxInitialPeersRange>100</maxInitialPeersRange>
    </transport_descriptor>
  </transport_descriptors>
  <participant profile_name="harness_loopback" is_default_profile="true">
    <rtps>
      <useBuiltinTransports>false</useBuiltinTransports>
      <userTransports>
        <transport_id>loopback_shm</transport_id>
        <transport_id>loopback_udp</transport_id>
      </userTransports>
      <builtin>
        <discovery_config>
          <leaseAnnouncement><sec>0</sec><nanosec>500000000</nanosec></leaseAnnouncement>
        </discovery_config>
        <metatrafficUnicastLocatorList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </metatrafficUnicastLocatorList>
        <initialPeersList>
          <locator><udpv4><address>127.0.0.1</address></udpv4></locator>
        </initialPeersList>
      </builtin>
    </rtps>
  </participant>
</profiles>
