"""The ``vibration_monitor`` node: a thin ROS 2 adapter around :mod:`mb_analysis.vibration_monitor`.

It reads the base accelerometer (``/sensors/accelerometer``, channels ``x``, ``y``; the instrument at location
``base``) and the shaft angle of ``/sensors/tachometer``, cuts them into windows of ``window_s`` by the sample
times (never by the arrival of messages), and runs the monitor's checks on each. An alarm going on is a
``RigEvent.ALARM`` on ``/rig/events`` (keys ``check``, ``category`` = vibration or sensor, ``zone``), going off an
``ALARM_CLEARED``; the state of every check is on ``/diagnostics`` (an alarm of the vibration figures is an
ERROR in zone D and a WARN otherwise, a sensor alarm a WARN). The baseline of the 1X vector and the bands is
learned over the first ``baseline_windows`` windows after the start, a ``~/relearn`` (std_srvs/Trigger) or a
change of ``speed_hz``. Progress on ``/rig/progress`` after each block, for the simulation's pacing.

    python -m mb_analysis.monitor_node --ros-args -p use_sim_time:=true
"""

from __future__ import annotations

import sys

import numpy as np
from mb_interfaces.msg import RigEvent, SampleBlock
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from std_srvs.srv import Trigger

from mb_analysis.nodes import InputStream
from mb_analysis.vibration_monitor import MonitorSettings, MonitorSettingsError, VibrationMonitor
from mb_rig_common import topics
from mb_rig_common.diagnostics import Health, Status
from mb_rig_common.events import event_detail
from mb_rig_common.progress import ProgressReporter
from mb_rig_common.qos import BLOCK_QOS, EVENT_QOS, QUIET_PUBLISHER, QUIET_SUBSCRIPTION
from mb_rig_common.ros_params import descriptor
from mb_rig_common.spin import init, start_and_spin
from mb_rig_common.stamps import set_stamp_s, stamp_s

_DEFAULTS = MonitorSettings()
#: (name, default, description, low, high) of the monitor's limits, one ROS parameter each
_LIMITS = (
    ("window_s", _DEFAULTS.window_s, "length of one analysis window [s]", 0.05, 60.0),
    ("zone_ab", _DEFAULTS.zone_limits[0], "ISO 20816-1 boundary of zones A and B, velocity [m/s RMS] (default: the "
     "standard's annex, small machines)", 1e-6, 1.0),
    ("zone_bc", _DEFAULTS.zone_limits[1], "boundary of zones B and C [m/s RMS]", 1e-6, 1.0),
    ("zone_cd", _DEFAULTS.zone_limits[2], "boundary of zones C and D [m/s RMS]", 1e-6, 1.0),
    ("vector_sigma", _DEFAULTS.vector_sigma, "1X alarm: radius of the acceptance region in scatters of the "
     "baseline's 1X vector (RMS distance of the baseline windows' vectors from their mean) [-]", 1.0, 1e3),
    ("vector_change_limit", _DEFAULTS.vector_change_limit, "1X alarm: smallest radius of the acceptance region "
     "as a fraction of the baseline 1X amplitude [-]", 1e-3, 100.0),
    ("vector_change_floor", _DEFAULTS.vector_change_floor, "1X alarm: smallest radius of the acceptance region "
     "[m/s^2 0-pk]", 1e-9, 1e3),
    ("balance_sigma", _DEFAULTS.balance_sigma, "balance alarm (sensor): limit in standard deviations of the "
     "baseline's log X/Y 1X ratio [-]", 1.0, 1e3),
    ("balance_limit", _DEFAULTS.balance_limit, "balance alarm (sensor): smallest change of the X/Y 1X ratio "
     "over the baseline's, relative [-]", 1e-3, 10.0),
    ("orbit_sigma", _DEFAULTS.orbit_sigma, "orbit alarm (vibration): limit in scatters of the baseline's Y-to-X "
     "1X phase [-]", 1.0, 1e3),
    ("orbit_limit_deg", _DEFAULTS.orbit_limit_deg, "orbit alarm (vibration): smallest change of the Y-to-X 1X "
     "phase [deg]", 1e-3, 180.0),
    ("band_ratio_limit", _DEFAULTS.band_ratio_limit, "band alarm: RMS over the baseline's [-]", 1.0, 1e3),
    ("band_floor", _DEFAULTS.band_floor, "band alarm: smallest RMS [m/s^2 RMS]", 1e-9, 1e3),
    ("mains_ratio_db", _DEFAULTS.mains_ratio_db, "mains alarm: line over the spectrum around it [dB]", 1.0, 200.0),
    ("mains_floor", _DEFAULTS.mains_floor, "mains alarm: smallest line [m/s^2 0-pk]", 1e-9, 1e3),
    ("spike_sigma", _DEFAULTS.spike_sigma, "spike alarm: robust standard deviations [-]", 2.0, 1e3),
    ("bias_limit", _DEFAULTS.bias_limit, "bias alarm: mean away from the baseline's [m/s^2]", 1e-9, 1e3),
)
_COUNTS = (
    ("baseline_windows", _DEFAULTS.baseline_windows, "windows the baseline is learned over [-]", 1, 10000),
    ("stuck_samples", _DEFAULTS.stuck_samples, "stuck alarm: longest run of identical samples [-]", 2, 10 ** 7),
    ("saturation_run", _DEFAULTS.saturation_run, "saturation: samples held at the extreme in one run [-]", 2, 10 ** 6),
    ("saturation_runs", _DEFAULTS.saturation_runs, "saturation alarm: such runs in a window [-]", 1, 10 ** 6),
)


