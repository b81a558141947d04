"""The ``replay`` node: a recording's messages back on their topics, with their types and QoS, and ``/clock``.

The recorded bytes are published untouched (raw; in lock-step, a ``RUN_STARTED`` event says mode ``fast``:
:func:`lock_step_event`), ``/clock`` follows the recorded log times. Three paces:
``rate`` 1 is the recorded rate (wall-paced), another positive ``rate`` scales it, and ``rate`` 0 goes as fast
as the consumers take it: with ``pace_with`` (node names) it never runs more than ``window`` seconds of
simulated time ahead of the slowest of them, by their ``/rig/progress``, nor more than ``max_outstanding_blocks``
blocks ahead of what each has processed (within the history of its subscriptions), so nothing is lost, whatever the
length of the recorded blocks (see :meth:`Replay.frontier_ns`). A truncated or damaged recording replays what it holds,
and a warning says how much was lost.

Run: ``python -m mb_recording.replay --ros-args -p recording:=BAG -p rate:=0.0 -p pace_with:=[/a]``.
"""

from __future__ import annotations

import re
import sys
import threading
import time
from dataclasses import dataclass, field

import rclpy
import rclpy.executors
import yaml
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy

from mb_rig_common import spin, topics
from mb_rig_common.qos import BLOCK_QOS, CLOCK_QOS, PROGRESS_QOS
from mb_rig_common.stamps import block_end_ns, set_stamp_ns, stamp_ns

from .cdr import read_sample_block_span
from .reader import RecordingDamage, RecordingReader, read_recording
from .ros_support import SAMPLE_BLOCK_TYPE, from_bag_qos, message_class
from .schema import QosProfile

__all__ = ["Replay", "ReplayResult", "RecordingDamage", "lock_step_event", "read_recording", "main"]

EVENT_TYPE = "mb_interfaces/msg/RigEvent"
#: Longest wait for the consumers to acknowledge a replayed event before the replay goes on [s].
EVENT_ACK_TIMEOUT_S = 5.0
#: Publisher history depth: deep enough that a reliable subscriber keeps up within a pacing window.
PUBLISH_DEPTH = 1000
#: Blocks a paced consumer may have unprocessed, by default, over all the block topics it reads: three quarters of the
#: history each of the rig's block subscriptions keeps (so none of them can overflow, however the blocks are spread
#: over its topics), a quarter kept free for a consumer that counts its blocks late.
MAX_OUTSTANDING_BLOCKS = BLOCK_QOS.depth * 3 // 4
#: How the graph names an endpoint whose node it does not know yet (rmw_dds_common's graph cache).
UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"
# recorded topics not replayed by default (the past progress of the consumers, graph chatter)
DEFAULT_EXCLUDE = r"^/(rig/progress|parameter_events|rosout)$"


def lock_step_event(data: bytes) -> bytes:
    """A recorded RigEvent's CDR bytes as a lock-step replay publishes them: a ``RUN_STARTED`` says mode ``fast``.

    The consumers report their progress as often as the run's mode needs (``mb_rig_common.progress``): rarely in
    realtime, where nothing waits on the reports. A lock-step replay waits on them as fast mode does, whatever
    the mode the run was recorded in. Every other event, and a ``RUN_STARTED`` without a ``mode``, is unchanged.
    """
    from rclpy.serialization import deserialize_message, serialize_message
    event_class = message_class(EVENT_TYPE)
    event = deserialize_message(data, event_class)
    if event.type != event_class.RUN_STARTED or "mode" not in event.keys:
        return data
    values = list(event.values)
    values[list(event.keys).index("mode")] = "fast"
    event.values = values
    return serialize_message(event)


@dataclass
class ReplayResult:
    """What a replay did: messages published per topic, the log-time span, and the recording's damage."""

    published: dict[str, int] = field(default_factory=dict)
    first_log_ns: int = 0
    last_log_ns: int = 0
    wall_s: float = 0.0
    damage: RecordingDamage = field(default_factory=RecordingDamage)

    @property
    def rtf(self) -> float:
        """Recorded seconds replayed per wall second."""
        return (self.last_log_ns - self.first_log_ns) * 1e-9 / self.wall_s if self.wall_s > 0 else 0.0


