"""Health on ``/diagnostics`` (``diagnostic_msgs/DiagnosticArray``) as ROS drivers report it.

Each node of the rig owns one :class:`Health`: a steady-clock timer (1 Hz of wall time by default, whatever
``use_sim_time`` says) asks the node for its status, a :class:`Status`, and publishes it as one
``DiagnosticStatus`` named ``<node>: <what>``. A change to WARN or ERROR is also a log line, once per change, so a
problem shows in the log as well as in the diagnostics viewer.

Example
-------
>>> health = Health(node, 'rotor simulation', lambda: Status.ok('running', mode='fast'))  # doctest: +SKIP
"""
from __future__ import annotations

from dataclasses import dataclass, field

from rclpy.clock import Clock, ClockType

from mb_rig_common import topics
from mb_rig_common.qos import DIAGNOSTICS_QOS, QUIET_PUBLISHER

OK, WARN, ERROR, STALE = 0, 1, 2, 3  # diagnostic_msgs/DiagnosticStatus levels
LEVEL_NAMES = {OK: 'OK', WARN: 'WARN', ERROR: 'ERROR', STALE: 'STALE'}


@dataclass
class Status:
    """What a node says of its health: a level, a one-line message and key/value details."""

    level: int
    message: str
    values: dict = field(default_factory=dict)

    @classmethod
    def ok(cls, message: str, **values) -> Status:
        return cls(OK, message, values)

    @classmethod
    def warn(cls, message: str, **values) -> Status:
        return cls(WARN, message, values)

    @classmethod
    def error(cls, message: str, **values) -> Status:
        return cls(ERROR, message, values)

    def worst(self, other: Status) -> Status:
        """The more severe of two statuses, with the details of both; two problems of one level say both."""
        first, second = (self, other) if self.level >= other.level else (other, self)
        message = first.message
        if first.level == second.level != OK:
            message = f'{first.message}; {second.message}'
        return Status(first.level, message, {**second.values, **first.values})


class Health:
    """Publishes a node's :class:`Status` on ``/diagnostics`` every ``period_s`` of wall time.

    Parameters
    ----------
    node : rclpy.node.Node
    what : str
        What the node is, e.g. ``'rotor simulation'``; the status is named ``<node name>: <what>``.
    status : callable
        Returns the node's current :class:`Status`.
    hardware_id : str
        The ``hardware_id`` of the status (default the node's name).
    period_s : float
        Wall time between two reports [s].
    """

    def __init__(self, node, what: str, status, hardware_id: str = '', period_s: float = 1.0):
        from diagnostic_msgs.msg import DiagnosticArray
        self._array_type = DiagnosticArray
        self._node, self._status = node, status
        self.name = f'{node.get_name()}: {what}'
        self.hardware_id = hardware_id or node.get_name()
        self._pub = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS, DIAGNOSTICS_QOS,
                                          event_callbacks=QUIET_PUBLISHER)
        self._last_level = OK
        self.reports = 0
        node.create_timer(period_s, self.publish, clock=Clock(clock_type=ClockType.STEADY_TIME))

    def publish(self) -> Status:
        """Ask the node for its status and publish it now; returns the status."""
        from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
        status = self._status()
        msg = self._array_type()
        msg.header.stamp = self._node.get_clock().now().to_msg()
        msg.status = [DiagnosticStatus(
            level=bytes([status.level]), name=self.name, message=status.message, hardware_id=self.hardware_id,
            values=[KeyValue(key=str(k), value=format_value(v)) for k, v in status.values.items()])]
        self._pub.publish(msg)
        self.reports += 1
        # (one logging call per severity: rclpy fixes a call site's severity at its first call)
        if status.level != self._last_level and status.level == ERROR:
            self._node.get_logger().error(f'ERROR: {status.message}')
        elif status.level != self._last_level and status.level == WARN:
            self._node.get_logger().warning(f'WARN: {status.message}')
        elif status.level == OK and self._last_level in (WARN, ERROR):
            self._node.get_logger().info(f'OK again: {status.message}')
        self._last_level = status.level
        return status


def format_value(value) -> str:
    """A detail as text: floats with 6 significant digits, the rest as ``str``."""
    return f'{value:.6g}' if isinstance(value, float) else str(value)
