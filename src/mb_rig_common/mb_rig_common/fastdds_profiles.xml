<?xml version="1.0" encoding="UTF-8" ?>
<!-- Fast DDS settings of the rig's writers (loaded through FASTRTPS_DEFAULT_PROFILES_FILE; see mb_rig_common.qos).
     rmw_fastrtps applies a data_writer profile named after a topic to that topic's publishers, with the ROS QoS
     (reliability, durability, history) on top. -->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <!-- /rig/events: a reader acknowledges a sample when the writer's heartbeat asks for it, every 3 s by default.
       The replay waits for each event's acknowledgement before it goes on (an event overtaken by later blocks
       would change results), so at 3 s a ten-point recording took a minute of waiting; 2 ms costs a few packets
       per event. -->
  <data_writer profile_name="/rig/events">
    <times>
      <heartbeatPeriod><sec>0</sec><nanosec>2000000</nanosec></heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