def _recorded_qos(channel_metadata: dict[str, str]) -> QosProfile:
    text = channel_metadata.get("offered_qos_profiles", "")
    try:
        profiles = yaml.safe_load(text) if text else None
        return QosProfile.from_dict(profiles[0]) if profiles else QosProfile()
    except (yaml.YAMLError, KeyError, TypeError, ValueError):
        return QosProfile()


class Replay(Node):
    """Publish a recording; call :meth:`run` (the node must be spun meanwhile, e.g. in another thread).

    Parameters (ROS)
    ----------------
    recording : string
        A ``.mcap`` file or a bag folder.
    rate : double
        1 recorded rate; >0 that multiple of it; 0 as fast as allowed (see ``pace_with``).
    pace_with : string[]
        Fully qualified node names whose ``/rig/progress`` paces the replay (lock-step).
    window : double
        Simulated time the replay may run ahead of the slowest ``pace_with`` consumer [s] (default 5, > 0).
    max_outstanding_blocks : int
        With ``rate`` 0 and ``pace_with``: blocks each paced node may have been sent and not processed yet, counted
        over the block topics it subscribes to (default :data:`MAX_OUTSTANDING_BLOCKS`, >= 1). A reliable
        subscription keeps the last ``depth`` messages: a consumer further behind than that would lose blocks.
    wait_for_matched : int
        Before starting, wait until every topic's publisher has this many matched subscriptions
        (default 1 when ``pace_with`` is set, else 0).
    match_timeout : double
        Longest wait for matches, for the first progress of each paced consumer and for it to catch up [s].
    publish_clock : bool
        Publish ``/clock`` (rosgraph_msgs/Clock) from the log times (default true).
    events_after_blocks : bool
        With ``rate`` 0 and ``pace_with``: publish an event only when every paced node has processed every block
        published before it on the topics it subscribes to (default false). DDS keeps no order between topics, so
        an event can otherwise overtake the last blocks of its time, as it cannot in a live campaign whose runner
        waits for the consumers before it resets, hammers or changes the speed.
    exclude : string
        Regular expression of topics not to replay. By default the recorded ``/rig/progress`` (replaying it would
        pace the replay on the past), ``/parameter_events`` and ``/rosout``.
    """

    def __init__(self, **kwargs):
        super().__init__("replay", **kwargs)
        self.declare_parameter("recording", "")
        self.declare_parameter("rate", 1.0)
        self.declare_parameter("pace_with", [""])
        self.declare_parameter("window", 5.0)
        self.declare_parameter("max_outstanding_blocks", MAX_OUTSTANDING_BLOCKS)
        self.declare_parameter("wait_for_matched", -1)
        self.declare_parameter("match_timeout", 10.0)
        self.declare_parameter("publish_clock", True)
        self.declare_parameter("exclude", DEFAULT_EXCLUDE)
        self.declare_parameter("events_after_blocks", False)
        get = self.get_parameter
        self.events_after_blocks = bool(get("events_after_blocks").value)
        self.blocks_done: dict[str, int] = {}
        try:
            self.exclude = re.compile(get("exclude").value) if get("exclude").value else None
        except re.error as error:
            raise ValueError(f"exclude={get('exclude').value!r} is not a regular expression: {error}") from None
        self.recording = get("recording").value
        if not self.recording:
            raise ValueError("recording is empty: name a .mcap file or a bag folder")
        self.rate = float(get("rate").value)
        if self.rate < 0:
            raise ValueError(f"rate={self.rate} is not allowed: use 1 (recorded), >0 (scaled) or 0 (as fast as "
                             "allowed)")
        self.pace_with = [n for n in get("pace_with").value if n]
        window = float(get("window").value)
        if not window > 0:
            raise ValueError(f"window={window} is not allowed: the simulated time the replay may run ahead of its "
                             "slowest paced consumer, > 0 [s]")
        self.window_ns = int(window * 1e9)
        self.max_outstanding = int(get("max_outstanding_blocks").value)
        if self.max_outstanding < 1:
            raise ValueError(f"max_outstanding_blocks={self.max_outstanding} is not allowed: >= 1 (blocks a paced "
                             f"consumer may have unprocessed; default {MAX_OUTSTANDING_BLOCKS})")
        # block topic -> the paced nodes that subscribe to it (learnt once the graph names every subscriber of it)
        self.readers: dict[str, tuple[str, ...]] = {}
        self.blocks_sent: dict[str, int] = {}  # paced node -> blocks published on the topics it subscribes to
        matched = int(get("wait_for_matched").value)
        self.wait_for_matched = matched if matched >= 0 else (1 if self.pace_with else 0)
        self.match_timeout = float(get("match_timeout").value)
        self.progress: dict[str, int] = {}
        self.publishers_by_topic: dict[str, object] = {}
        # the SampleBlock topics the recording's summary says hold blocks (empty for a file without a summary)
        self.block_topics: set[str] = set()
        self.reader: RecordingReader = read_recording(self.recording)
        self.clock_class = message_class("rosgraph_msgs/msg/Clock")
        self.clock_publisher = self.create_publisher(self.clock_class, topics.CLOCK, CLOCK_QOS) \
            if get("publish_clock").value else None
        if self.pace_with:
            self.create_subscription(message_class("mb_interfaces/msg/Progress"), topics.PROGRESS, self._on_progress,
                                     PROGRESS_QOS)
        self._prepare_publishers()

    def _on_progress(self, message) -> None:
        if message.node in self.pace_with:
            stamp = stamp_ns(message.header.stamp)
            self.progress[message.node] = max(stamp, self.progress.get(message.node, 0))
            self.blocks_done[message.node] = max(int(message.blocks_processed), self.blocks_done.get(message.node, 0))

    def _named_readers(self, topic: str) -> tuple[str, ...] | None:
        """The paced nodes among the subscribers of ``topic``; None while the graph has not named every subscriber.

        DDS matches a subscription before the graph learns which node owns it (that comes on another channel), and
        until then the graph calls its node ``_NODE_NAME_UNKNOWN_``: counted then, a paced node would be owed none of
        the blocks sent to it, and an event would go out before they are processed (the first RRO of a multi-point
        recording was lost so).
        """
        names = []
        for info in self.get_subscriptions_info_by_topic(topic):
            if info.node_name == UNKNOWN_NODE:
                return None
            names.append(f"{info.node_namespace.rstrip('/')}/{info.node_name}")
        return tuple(n for n in self.pace_with if n in names)

    def _learn_readers(self, topic: str) -> None:
        """Wait until the graph names every subscriber of ``topic``, and keep the paced ones (:attr:`readers`)."""
        def named() -> bool:
            readers = self._named_readers(topic)
            if readers is not None:
                self.readers[topic] = readers
            return readers is not None
        self._wait(named, f"the graph to name the subscribers of {topic}")

    def _outstanding_ok(self, topic: str) -> bool:
        """Whether every paced reader of ``topic`` has fewer than ``max_outstanding_blocks`` blocks unprocessed."""
        return all(self.blocks_sent.get(n, 0) - self.blocks_done.get(n, 0) < self.max_outstanding
                   for n in self.readers.get(topic, ()))

    def _prepare_publishers(self) -> None:
        """Publishers for every channel the summary names (a damaged file's are made as its channels appear)."""
        from mcap.reader import make_reader
        for path in self.reader.files:
            try:
                with open(path, "rb") as handle:
                    summary = make_reader(handle).get_summary()
            except Exception:  # no readable summary: the stream read will find the channels
                continue
            if summary is None:
                continue
            counts = summary.statistics.channel_message_counts if summary.statistics is not None else None
            for channel in summary.channels.values():
                schema = summary.schemas.get(channel.schema_id)
                if schema is not None and not self.excluded(channel.topic):
                    self._publisher(channel.topic, schema.name, dict(channel.metadata))
                    if schema.name == SAMPLE_BLOCK_TYPE and (counts is None or counts.get(channel.id, 0) > 0):
                        self.block_topics.add(channel.topic)

    def excluded(self, topic: str) -> bool:
        return self.exclude is not None and self.exclude.search(topic) is not None

    def _publisher(self, topic: str, schema_name: str, channel_metadata: dict[str, str]):
        if topic not in self.publishers_by_topic:
            msg_class = message_class(schema_name)
            qos = from_bag_qos(_recorded_qos(channel_metadata), PUBLISH_DEPTH)
            if schema_name == SAMPLE_BLOCK_TYPE:
                # offered transient-local whatever was recorded: it matches volatile readers and the rig's own
                # transient-local ones (mb_rig_common.progress.BLOCK_QOS) alike
                qos.durability = DurabilityPolicy.TRANSIENT_LOCAL
            self.publishers_by_topic[topic] = self.create_publisher(msg_class, topic, qos)
        return self.publishers_by_topic[topic]

    def _wait(self, predicate, what) -> None:
        """Until ``predicate()``; ``what`` (a text, or a callable giving it) names it when the wait times out."""
        deadline = time.monotonic() + self.match_timeout
        while not predicate():
            if self.stopping:
                raise InterruptedError("replay stopped")
            if time.monotonic() > deadline:
                where = ", ".join(f"{n} {self.progress[n] * 1e-9:.6f} s" if n in self.progress else f"{n} none"
                                  for n in self.pace_with)
                raise TimeoutError(f"replay timed out after {self.match_timeout} s waiting for "
                                   f"{what() if callable(what) else what}"
                                   + (f" (progress: {where})" if self.pace_with else ""))
            time.sleep(0.002)

    def _matched(self) -> bool:
        """Whether every replayed topic has matched its subscribers.

        That is ``wait_for_matched`` subscriptions, and every subscription the graph knows of on it (a message sent
        before a reader matches reaches it late, or not at all).
        """
        return all(p.get_subscription_count() >= max(self.wait_for_matched, self.count_subscribers(topic))
                   for topic, p in self.publishers_by_topic.items())

    def _paced_until(self) -> int:
        return min(self.progress.get(n, 0) for n in self.pace_with)

    def frontier_ns(self, last_block_end: dict[str, int]) -> int | None:
        """How far the consumers can get with the blocks already out.

        The earliest, over the block topics, of the end of the last block published; None while a block topic of
        the recording has had none out yet.

        A consumer reports the time up to which every input it has heard from has arrived, and one that has heard
        from none of its inputs stays at its ready report (0). So the frontier may only count once every block
        topic has started: counted over the topics out so far, it is the end of the first block of the first
        topic, which a consumer of another topic cannot reach before that topic's first block is out, and the
        replay waited for it until it timed out whenever a block was longer than the window (0.1 s blocks, window
        0.05 s). For the same reason the first block of a topic is never held back (:meth:`run`), which covers
        files without a summary, whose topics are known only as they come.
        """
        if not last_block_end or not self.block_topics <= last_block_end.keys():
            return None
        return min(last_block_end.values())

    @property
    def stopping(self) -> bool:
        """Asked to stop, by SIGINT or SIGTERM (``mb_rig_common.spin``)."""
        return spin.stop_requested()

    def run(self) -> ReplayResult:
        """Publish the whole recording at the chosen pace; returns what was published and the damage."""
        result = self.result = ReplayResult(damage=self.reader.damage)  # (filled in as the replay goes)
        if self.wait_for_matched:
            self._wait(self._matched, f"{self.wait_for_matched} subscription(s) on every replayed topic")
        lock_step = bool(self.pace_with) and self.rate == 0
        if lock_step:
            for topic in sorted(self.block_topics):
                self._learn_readers(topic)
        wall_start = time.monotonic()
        first_log = None
        last_block_end: dict[str, int] = {}
        for message in self.reader:
            if self.stopping:
                break
            if self.excluded(message.topic):
                continue
            publisher = self.publishers_by_topic.get(message.topic)
            if publisher is None:
                topic_info = self.reader.channels.get(message.topic, (message.schema_name, {}))
                publisher = self._publisher(message.topic, message.schema_name, topic_info[1])
                if self.wait_for_matched:
                    self._wait(lambda: publisher.get_subscription_count() >= self.wait_for_matched,
                               f"a subscription on {message.topic}")
            if first_log is None:
                first_log = result.first_log_ns = message.log_time
            # Paced on the frontier of what is already out (frontier_ns). The consumers can always reach it, whatever
            # the block length and however the recorder interleaved the topics in the file, so the replay never
            # waits for a block it holds itself.
            frontier_ns = self.frontier_ns(last_block_end)
            if message.schema_name == SAMPLE_BLOCK_TYPE:
                block = read_sample_block_span(message.data)
                if lock_step and message.topic not in self.readers:  # a topic of a file without a summary
                    self._learn_readers(message.topic)
            if self.rate > 0:
                due = wall_start + (message.log_time - first_log) * 1e-9 / self.rate
                while not self.stopping and time.monotonic() < due:  # short sleeps: SIGINT stops at once
                    time.sleep(min(0.05, max(0.0, due - time.monotonic())))
                if self.stopping:
                    break
            elif lock_step and message.schema_name == SAMPLE_BLOCK_TYPE:
                # only data is paced: an event may be recorded before the last blocks of its time, and holding it
                # back until the consumers pass its time would wait for blocks that come after it in the file; and
                # a topic's first block is never held back in time (a consumer of that topic alone cannot move
                # without it), only by the blocks its readers have still to process
                # (the text of the wait is made only if it times out: this runs for every block)
                timed = frontier_ns is not None and message.topic in last_block_end
                self._wait(lambda: (not timed or frontier_ns <= self._paced_until() + self.window_ns)
                           and self._outstanding_ok(message.topic),
                           lambda: f"{', '.join(self.pace_with)}"
                                   f"{f' to reach {frontier_ns * 1e-9:.6f} s and' if timed else ''} to process all "
                                   f"but {self.max_outstanding - 1} of the blocks sent to them")
            if self.events_after_blocks and lock_step and message.schema_name == EVENT_TYPE:
                # every block out processed by the nodes that read it before the event: as a live campaign runs,
                # where the runner waits for every consumer before it resets, hammers or changes the speed
                owed = dict(self.blocks_sent)
                self._wait(lambda: all(self.blocks_done.get(n, 0) >= k for n, k in owed.items()),
                           "the consumers to process every block before an event")
            if self.clock_publisher is not None and message.log_time > result.last_log_ns:
                clock = self.clock_class()
                set_stamp_ns(clock.clock, message.log_time)
                self.clock_publisher.publish(clock)
            publisher.publish(lock_step_event(message.data) if lock_step and message.schema_name == EVENT_TYPE
                              else message.data)
            if message.schema_name == EVENT_TYPE:
                # an event is delivered before anything published after it: the consumers order their data by the
                # events (a record starts or ends at one), so an event overtaken by later blocks would change results
                publisher.wait_for_all_acked(Duration(seconds=EVENT_ACK_TIMEOUT_S))
            if message.schema_name == SAMPLE_BLOCK_TYPE:
                last_block_end[message.topic] = block_end_ns(block)
                for name in self.readers.get(message.topic, ()):
                    self.blocks_sent[name] = self.blocks_sent.get(name, 0) + 1
            result.published[message.topic] = result.published.get(message.topic, 0) + 1
            result.last_log_ns = max(result.last_log_ns, message.log_time)
        if self.pace_with and last_block_end and not self.stopping:
            final = min(last_block_end.values())
            self._wait(lambda: self._paced_until() >= final, f"{', '.join(self.pace_with)} to process the last block")
        result.wall_s = time.monotonic() - wall_start
        if not result.damage.intact:
            self.get_logger().warning(f"recording {self.recording} is damaged: {result.damage.summary()}")
        self.get_logger().info(f"replayed {sum(result.published.values())} messages in {result.wall_s:.3f} s")
        return result


def main(args: list[str] | None = None) -> int:
    """Replay a recording once, then exit (0, or 1 when it could not be replayed)."""
    # a signal, also while the node starts up (it is on the graph before its constructor returns), ends the replay
    # cleanly: the node's ``stopping`` reads it
    spin.init(sys.argv if args is None else args)
    try:
        node = Replay()
    except (OSError, ValueError, ImportError) as error:
        print(f"replay: {error}", file=sys.stderr)
        rclpy.try_shutdown()
        return 2 if isinstance(error, ValueError) else 1
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(node)
    done = threading.Event()

    def spin_executor() -> None:
        while not done.is_set():
            executor.spin_once(timeout_sec=0.05)

    spinner = threading.Thread(target=spin_executor, daemon=True)
    spinner.start()
    status = 0
    try:
        node.run()
    except (TimeoutError, InterruptedError, ImportError) as error:
        node.get_logger().error(str(error))
        status = 1
    finally:
        done.set()
        spinner.join()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return status


if __name__ == "__main__":
    sys.exit(main())
