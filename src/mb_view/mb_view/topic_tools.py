"""``./rig topic list|echo|hz`` and ``./rig node list``: what ``ros2 topic`` and ``ros2 node`` do, without ros2cli.

All of them work on ``ROS_DOMAIN_ID`` or ``--domain N``, wait up to ``--timeout`` seconds for what they look at
to appear and say so when nothing does (exit 1); a bad topic name exits 2. ``echo`` prints YAML as
``ros2 topic echo`` does, a ``mb_interfaces/msg/SampleBlock`` summarised (per channel min, max and mean with its
unit, not its samples); ``hz`` prints the receive rate over a window as ``ros2 topic hz`` does.
"""
from __future__ import annotations

import argparse
import sys
import time
from collections import deque

import numpy as np
import rclpy
import yaml
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy
from rclpy.serialization import deserialize_message

from mb_recording.recorder import RELIABLE_DEPTH
from mb_recording.ros_support import SAMPLE_BLOCK_TYPE, matching_qos, message_class

from . import graph


def message_to_dict(msg):
    """A ROS message as plain Python (dicts in field order, lists, numbers, strings), as YAML prints it."""
    if hasattr(msg, 'get_fields_and_field_types'):
        return {field: message_to_dict(getattr(msg, field)) for field in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or hasattr(msg, 'tolist'):
        return [message_to_dict(v) for v in (msg.tolist() if hasattr(msg, 'tolist') else msg)]
    if isinstance(msg, (bytes, bytearray)):
        return list(msg)
    return msg


def block_summary(block) -> dict:
    """A SampleBlock without its samples: what it is, and per channel the unit, min, max and mean."""
    n = block.samples_per_channel
    data = np.asarray(block.data, dtype=np.float64).reshape(-1, n) if n else np.empty((0, 0))
    channels = {}
    for c, (name, unit) in enumerate(zip(block.channel_names, block.units)):
        values = data[c] if c < len(data) else np.empty(0)
        channels[name] = {'unit': unit, 'min': float(values.min()) if values.size else None,
                          'max': float(values.max()) if values.size else None,
                          'mean': float(values.mean()) if values.size else None}
    return {'header': message_to_dict(block.header), 'sensor': block.sensor, 'location': block.location,
            'sample_rate_hz': block.sample_rate_hz, 'first_index': block.first_index, 'samples_per_channel': n,
            'channels': channels}


def rate_line(stamps) -> str:
    """The two lines ``ros2 topic hz`` prints for receive times ``stamps`` [s] (at least two)."""
    periods = np.diff(np.asarray(stamps))
    mean = periods.mean()
    return (f'average rate: {1.0 / mean:.3f}\n\tmin: {periods.min():.3f}s max: {periods.max():.3f}s '
            f'std dev: {periods.std():.5f}s window: {len(stamps)}')


class _Session:
    """One command's ROS node on the chosen domain, and the waits it does."""

    def __init__(self, domain: int | None, timeout: float):
        graph.init(None, domain)
        self.node = rclpy.create_node('_rig_topic_tool', enable_rosout=False, start_parameter_services=False)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)
        self.timeout = timeout

    def where(self) -> str:
        return f'on ROS domain {self.node.context.get_domain_id()}'

    def wait_for_topic(self, topic: str):
        """The (type, publishers) of ``topic`` once it has a publisher; None after the timeout."""
        found = {}

        def appeared() -> bool:
            found.update(graph.published_topics(self.node))
            return topic in found
        if not graph.spin_until(self.executor, appeared, self.timeout):
            return None
        return found[topic]

    def settled(self, look, spin_time: float):
        """``look()`` once something is there and it has not changed for ``spin_time`` s; None after the timeout."""
        if not graph.spin_until(self.executor, lambda: bool(look()), self.timeout):
            return None
        seen, since = look(), time.monotonic()
        while time.monotonic() - since < spin_time:
            self.executor.spin_once(timeout_sec=0.05)
            now = look()
            if now != seen:
                seen, since = now, time.monotonic()
        return seen

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown()


def _parser(prog: str, text: str) -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog=prog, description=text)
    parser.add_argument('--domain', type=int, help='ROS domain id (default: ROS_DOMAIN_ID)')
    parser.add_argument('--timeout', type=float, default=10.0,
                        help='seconds to wait for the topic or node to appear (default 10)')
    return parser


def _run(session: _Session, work) -> int:
    try:
        return work()
    except (KeyboardInterrupt, ExternalShutdownException):
        return 0
    finally:
        session.close()


def _listing(argv: list[str], prog: str, text: str, what: str, lines) -> int:
    """Print ``lines(node)`` (sorted) once it is not empty and has not changed for ``--spin-time`` seconds."""
    parser = _parser(prog, text)
    parser.add_argument('--spin-time', type=float, default=1.0,
                        help=f'seconds without a new {what} before the list is printed (default 1)')
    args = parser.parse_args(argv)
    session = _Session(args.domain, args.timeout)

    def work() -> int:
        found = session.settled(lambda: lines(session.node), args.spin_time)
        if not found:
            print(f'{prog}: no {what} {session.where()} within {args.timeout:g} s', file=sys.stderr)
            return 1
        print('\n'.join(sorted(found)))
        return 0
    return _run(session, work)


