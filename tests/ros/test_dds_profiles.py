"""The rig's Fast DDS profiles (mb_rig_common.qos.DDS_PROFILES_FILE): an event on /rig/events, and a result on
/analysis/*, is acknowledged by a reader in another process within milliseconds, not at Fast DDS's default 3 s
heartbeat. The replay waits for each event's acknowledgement (at 3 s a ten-point recording took a minute of
waiting); a run's last result, lost on the way to the recorder, is sent again only at the writer's next heartbeat,
which must come while the recorder still drains."""
import os
import time
import xml.etree.ElementTree as ET

import pytest
from mb_interfaces.msg import RigEvent, RunoutHarmonics
from rclpy.duration import Duration

from mb_recording.recorder import DRAIN_QUIET_S
from mb_rig_common import topics
from mb_rig_common.qos import DDS_PROFILES_FILE, DDS_PROFILES_VARIABLE, EVENT_QOS, RESULT_QOS, with_dds_profiles


def heartbeat_periods() -> dict:
    """Topic -> the heartbeat period [s] its data_writer profile sets."""
    out = {}
    for writer in ET.parse(DDS_PROFILES_FILE).getroot().iter():
        period = writer.find('{*}times/{*}heartbeatPeriod') if writer.tag.endswith('data_writer') else None
        if period is not None:
            out[writer.get('profile_name')] = int(period.find('{*}sec').text) + 1e-9 * int(
                period.find('{*}nanosec').text)
    return out


def test_the_profiles_file_names_the_events_topic_and_every_process_gets_it():
    periods = heartbeat_periods()
    assert periods[topics.EVENTS] <= 0.01
    # a result lost on the way to the recorder is repaired at least 4 times over before its drain gives up
    assert all(periods[topic] <= DRAIN_QUIET_S / 4 for topic in topics.RESULTS.values()), periods
    # every participant announces itself 4 times a second: nodes starting together see each other within 0.3 s,
    # not at the next of Fast DDS's default 3 s announcements (bench: graph_start_s, timeline seen/ vs own_start/)
    default = [p for p in ET.parse(DDS_PROFILES_FILE).getroot() if p.tag.endswith('participant')
               and p.get('is_default_profile') == 'true']
    period = [e for e in default[0].iter() if e.tag.endswith('leaseAnnouncement')][0]
    assert int(period.find('{*}sec').text) + 1e-9 * int(period.find('{*}nanosec').text) <= 0.5
    assert with_dds_profiles({})[DDS_PROFILES_VARIABLE] == str(DDS_PROFILES_FILE)
    assert with_dds_profiles({DDS_PROFILES_VARIABLE: '/mine.xml'})[DDS_PROFILES_VARIABLE] == '/mine.xml'
    assert os.environ.get(DDS_PROFILES_VARIABLE) == str(DDS_PROFILES_FILE)  # ./rig sets it for this process


@pytest.mark.parametrize('topic', [topics.EVENTS, topics.RUNOUT])
def test_a_sample_is_acknowledged_within_a_tenth_of_a_second(ros, tmp_path, topic):
    if topic == topics.EVENTS:
        ros.start('mb_analysis', 'runout_analyzer')  # a reader of /rig/events in a process of its own
        publisher = ros.node.create_publisher(RigEvent, topic, EVENT_QOS)
    else:  # the recorder, a reader of every topic
        ros.start('mb_recording', 'recorder', params={'output': str(tmp_path / 'bag')})
        publisher = ros.node.create_publisher(RunoutHarmonics, topic, RESULT_QOS)
    ros.spin_until(lambda: publisher.get_subscription_count() >= 1, 60, f'a reader of {topic} in another process')
    waits = []
    for k in range(5):
        sample = RigEvent(type=RigEvent.PARAMETER_CHANGED, description=f"speed_hz = {10 + k} Hz", value=10.0 + k) \
            if topic == topics.EVENTS else RunoutHarmonics(status=0, rro_pkpk_m=1e-6 * (k + 1))
        start = time.monotonic()
        publisher.publish(sample)
        assert publisher.wait_for_all_acked(Duration(seconds=10.0))
        waits.append(time.monotonic() - start)
    # the first may still race the match; the default heartbeat would make every one of them about 3 s
    assert sorted(waits)[len(waits) // 2] < 0.1, waits