class VibrationMonitorNode(Node):
    """The monitor on the graph (see the module docstring)."""

    def __init__(self, **kwargs):
        super().__init__("vibration_monitor", **kwargs)
        self.declare_parameter("accelerometer_topic", topics.sensor("accelerometer"),
                               descriptor("base accelerometer (SampleBlock, channels x, y in m/s^2) [-]"))
        self.declare_parameter("tachometer_topic", topics.sensor("tachometer"),
                               descriptor("shaft angle (SampleBlock, channel angle in rad) [-]"))
        self.declare_parameter("alarm_zone", _DEFAULTS.alarm_zone,
                               descriptor("lowest ISO 20816-1 zone that is an alarm, one of B, C, D [-]"))
        for name, default, text, low, high in _LIMITS:
            self.declare_parameter(name, float(default), descriptor(text, float(low), float(high),
                                                                    dynamic_typing=True))
        for name, default, text, low, high in _COUNTS:
            self.declare_parameter(name, int(default), descriptor(text, int(low), int(high)))
        self.settings = self._settings()  # MonitorSettingsError: the caller exits with status 2
        self.monitor = VibrationMonitor(self.settings)
        window = self.settings.window_s
        self.accel = InputStream(self.get_parameter("accelerometer_topic").value, ("x", "y"), 3.0 * window + 1.0)
        self.tach = InputStream(self.get_parameter("tachometer_topic").value, ("angle",), 3.0 * window + 1.0)
        self.next_start: float | None = None
        self.lost = 0
        self.blocks = 0
        self.alarms_raised = 0
        self.events = self.create_publisher(RigEvent, topics.EVENTS, EVENT_QOS, event_callbacks=QUIET_PUBLISHER)
        self.progress = ProgressReporter(self)
        self.create_subscription(RigEvent, topics.EVENTS, self._on_event, EVENT_QOS, event_callbacks=QUIET_SUBSCRIPTION)
        for stream in (self.accel, self.tach):
            self.progress.watch(self.create_subscription(
                SampleBlock, stream.topic, lambda msg, s=stream: self._on_block(s, msg), BLOCK_QOS,
                event_callbacks=QUIET_SUBSCRIPTION))
        self.create_service(Trigger, "~/relearn", self._on_relearn)
        self.health = Health(self, "vibration monitor", self._health_status)

    def _settings(self) -> MonitorSettings:
        p = {name: self.get_parameter(name).value for name, *_ in _LIMITS + _COUNTS}
        settings = MonitorSettings(
            window_s=float(p["window_s"]), zone_limits=(p["zone_ab"], p["zone_bc"], p["zone_cd"]),
            alarm_zone=str(self.get_parameter("alarm_zone").value),
            **{k: p[k] for k in ("vector_sigma", "vector_change_limit", "vector_change_floor", "balance_sigma",
                                 "balance_limit", "orbit_sigma", "orbit_limit_deg", "band_ratio_limit",
                                 "band_floor", "mains_ratio_db", "mains_floor", "spike_sigma", "bias_limit")},
            **{k: int(p[k]) for k, *_ in _COUNTS})
        settings.validate()
        return settings

    # --- inputs -------------------------------------------------------------------------------------------
    def _on_block(self, stream: InputStream, block: SampleBlock) -> None:
        try:
            lost = stream.add(block)
        except ValueError as error:
            self.get_logger().error(f"block ignored: {error}", throttle_duration_sec=5.0)
            lost = 0
        if stream is self.accel:
            self.lost += lost
        self.blocks += 1
        if self.next_start is None and self.accel.start_s is not None:
            self.next_start = self.accel.start_s
        self._analyse_due()
        ends = [s.end_s for s in (self.accel, self.tach) if s.end_s is not None]
        if ends:
            self.progress.update(round(min(ends) * 1e9), self.blocks, self.accel.dropped_samples)

    def _analyse_due(self) -> None:
        window = self.settings.window_s
        while (self.next_start is not None and self.accel.end_s is not None and self.tach.end_s is not None
               and min(self.accel.end_s, self.tach.end_s) >= self.next_start + window - 1e-9):
            t0, t1 = self.next_start, self.next_start + window
            self.next_start = t1
            times, a = self.accel.window(t0, t1)
            if times.size < 16:
                continue
            data = np.vstack([a["x"], a["y"]])
            gaps = int(np.isnan(data[0]).sum()) + self.lost
            self.lost = 0
            tach_t, tach_c = self.tach.window(t0 - 1.0, t1 + 1.0)
            good = np.isfinite(tach_c["angle"])
            angle = np.interp(times, tach_t[good], tach_c["angle"][good]) if good.sum() >= 2 else None
            self._report(*self.monitor.update(data, angle, self.accel.rate, t1, gaps))

    def _report(self, result, raised, cleared) -> None:
        for check in raised:
            self.alarms_raised += 1
            self._event(RigEvent.ALARM, f"alarm {check.name}: {check.text}", result.t_end_s, check, result.zone)
            self.get_logger().warning(f"{result.t_end_s:.3f} s: alarm {check.name}: {check.text}")
        for check in cleared:
            self._event(RigEvent.ALARM_CLEARED, f"alarm {check.name} cleared", result.t_end_s, check, result.zone)

    def _event(self, kind: int, text: str, t: float, check, zone: str) -> None:
        msg = RigEvent()
        set_stamp_s(msg.header.stamp, t)
        msg.type, msg.source, msg.description = kind, self.get_fully_qualified_name(), text
        value = float(check.value)
        msg.value, msg.value_unit = (value, check.unit) if np.isfinite(value) else (0.0, "")
        details = {"check": check.name, "category": check.category, "zone": zone,
                   "limit": f"{check.limit:.6g}", "text": check.text}
        msg.keys, msg.values = list(details), list(details.values())
        self.events.publish(msg)

    def _on_event(self, event: RigEvent) -> None:
        self.progress.follow(event)
        if event.type == RigEvent.PARAMETER_CHANGED and event_detail(event, "parameter") == "speed_hz":
            self.monitor.relearn()
            self.next_start = max(self.next_start or 0.0, stamp_s(event.header.stamp))

    def _on_relearn(self, request, response):
        self.monitor.relearn()
        response.success, response.message = True, "the baseline is learned again from the next windows"
        return response

    def _health_status(self) -> Status:
        last = self.monitor.results[-1] if self.monitor.results else None
        values = {"windows": len(self.monitor.results), "alarms_raised": self.alarms_raised,
                  "baseline": "learned" if self.monitor.baseline is not None else "learning"}
        if last is None:
            return Status.ok("no window yet", **values)
        values.update(zone=last.zone, velocity_rms_m_per_s=float(last.velocity_rms.max()),
                      amplitude_1x_m_per_s2=float(np.abs(last.vector_1x).max()))
        status = Status.ok(f"zone {last.zone}, no alarm", **values)
        for check in self.monitor.active.values():
            alarm = Status.error if check.name == "velocity" and last.zone == "D" else Status.warn
            status = status.worst(alarm(f"{check.category} alarm {check.name}: {check.text}", **values))
        return status


def main(args: list[str] | None = None) -> int:
    """``ros2 run mb_analysis vibration_monitor [--ros-args ...]``."""
    init(sys.argv if args is None else args)
    return start_and_spin([VibrationMonitorNode], (MonitorSettingsError, InvalidParameterValueException,
                                                   InvalidParameterTypeException), "vibration_monitor")


if __name__ == "__main__":
    sys.exit(main())
