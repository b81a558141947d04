"""Progress reports on ``/rig/progress`` (``mb_interfaces/Progress``), the lock-step of the rig's fast mode.

Every consumer of the simulation's output says how far (in simulated time) it has processed its inputs; the
simulation never runs more than its pacing window ahead of the slowest. Reporting after every block would cost
thousands of messages per wall second in fast mode, so a :class:`ProgressReporter` publishes at most every
``min_interval_s`` of wall time, and a steady-clock timer sends the latest state when it has not been sent yet, so
the last block of a run is always reported within ``min_interval_s`` and one more gap between blocks (at most twice
``min_interval_s``). The interval is what the run's mode needs
(:data:`REPORT_INTERVAL_S`): a consumer that hears the run's ``RUN_STARTED`` event passes it to
:meth:`~ProgressReporter.follow`, which takes the mode from the event's ``mode`` detail. The timer is set only
while a report is held back and cancelled when a block's report goes out first: a consumer that is not throttled
(a block every ``min_interval_s`` or less often) wakes only for its blocks, and one whose blocks come more often
than that wakes for the timer only when its blocks stop.

Before its first block a consumer says it is ready: a report at time 0, repeated every ``READY_PERIOD_S`` (a
node that starts later must hear it too) from when every input it was told to :meth:`~ProgressReporter.watch` has
matched a publisher. The simulation starts only when every node it paces with
has said so, so that no consumer misses the first blocks while its subscriptions are still being discovered.
"""
from __future__ import annotations

import time

from rclpy.clock import Clock, ClockType

from mb_rig_common.events import event_detail
from mb_rig_common.qos import PROGRESS_QOS, QUIET_PUBLISHER
from mb_rig_common.stamps import set_stamp_ns
from mb_rig_common.topics import PROGRESS as PROGRESS_TOPIC

READY_PERIOD_S = 0.2
#: Shortest wall time between two reports of a consumer, by the simulation's mode. Fast mode: the simulation runs
#: at most its pacing window ahead of the slowest report, so reports go out often. Realtime: the simulation keeps
#: to the wall clock and waits on none; only the end of a run is waited for (at most this long after its last block).
REPORT_INTERVAL_S = {'fast': 0.02, 'realtime': 0.25}


class ProgressReporter:
    """Publishes a node's progress, throttled in wall time (see the module docstring).

    Parameters
    ----------
    node : rclpy.node.Node
        The consumer; its fully qualified name is the report's ``node``.
    min_interval_s : float
        Shortest wall time between two reports [s].
    max_held_blocks : int
        Report anyway once this many blocks have been processed since the last report (0: never). For a consumer
        whose source runs ahead by a bounded number of messages (the recorder's reader depth): a report every
        ``min_interval_s`` would otherwise cap it at that many messages per interval.
    """

    def __init__(self, node, min_interval_s: float = REPORT_INTERVAL_S['fast'], max_held_blocks: int = 0):
        from mb_interfaces.msg import Progress
        self._msg_type = Progress
        self._node = node
        self._pub = node.create_publisher(Progress, PROGRESS_TOPIC, PROGRESS_QOS, event_callbacks=QUIET_PUBLISHER)
        self._interval = min_interval_s
        self._max_held = int(max_held_blocks)
        self._reported_blocks = 0
        self._last_wall = 0.0
        self._last_update = 0.0  # wall time of the last update()
        self._state = None  # (stamp_ns, blocks, dropped) not yet published
        self._watched: list = []
        self._outputs: list = []
        self._started = False  # True from the first update()
        self._armed = False  # from the first update(): the timer is set to send a report held back
        # before the first update: polls for the ready report; after: fires only when set by update()
        self._timer = node.create_timer(min_interval_s, self._on_timer, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def follow(self, event) -> None:
        """Report as often as the run's mode needs (:data:`REPORT_INTERVAL_S`), told by its ``RUN_STARTED`` event.

        ``event`` is any ``mb_interfaces/RigEvent``; only a ``RUN_STARTED`` with a ``mode`` detail of the table
        changes the interval. A mode changed while a run goes on is not followed: from realtime to fast, the
        pacing then waits on reports up to :data:`REPORT_INTERVAL_S` ``['realtime']`` apart until the next run.
        """
        if event.type == event.RUN_STARTED and (mode := event_detail(event, 'mode')) in REPORT_INTERVAL_S:
            self._interval = REPORT_INTERVAL_S[mode]

    def watch(self, subscription) -> None:
        """An input that must have matched a publisher before this consumer says it is ready."""
        self._watched.append(subscription)

    def watch_output(self, publisher) -> None:
        """Watch an output: it must have matched every subscriber the graph knows of before the node is ready.

        A reader that sees the writer before the writer sees it would miss the first blocks.
        """
        self._outputs.append(publisher)

    def _ready(self) -> bool:
        return all(s.get_publisher_count() > 0 for s in self._watched) and all(
            p.get_subscription_count() >= self._node.count_subscribers(p.topic_name) for p in self._outputs)

    def update(self, stamp_ns: int, blocks_processed: int, dropped_samples: int) -> None:
        """Record that inputs up to ``stamp_ns`` (simulated time) are processed; publish if it is time to."""
        self._started = True
        self._state = (int(stamp_ns), int(blocks_processed), int(dropped_samples))
        now = time.monotonic()
        gap_s, self._last_update = now - self._last_update, now
        wait_s = self._interval - (now - self._last_wall)
        if wait_s <= 0 or (self._max_held and blocks_processed - self._reported_blocks >= self._max_held):
            if self._armed:  # what it held back goes now: no wake-up for nothing
                self._timer.cancel()
                self._armed = False
            self.flush()
        elif not self._armed:  # held back: the timer sends it once the interval is over, and one more gap between
            # updates, so that a report is carried by the next update if the blocks go on coming as they came
            self._timer.timer_period_ns = max(1000, int((wait_s + min(gap_s, self._interval)) * 1e9))
            self._timer.reset()
            self._armed = True

    def _on_timer(self) -> None:
        if self._started:
            self._timer.cancel()  # until update() holds a report back again
            self._armed = False
        self.flush()

    def flush(self) -> None:
        """Publish the latest state now, if it has not been published (or the ready report, once due)."""
        if not self._started and self._watched and time.monotonic() - self._last_wall >= READY_PERIOD_S and \
                self._ready():
            self._state = (0, 0, 0)
        if self._state is None:
            return
        stamp_ns, blocks, dropped = self._state
        msg = self._msg_type(node=self._node.get_fully_qualified_name(), blocks_processed=blocks,
                             dropped_samples=dropped)
        set_stamp_ns(msg.header.stamp, stamp_ns)
        self._pub.publish(msg)
        self._reported_blocks = blocks
        self._state = None
        self._last_wall = time.monotonic()
