"""The ``recorder`` node: every topic (or a chosen set) to an MCAP bag as ``ros2 bag record -s mcap`` writes it.

It subscribes raw, so the CDR bytes are written untouched; ``log_time`` is the node's clock at receipt (sim
time with ``use_sim_time``), ``publish_time`` the message's header stamp where it has one. For lock-step pacing
it publishes ``mb_interfaces/msg/Progress`` on ``/rig/progress``: the simulated time up to which every
SampleBlock topic it records has been written, and the gaps it found in ``first_index``.

Run: ``python -m mb_recording.recorder --ros-args -p use_sim_time:=true -p output:=DIR``.
"""

from __future__ import annotations

import datetime
import json
import re
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import rclpy
import rclpy.executors
from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
from rclpy.clock import Clock, ClockType
from rclpy.node import Node

from mb_rig_common import spin
from mb_rig_common.diagnostics import Health, Status
from mb_rig_common.progress import ProgressReporter
from mb_rig_common.stamps import span_end_ns

from .cdr import SpanReader, leading_stamp_ns
from .ros_support import SAMPLE_BLOCK_TYPE, matching_qos, message_class, to_bag_qos
from .schema import InterfaceNotFoundError, message_definition
from .writer import COMPRESSIONS, McapRecordingWriter

#: History depth of reliable subscriptions: room for bursts between executor turns.
RELIABLE_DEPTH = 1000
#: Messages written from one subscription per executor wake-up at most. An executor turn (the wait set built anew
#: over every subscription, timer and service of the node) costs as much as writing some ten messages, so a burst
#: is taken in one turn; the bound (about 6 ms of writing) gives the other topics and ~/stop their turn.
TAKEN_PER_TURN = 256


def default_output(now: datetime.datetime | None = None) -> Path:
    """``rosbag2_YYYY_MM_DD-HH_MM_SS`` in the working directory, as ``ros2 bag record`` names a new bag."""
    return Path.cwd() / (now or datetime.datetime.now()).strftime("rosbag2_%Y_%m_%d-%H_%M_%S")


def parse_config(text: str) -> dict:
    """``config_json``: a JSON object, or {} for an empty text (ValueError otherwise)."""
    try:
        config = json.loads(text) if text else {}
    except json.JSONDecodeError as error:
        raise ValueError(f"config_json is not valid JSON: {error}") from error
    if not isinstance(config, dict):
        raise ValueError(f"config_json must be a JSON object, not {type(config).__name__}")
    return config


def _take_pending(subscription, batch: list[bytes], limit: int | None) -> list[bytes]:
    """``batch`` with the raw messages waiting on ``subscription`` appended, up to ``limit`` in all (None: all)."""
    handle, msg_type = subscription.handle, subscription.msg_type
    with handle:  # held as the executor holds it to take a message
        while (limit is None or len(batch) < limit) and (taken := handle.take_message(msg_type, True)) is not None:
            batch.append(taken[0])
    return batch


def header_first(definition: str) -> bool:
    """True when a message's first field is a ``std_msgs/Header``, whose stamp then leads the CDR payload."""
    for line in definition.splitlines():
        stripped = line.split("#", 1)[0].strip()
        if stripped:
            return stripped.split()[0] in ("std_msgs/Header", "Header")
    return False


@dataclass
class _BlockTopic:
    end_ns: int = 0
    next_index: int | None = None
    dropped: int = 0
    spans: SpanReader = field(default_factory=SpanReader)


