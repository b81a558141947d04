<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS settings of the rig's writers (loaded through FASTRTPS_DEFAULT_PROFILES_FILE; see mb_rig_common.qos).
     rmw_fastrtps applies a data_writer profile named after a topic to that topic's publishers, with the ROS QoS
     (reliability, durability, history) on top. -->
<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <!-- Fast DDS's own log: its warnings and errors on stderr. By default Fast DDS writes them on stdout, where the
       JSON document of a command goes: a shared-memory port that failed to open ("RTPS_TRANSPORT_SHM Error ...")
       came out ahead of a campaign's JSON and the document did not parse. -->
  <log>
    <use_default>FALSE</use_default>
    <consumer>
      <class>StdoutErrConsumer</class>
      <property>
        <name>stderr_threshold</name>
        <value>Log::Kind::Warning</value>
      </property>
    </consumer>
  </log>
  <profiles>
    <!-- The transports of every participant of the rig: shared memory with a 16 MB segment, and UDPv4 (discovery,
         other hosts). Fast DDS's default segment is 512 KB per participant, where one 0.1 s truth block at 20 kHz
         takes 352 KB (22 channels): a writer with one block still held by a slow reader had no room for the next,
         the sample was lost and sent again only at the writer's next heartbeat (3 s), and a fast-mode run stalled
         for 3 s; a block over 512 KB (0.2 s) did not go through shared memory at all, but in 64 KB UDP fragments.
         16 MB is 47 such blocks, the campaigns' pacing window (0.5 s, 5 blocks) nine times over. 7 stalls of
         3.2-3.3 s in three quick demos before, none after. -->
    <transport_descriptors>
      <transport_descriptor>
        <transport_id>rig_shm</transport_id>
        <type>SHM</type>
        <segment_size>16777216</segment_size>
      </transport_descriptor>
      <transport_descriptor>
        <transport_id>rig_udp</transport_id>
        <type>UDPv4</type>
      </transport_descriptor>
    </transport_descriptors>
    <!-- Every participant of the rig: it announces itself every 0.25 s instead of every 3 s. A participant that
         misses another's first announcements (both starting at once, one still importing) otherwise learns of it
         only at its next announcement: the graph's nodes appeared to each other 0 to 3 s after they were made, in
         steps of the 3 s period; with 0.25 s, within 0.3 s. A few hundred bytes per participant and period on the
         loopback. -->
    <participant profile_name="rig_participant" is_default_profile="true">
      <rtps>
        <userTransports>
          <transport_id>rig_shm</transport_id>
          <transport_id>rig_udp</transport_id>
        </userTransports>
        <useBuiltinTransports>false</useBuiltinTransports>
        <builtin>
          <discovery_config>
            <leaseAnnouncement><sec>0</sec><nanosec>250000000</nanosec></leaseAnnouncement>
          </discovery_config>
        </builtin>
      </rtps>
    </participant>
    <!-- /rig/events: a reader acknowledges a sample when the writer's heartbeat asks for it, every 3 s by default.
         The replay waits for each event's acknowledgement before it goes on (an event overtaken by later blocks
         would change results), so at 3 s a ten-point recording took a minute of waiting; 2 ms costs a few packets
         per event. -->
    <data_writer profile_name="/rig/events">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>2000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <!-- /analysis/*: a result is published once per record, the last one of a run just before the recorder is told to
         stop. A sample lost on the way (a reader's shared-memory queue full while it writes a burst) is sent again
         only when the writer's heartbeat reveals the gap, as no later sample follows. At the default 3 s that comes
         after the recorder's drain (mb_recording.recorder.DRAIN_QUIET_S, 0.2 s) has closed the file, and the
         recording lacks a result the live run had. 20 ms, on topics of a few messages per second. -->
    <data_writer profile_name="/analysis/damping">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_writer profile_name="/analysis/runout">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
    <data_writer profile_name="/analysis/friction">
      <times>
        <heartbeatPeriod><sec>0</sec><nanosec>20000000</nanosec></heartbeatPeriod>
      </times>
    </data_writer>
  </profiles>
</dds>