def topic_list(argv: list[str]) -> int:
    """``ros2 topic list -t``: every topic of the graph with its type, once discovery has settled."""
    def topics(node) -> set[str]:
        def used(topic) -> bool:  # by a node other than this tool's own
            endpoints = node.get_publishers_info_by_topic(topic) + node.get_subscriptions_info_by_topic(topic)
            return any(e.node_name != node.get_name() for e in endpoints)
        return {f"{topic} [{', '.join(types)}]" for topic, types in node.get_topic_names_and_types() if used(topic)}
    return _listing(argv, 'rig topic list', topic_list.__doc__, 'topic', topics)


def node_list(argv: list[str]) -> int:
    """``ros2 node list``: the fully qualified name of every node of the graph, once discovery has settled.

    Hidden nodes (a name that starts with ``_``, e.g. rotor_sim's progress reader) are left out, as ``ros2 node
    list`` leaves them out.
    """
    def nodes(node) -> set[str]:
        return {(ns.rstrip('/') + '/' + name) for name, ns in node.get_node_names_and_namespaces()
                if not name.startswith('_')} - {node.get_fully_qualified_name()}
    return _listing(argv, 'rig node list', node_list.__doc__, 'node', nodes)


def _subscribe(prog: str, session: _Session, name: str, callback, history: bool = True):
    """Subscribe raw to a topic once it appears; returns its type name, or an exit status (int) on failure.

    The QoS matches every publisher; ``history=False`` makes it volatile, so that only new messages come.
    """
    try:
        topic = graph.full_topic_name(name)
    except ValueError as error:
        print(f'{prog}: {error}', file=sys.stderr)
        return 2
    found = session.wait_for_topic(topic)
    if found is None:
        print(f'{prog}: topic {topic} did not appear {session.where()} within {session.timeout:g} s',
              file=sys.stderr)
        return 1
    type_name, publishers = found
    try:
        msg_class = message_class(type_name)
    except ImportError as error:
        print(f'{prog}: cannot decode {topic} ({type_name}): {error}', file=sys.stderr)
        return 1
    qos = matching_qos(publishers, RELIABLE_DEPTH)
    if not history:
        qos.durability = DurabilityPolicy.VOLATILE
    session.node.create_subscription(msg_class, topic, callback, qos, raw=True)
    print(f'{prog}: subscribed to {topic} [{type_name}]', file=sys.stderr, flush=True)
    return type_name


def topic_echo(argv: list[str]) -> int:
    """``ros2 topic echo TOPIC``: each message as YAML, ``---`` between them; a SampleBlock summarised."""
    parser = _parser('rig topic echo', topic_echo.__doc__)
    parser.add_argument('topic')
    parser.add_argument('--once', action='store_true', help='print the first message and exit')
    args = parser.parse_args(argv)
    session = _Session(args.domain, args.timeout)
    received: list[bytes] = []

    def work() -> int:
        type_name = _subscribe('rig topic echo', session, args.topic, received.append)
        if isinstance(type_name, int):
            return type_name
        msg_class = message_class(type_name)
        show = block_summary if type_name == SAMPLE_BLOCK_TYPE else message_to_dict
        if not graph.spin_until(session.executor, lambda: bool(received), args.timeout):
            print(f'rig topic echo: no message on {args.topic} within {args.timeout:g} s', file=sys.stderr)
            return 1
        while True:
            while received:
                msg = deserialize_message(received.pop(0), msg_class)
                sys.stdout.write(yaml.safe_dump(show(msg), sort_keys=False, default_flow_style=False) + '---\n')
                sys.stdout.flush()
                if args.once:
                    return 0
            session.executor.spin_once(timeout_sec=0.1)
    return _run(session, work)


def topic_hz(argv: list[str]) -> int:
    """``ros2 topic hz TOPIC``: the receive rate of new messages over the last ``--window``, printed every second."""
    parser = _parser('rig topic hz', topic_hz.__doc__)
    parser.add_argument('topic')
    parser.add_argument('-w', '--window', type=int, default=10000,
                        help='messages the rate is computed over (default 10000)')
    args = parser.parse_args(argv)
    if args.window < 2:
        parser.error(f'--window {args.window}: at least 2 messages')
    session = _Session(args.domain, args.timeout)
    stamps: deque[float] = deque(maxlen=args.window)

    def work() -> int:
        status = _subscribe('rig topic hz', session, args.topic, lambda _: stamps.append(time.monotonic()),
                            history=False)
        if isinstance(status, int):
            return status
        last = None
        next_print = time.monotonic() + 1.0
        while True:
            session.executor.spin_once(timeout_sec=max(0.0, min(0.1, next_print - time.monotonic())))
            if time.monotonic() < next_print:
                continue
            next_print += 1.0
            newest = stamps[-1] if stamps else None
            print(rate_line(list(stamps)) if len(stamps) > 1 and newest != last else 'no new messages',
                  flush=True)
            last = newest
    return _run(session, work)


def topic_command(argv: list[str]) -> int:
    """``./rig topic list|echo|hz``: as ``ros2 topic`` on a full ROS 2 install."""
    verbs = {'list': topic_list, 'echo': topic_echo, 'hz': topic_hz}
    if not argv or argv[0] not in verbs:
        print(f"rig topic: give one of {', '.join(verbs)} (then --help)", file=sys.stderr)
        return 0 if argv[:1] in (['-h'], ['--help']) else 2
    return verbs[argv[0]](argv[1:])


def node_command(argv: list[str]) -> int:
    """``./rig node list``: as ``ros2 node list`` on a full ROS 2 install."""
    if argv[:1] != ['list']:
        print('rig node: give list (then --help)', file=sys.stderr)
        return 0 if argv[:1] in (['-h'], ['--help']) else 2
    return node_list(argv[1:])