class Recorder(Node):
    """Record topics raw to a rosbag2-style MCAP bag; see the module docstring.

    Parameters (ROS)
    ----------------
    topics : string[]
        Topics to record; empty (default) records every topic, new ones as they appear.
    exclude : string
        Regular expression; topics it matches (``re.search``) are not recorded.
    output : string
        Bag folder; default a new ``rosbag2_YYYY_MM_DD-HH_MM_SS`` in the working directory. It must not exist
        or be empty.
    config_json : string
        The rig configuration (a JSON object) stored as the ``mb_rig`` metadata record.
    compression : string
        ``none`` (default, as rosbag2) or ``zstd`` chunk compression.
    max_bag_size : int
        Split into a new file past this many bytes (0: never) [bytes].
    max_bag_duration : double
        Split into a new file past this much log time (0: never) [s].
    discovery_period : double
        Wall time between looks for new topics [s].
    output_root : string
        Read-only: the folder a new ``output`` set while running must lie in; default the first output's parent.

    Services: ``~/stop`` (write what is in flight, close the bag, end the process) and ``~/close`` (write what is in
    flight and close the bag, then record nothing until a new ``output`` is set, with its ``config_json`` in the
    same request: the warm graph's next run). The subscriptions stay, so the next bag starts with every topic.
    """

    def __init__(self, **kwargs):
        super().__init__("recorder", **kwargs)
        self.declare_parameter("topics", [""])
        self.declare_parameter("exclude", "")
        self.declare_parameter("output", "")
        self.declare_parameter("config_json", "")
        self.declare_parameter("compression", "none")
        self.declare_parameter("max_bag_size", 0)
        self.declare_parameter("max_bag_duration", 0.0)
        self.declare_parameter("discovery_period", 0.2)
        self.declare_parameter("output_root", "", ParameterDescriptor(read_only=True, description=(
            "folder a new output set while running must lie in (default: the first output's parent)")))
        get = self.get_parameter
        self.chosen_topics = [t for t in get("topics").value if t]
        exclude = get("exclude").value
        try:
            self.exclude = re.compile(exclude) if exclude else None
        except re.error as error:
            raise ValueError(f"exclude={exclude!r} is not a valid regular expression: {error}") from error
        compression = get("compression").value
        if compression not in COMPRESSIONS:
            raise ValueError(f"compression={compression!r} is not allowed: use one of {sorted(COMPRESSIONS)}")
        self.compression = compression
        config = parse_config(get("config_json").value)
        output = Path(get("output").value) if get("output").value else default_output()
        self.output_root = Path(get("output_root").value or output.parent).resolve()
        self.subscriptions_by_topic: dict[str, object] = {}
        self.topic_entries: dict[str, tuple] = {}  # topic -> (type, bag QoS profiles, definition)
        self.block_topics: dict[str, _BlockTopic] = {}
        self.closed_paths: list[Path] = []  # the files of the bags closed so far
        self.writer: McapRecordingWriter | None = self._open_writer(output, config)
        self.header_topics: set[str] = set()
        self.failed: OSError | None = None
        self.finished = False
        self.stop_requested = False  # by ~/stop: drain, then finish
        self._warned: set[str] = set()
        # a source paced on this report stays under the reader depth: report at least every eighth of it
        self.reporter = ProgressReporter(self, max_held_blocks=RELIABLE_DEPTH // 8)
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.discovery_timer = self.create_timer(float(get("discovery_period").value), self.discover, clock=wall)
        self.progress_timer = self.create_timer(0.5, self.publish_progress, clock=wall)
        from std_srvs.srv import Trigger  # std_srvs ships with common_interfaces
        self.stop_service = self.create_service(Trigger, "~/stop", self._stop_callback)
        self.close_service = self.create_service(Trigger, "~/close", self._close_callback)
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.health = Health(self, "recorder", self._health_status)
        self.discover()
        self.get_logger().info(f"recording to {output}")

    # -- discovery -------------------------------------------------------------------------------------------------

    def wanted(self, topic: str) -> bool:
        """Whether a topic is to be recorded under the ``topics`` and ``exclude`` parameters."""
        if self.chosen_topics and topic not in self.chosen_topics:
            return False
        if any(part.startswith("_") for part in topic.split("/")):
            return False  # hidden topics, as ros2 bag record leaves them out by default
        return not (self.exclude and self.exclude.search(topic))

    def discover(self) -> None:
        """Subscribe to every wanted topic that has a publisher and is not yet recorded."""
        if self.finished:
            return
        for topic, types in self.get_topic_names_and_types():
            if topic in self.subscriptions_by_topic or not self.wanted(topic):
                continue
            if len(types) != 1:
                self._warn_once(topic, f"not recording {topic}: it carries several types {types}")
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            self.subscribe(topic, types[0], publishers)

    def subscribe(self, topic: str, type_name: str, publishers) -> None:
        """Subscribe raw to a topic with a QoS every current publisher matches, as rosbag2 adapts it."""
        try:
            msg_class = message_class(type_name)
            definition = message_definition(type_name)
        except (ImportError, InterfaceNotFoundError, ValueError) as error:
            self._warn_once(topic, f"not recording {topic} ({type_name}): {error}")
            return
        qos = matching_qos(publishers, RELIABLE_DEPTH)
        self.topic_entries[topic] = (type_name, [to_bag_qos(p.qos_profile) for p in publishers], definition)
        if self.writer is not None:
            self.writer.add_topic(topic, type_name, self.topic_entries[topic][1], definition=definition)
        if header_first(definition):
            self.header_topics.add(topic)
        if type_name == SAMPLE_BLOCK_TYPE:
            self.block_topics[topic] = _BlockTopic()
        self.subscriptions_by_topic[topic] = self.create_subscription(
            msg_class, topic, lambda data, topic=topic: self.on_messages(topic, data), qos, raw=True)
        if type_name == SAMPLE_BLOCK_TYPE:
            self.reporter.watch(self.subscriptions_by_topic[topic])
        self.get_logger().info(f"recording {topic} ({type_name}, {qos.reliability.name.lower()})")

    # -- recording -------------------------------------------------------------------------------------------------

    def on_messages(self, topic: str, data: bytes) -> None:
        """Write the message the executor took and what else has arrived on its topic (``TAKEN_PER_TURN``).

        The messages of one turn share its log time (the node's clock when the turn began) and one progress report.
        """
        if self.finished or self.writer is None:
            return  # closed (~/close): nothing is recorded until a new output is set
        log_ns = self.get_clock().now().nanoseconds
        subscription = self.subscriptions_by_topic[topic]
        self.write_messages(topic, _take_pending(subscription, [data], TAKEN_PER_TURN), log_ns)
        if topic in self.block_topics:
            self.publish_progress()

    def write_messages(self, topic: str, batch: list[bytes], log_ns: int) -> bool:
        """Write raw messages of one topic taken at one time, accounting SampleBlocks for the progress report.

        False when writing failed (the bag is closed then).
        """
        block_topic = self.block_topics.get(topic)
        if block_topic is not None:
            spans = [block_topic.spans.read(data) for data in batch]
            messages = zip(batch, [span[0] for span in spans])
        elif topic in self.header_topics:
            messages = [(data, log_ns if (stamp := leading_stamp_ns(data)) is None else stamp) for data in batch]
        else:
            messages = [(data, log_ns) for data in batch]
        try:
            self.writer.write_batch(topic, messages, log_ns)
        except OSError as error:
            self.failed = error
            self.get_logger().error(str(error))
            self.finish()
            return False
        if block_topic is not None:
            next_index, end_ns, dropped = block_topic.next_index, block_topic.end_ns, block_topic.dropped
            for stamp, rate, first_index, samples in spans:
                if next_index is not None and first_index > next_index:
                    dropped += first_index - next_index
                next_index = first_index + samples
                end_ns = max(end_ns, span_end_ns(stamp, samples, rate))
            block_topic.next_index, block_topic.end_ns, block_topic.dropped = next_index, end_ns, dropped
            self.blocks_processed += len(spans)
        return True

    def progress_stamp_ns(self) -> int:
        """Sim time up to which every SampleBlock topic seen so far is written (0 before the first block)."""
        ends = [b.end_ns for b in self.block_topics.values() if b.next_index is not None]
        return min(ends) if ends else 0

    def dropped_samples(self) -> int:
        """Samples missing in the recorded SampleBlock streams (gaps in ``first_index``)."""
        return sum(b.dropped for b in self.block_topics.values())

    def publish_progress(self) -> None:
        """Publish how far the recording has got (``mb_interfaces/msg/Progress``)."""
        # before the first block, the reporter's ready report speaks for the recorder; between bags, nothing does
        if self.blocks_processed and self.writer is not None:
            self.reporter.update(self.progress_stamp_ns(), self.blocks_processed, self.dropped_samples())

    def finish(self) -> list[Path]:
        """Stop recording and close the bag cleanly (summary, metadata records, ``metadata.yaml``)."""
        if self.finished:
            return self.writer.paths if self.writer is not None else self.closed_paths
        self.finished = True
        for subscription in self.subscriptions_by_topic.values():
            self.destroy_subscription(subscription)
        self.subscriptions_by_topic.clear()
        if self.writer is None:
            return self.closed_paths
        try:
            paths = self.writer.close()
        except OSError as error:
            self.failed = error
            self.get_logger().error(str(error))
            return self.writer.paths
        self.get_logger().info(f"recording closed: {', '.join(map(str, paths))}")
        return paths

    # -- one bag after another (the warm graph) ---------------------------------------------------------------

    def _open_writer(self, output: Path, config: dict) -> McapRecordingWriter:
        """A new bag at ``output`` (an empty or new folder) with every topic recorded so far; progress from 0."""
        if output.exists() and (not output.is_dir() or any(output.iterdir())):
            raise FileExistsError(f"output={str(output)!r} already exists and is not an empty folder")
        get = self.get_parameter
        writer = McapRecordingWriter(
            output, compression=self.compression, rig_config=config, max_bag_size=int(get("max_bag_size").value),
            max_bag_duration_ns=int(float(get("max_bag_duration").value) * 1e9))
        for topic, (type_name, profiles, definition) in self.topic_entries.items():
            writer.add_topic(topic, type_name, profiles, definition=definition)
        for topic in self.block_topics:
            self.block_topics[topic] = _BlockTopic(dropped=self.block_topics[topic].dropped)
        self.blocks_processed = 0
        self.output = output
        return writer

    def _on_set_parameters(self, parameters) -> SetParametersResult:
        """A new ``output`` (with ``config_json``) opens the next bag once the last one is closed (``~/close``)."""
        new = {p.name: p.value for p in parameters}
        if "output" not in new and "config_json" not in new:
            return SetParametersResult(successful=True)
        if self.finished:
            return SetParametersResult(successful=False, reason="output: the recording has finished")
        if self.writer is not None:
            return SetParametersResult(successful=False, reason=(
                f"output and config_json change only between bags: {self.writer.path} is open; ~/close it first"))
        try:
            config = parse_config(new.get("config_json", self.get_parameter("config_json").value))
            output = Path(str(new.get("output") or "")).resolve()
            if not str(new.get("output") or "") or not output.is_relative_to(self.output_root):
                raise ValueError(f"output={new.get('output')!r}: must be a folder inside {self.output_root}")
            self.writer = self._open_writer(output, config)
        except (OSError, ValueError) as error:
            return SetParametersResult(successful=False, reason=str(error))
        self.get_logger().info(f"recording to {output}")
        return SetParametersResult(successful=True)

    def drain_now(self, quiet_s: float, max_s: float) -> None:
        """Write what arrives on every topic until nothing has for ``quiet_s`` (at most ``max_s``) of wall time.

        Taken straight from the subscriptions, inside a service callback: the executor is busy with it.
        """
        deadline = time.monotonic() + max_s
        quiet_since = time.monotonic()
        while self.writer is not None and time.monotonic() < deadline:
            log_ns = self.get_clock().now().nanoseconds
            taken_any = False
            for topic, subscription in list(self.subscriptions_by_topic.items()):
                batch = _take_pending(subscription, [], None)
                if batch:
                    taken_any = True
                    if not self.write_messages(topic, batch, log_ns):
                        return
            if taken_any:
                quiet_since = time.monotonic()
            elif time.monotonic() - quiet_since >= quiet_s:
                return
            time.sleep(0.005)

    def _close_callback(self, request, response):
        """``~/close``: what is in flight written, the bag closed; the reply comes once it is."""
        if self.writer is None or self.finished:
            response.success, response.message = False, "no bag is open"
            return response
        self.drain_now(DRAIN_QUIET_S, DRAIN_MAX_S)
        writer, self.writer = self.writer, None
        if self.failed is None:
            try:
                self.closed_paths = writer.close()
            except OSError as error:
                self.failed = error
        response.success = self.failed is None
        response.message = str(self.failed) if self.failed else "closed: " + ", ".join(map(str, self.closed_paths))
        self.get_logger().info(f"recording {response.message}")
        return response

    def _health_status(self) -> Status:
        """The recorder's health for /diagnostics.

        Messages, bytes, the file being written and how many the bag split into; a write error is an ERROR, a gap
        in a recorded SampleBlock stream a WARN.
        """
        writer = self.writer
        files = writer.files if writer is not None else []
        values = {"messages": sum(f.message_count for f in files), "bytes": sum(f.bytes_written for f in files),
                  "file": str(writer.path) if writer is not None else "", "files": len(files),
                  "topics": len(self.topic_entries),
                  "dropped_samples": self.dropped_samples()}
        if self.failed is not None:
            return Status.error(f"recording failed: {self.failed}", **values)
        if values["dropped_samples"]:
            return Status.warn(f"{values['dropped_samples']} samples missing in the recorded blocks", **values)
        return Status.ok("closed" if self.finished or writer is None else "recording", **values)

    def _stop_callback(self, request, response):
        # a message already on its way (a result the caller has just received, on another topic than this request)
        # is still to be written: the main loop takes what is pending, then closes the bag, and the process ends
        # (its exit status says whether the bag was written cleanly)
        self.stop_requested = True
        response.success = self.failed is None
        response.message = str(self.failed) if self.failed else (
            f"closing {self.writer.path} after what is in flight" if self.writer is not None else "stopping")
        return response

    @property
    def messages_written(self) -> int:
        return sum(f.message_count for f in self.writer.files) if self.writer is not None else 0

    def _warn_once(self, key: str, text: str) -> None:
        if key not in self._warned:
            self._warned.add(key)
            self.get_logger().warning(text)


DRAIN_QUIET_S = 0.2  # [s] of wall time with nothing new to write: what was in flight at ~/stop has been written
DRAIN_MAX_S = 2.0  # [s] of wall time at most (a graph that goes on publishing is not waited for)


def drain(executor, node: Recorder) -> None:
    """Write the messages still arriving after ``~/stop`` until none has come for DRAIN_QUIET_S (or a signal)."""
    deadline = time.monotonic() + DRAIN_MAX_S
    quiet_since, count = time.monotonic(), node.messages_written
    while not spin.stop_requested() and not node.finished and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.02)
        if node.messages_written != count:
            quiet_since, count = time.monotonic(), node.messages_written
        elif time.monotonic() - quiet_since >= DRAIN_QUIET_S:
            return


def main(args: list[str] | None = None) -> int:
    """Run the recorder until SIGINT, SIGTERM or the ``~/stop`` service; the bag is closed cleanly on each."""
    spin.init(sys.argv if args is None else args)  # a signal asks the loop below to stop (and arms the watchdog)
    try:
        node = Recorder()
    except (OSError, ValueError) as error:
        print(f"recorder: {error}", file=sys.stderr)
        rclpy.try_shutdown()
        return 1 if isinstance(error, OSError) else 2
    executor = rclpy.executors.SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while not spin.stop_requested() and not node.finished and not node.stop_requested:
            executor.spin_once(timeout_sec=0.1)
        if node.stop_requested:
            drain(executor, node)
    finally:
        node.finish()
        failed = node.failed
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
