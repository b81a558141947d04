"""A lock-step replay tells the consumers of a recorded realtime run to report as fast mode needs."""
from mb_interfaces.msg import RigEvent
from rclpy.serialization import deserialize_message, serialize_message

from mb_recording.replay import lock_step_event


def _event(kind, keys, values):
    event = RigEvent(type=kind, source='/rotor_sim', description='run started in realtime mode', value=0.0,
                     value_unit='s', keys=keys, values=values)
    event.header.stamp.sec = 3
    return serialize_message(event)


def test_a_run_started_in_realtime_is_replayed_in_lock_step_as_fast():
    replayed = deserialize_message(lock_step_event(_event(RigEvent.RUN_STARTED, ['x', 'mode'], ['1', 'realtime'])),
                                   RigEvent)
    assert (list(replayed.keys), list(replayed.values)) == (['x', 'mode'], ['1', 'fast'])
    assert (replayed.type, replayed.source, replayed.header.stamp.sec, replayed.description) == (
        RigEvent.RUN_STARTED, '/rotor_sim', 3, 'run started in realtime mode')


def test_other_events_and_a_run_started_without_a_mode_are_untouched():
    for data in (_event(RigEvent.SPEED_REACHED, ['mode'], ['realtime']), _event(RigEvent.RUN_STARTED, [], [])):
        assert lock_step_event(data) == data
