"""The rig's Fast DDS profiles (mb_rig_common.qos.DDS_PROFILES_FILE): an event on /rig/events, and a result on
/analysis/*, is acknowledged by a reader in another process within milliseconds, not at Fast DDS's default 3 s
heartbeat. The replay waits for each event's acknowledgement (at 3 s a ten-point recording took a minute of
waiting); a run's last result, lost on the way to the recorder, is sent again only at the writer's next heartbeat,
which must come while the recorder still drains."""
import os
import subprocess
import sys
import time
import xml.etree.ElementTree as ET

import pytest
from harness import next_domain_id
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
    default = [p for p in ET.parse(DDS_PROFILES_FILE).getroot().iter() if p.tag.endswith('participant')
               and p.get('is_default_profile') == 'true']
    period = [e for e in default[0].iter() if e.tag.endswith('leaseAnnouncement')][0]
    assert int(period.find('{*}sec').text) + 1e-9 * int(period.find('{*}nanosec').text) <= 0.5
    assert with_dds_profiles({})[DDS_PROFILES_VARIABLE] == str(DDS_PROFILES_FILE)
    assert with_dds_profiles({DDS_PROFILES_VARIABLE: '/mine.xml'})[DDS_PROFILES_VARIABLE] == '/mine.xml'
    assert os.environ.get(DDS_PROFILES_VARIABLE) == str(DDS_PROFILES_FILE)  # ./rig sets it for this process


def test_fast_dds_logs_its_errors_on_stderr_not_on_stdout(tmp_path):
    """Fast DDS's own log goes to stdout by default, where a command's JSON goes; the profiles send it to stderr.
    An error provoked in a copy of the rig's file (a profile with an element Fast DDS does not know) shows."""
    text = DDS_PROFILES_FILE.read_text()
    assert text.count('</profiles>') == 1
    mistaken = tmp_path / 'profiles.xml'
    mistaken.write_text(text.replace('</profiles>', '<data_writer profile_name="/x"><no_such_element/></data_writer>'
                                                   '</profiles>'))
    env = dict(os.environ, ROS_DOMAIN_ID=str(next_domain_id()), **{DDS_PROFILES_VARIABLE: str(mistaken)})
    out = subprocess.run([sys.executable, '-c', 'import rclpy; rclpy.init(); rclpy.create_node("x"); print("done")'],
                         capture_output=True, text=True, env=env, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout == 'done\n'
    assert 'XMLPARSER' in out.stderr and 'no_such_element' in out.stderr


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


def test_every_participant_has_a_shared_memory_segment_for_the_campaigns_pacing_window(tmp_path):
    """The rig's participants get a 16 MB shared-memory segment, not Fast DDS's default 512 KB: a writer there had room
    for one 0.1 s truth block (352 KB at 20 kHz), the next one was lost while a reader held the first and sent again
    only at the next heartbeat, 3 s later (7 stalls of 3.2-3.3 s in 3 quick demos; none with the segment). Checked
    on the segment Fast DDS makes for a process started with the rig's environment."""
    import subprocess
    import sys
    from pathlib import Path

    from mb_campaigns.runner import PACE_WINDOW_S
    from mb_sim.node import FAST_BLOCK_S
    from mb_sim.state import TRUTH_CHANNELS
    shm = Path('/dev/shm')
    if not shm.is_dir():
        pytest.skip('no /dev/shm here')
    block_bytes = len(TRUTH_CHANNELS) * 8 * round(20_000 * FAST_BLOCK_S)
    # the probe lists the segments before and after it makes its node: the new one is its own (the one of another
    # process starting meanwhile would be of the same profile, this one's or not: the largest is taken)
    code = ('import os, rclpy; seg = lambda: {f: os.path.getsize("/dev/shm/" + f) for f in os.listdir("/dev/shm") '
            'if f.startswith("fastrtps_") and "port" not in f and not f.endswith("_el")}; before = seg(); '
            'rclpy.init(); node = rclpy.create_node("segment_probe"); '
            'print(max((v for k, v in seg().items() if k not in before), default=0))')
    env = with_dds_profiles(dict(os.environ, ROS_DOMAIN_ID='231'))
    done = subprocess.run([sys.executable, '-c', code], env=env, capture_output=True, text=True, timeout=60)
    assert done.returncode == 0, done.stderr[-2000:]
    size = int(done.stdout.split()[-1])
    # the campaigns' pacing window of blocks eight times over (a window is 5 blocks of 352 KB), not the default 512 KB
    assert size >= 8 * block_bytes * PACE_WINDOW_S / FAST_BLOCK_S and size >= 16 * 2**20, size
