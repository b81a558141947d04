"""The rig's Fast DDS profiles (mb_rig_common.qos.DDS_PROFILES_FILE): an event on /rig/events is acknowledged by a
reader in another process within milliseconds, not at Fast DDS's default 3 s heartbeat (the replay waits for each
event's acknowledgement, so a ten-point recording took a minute of waiting)."""
import os
import time
import xml.etree.ElementTree as ET

from mb_interfaces.msg import RigEvent
from rclpy.duration import Duration

from mb_rig_common import topics
from mb_rig_common.qos import DDS_PROFILES_FILE, DDS_PROFILES_VARIABLE, EVENT_QOS, with_dds_profiles


def test_the_profiles_file_names_the_events_topic_and_every_process_gets_it():
    names = [w.get('profile_name') for w in ET.parse(DDS_PROFILES_FILE).getroot().iter()
             if w.tag.endswith('data_writer')]
    assert topics.EVENTS in names
    # every participant announces itself 4 times a second: nodes starting together see each other within 0.3 s,
    # not at the next of Fast DDS's default 3 s announcements (bench: graph_start_s, timeline seen/ vs own_start/)
    default = [p for p in ET.parse(DDS_PROFILES_FILE).getroot() if p.tag.endswith('participant')
               and p.get('is_default_profile') == 'true']
    period = [e for e in default[0].iter() if e.tag.endswith('leaseAnnouncement')][0]
    assert int(period.find('{*}sec').text) + 1e-9 * int(period.find('{*}nanosec').text) <= 0.5
    assert with_dds_profiles({})[DDS_PROFILES_VARIABLE] == str(DDS_PROFILES_FILE)
    assert with_dds_profiles({DDS_PROFILES_VARIABLE: '/mine.xml'})[DDS_PROFILES_VARIABLE] == '/mine.xml'
    assert os.environ.get(DDS_PROFILES_VARIABLE) == str(DDS_PROFILES_FILE)  # ./rig sets it for this process


def test_an_event_is_acknowledged_within_a_tenth_of_a_second(ros):
    ros.start('mb_analysis', 'runout_analyzer')  # a reader of /rig/events in a process of its own
    publisher = ros.node.create_publisher(RigEvent, topics.EVENTS, EVENT_QOS)
    ros.spin_until(lambda: publisher.get_subscription_count() >= 1, 60, 'the analyzer on /rig/events')
    waits = []
    for k in range(5):
        event = RigEvent(type=RigEvent.PARAMETER_CHANGED, description=f'speed_hz = {10 + k} Hz', value=10.0 + k)
        start = time.monotonic()
        publisher.publish(event)
        assert publisher.wait_for_all_acked(Duration(seconds=10.0))
        waits.append(time.monotonic() - start)
    # the first may still race the match; the default heartbeat would make every one of them about 3 s
    assert sorted(waits)[len(waits) // 2] < 0.1, waits
