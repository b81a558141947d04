"""The faults campaign's report section from a synthetic run: the monitor's trend figure from the recording, the
replay of its alarms checked against the live monitor's, the table and the closing note."""
import json
import math

import numpy as np
import pytest

from mb_campaigns.procedures import faults as faults_procedure
from mb_campaigns.report.page import Page
from mb_recording.cdr import write_rig_event
from mb_recording.writer import McapRecordingWriter

rclpy_serialization = pytest.importorskip("rclpy.serialization")
mb_msgs = pytest.importorskip("mb_interfaces.msg")

FS, TACH_FS, SPEED, SECONDS, ONSET = 10_000.0, 1_000.0, 60.5, 4.0, 3.0
ALARM = 12  # RigEvent.ALARM


def block(sensor, fs, first, names, rows):
    msg = mb_msgs.SampleBlock()
    t = first / fs
    msg.header.stamp.sec, msg.header.stamp.nanosec = int(math.floor(t)), int(round((t - math.floor(t)) * 1e9))
    msg.sensor, msg.sample_rate_hz, msg.first_index = sensor, fs, int(first)
    msg.channel_names, msg.units = list(names), ["-"] * len(names)
    msg.samples_per_channel = int(rows.shape[1])
    msg.data = np.ascontiguousarray(rows, dtype=float).ravel().tolist()
    return rclpy_serialization.serialize_message(msg)


def run_folder(tmp_path, node_alarms):
    """A base accelerometer's 1X (0.1 m/s^2 0-pk, both axes) whose X channel loses 30 % of its gain at ONSET, the
    shaft angle, and the ALARM events ``node_alarms`` ((t, check)) as the live monitor would have published them."""
    t = np.arange(int(SECONDS * FS)) / FS
    accel = 0.1 * np.vstack([np.cos(2 * math.pi * SPEED * t), np.sin(2 * math.pi * SPEED * t)])
    accel += 1e-3 * np.random.default_rng(2).standard_normal(accel.shape)
    accel[0, t >= ONSET] *= 0.7
    tach_t = np.arange(int(SECONDS * TACH_FS)) / TACH_FS
    tach = np.vstack([np.full(tach_t.size, SPEED), 2 * math.pi * SPEED * tach_t, np.zeros(tach_t.size)])
    writer = McapRecordingWriter(tmp_path / "recording")
    writer.add_topic("/sensors/accelerometer", "mb_interfaces/msg/SampleBlock")
    writer.add_topic("/sensors/tachometer", "mb_interfaces/msg/SampleBlock")
    writer.add_topic("/rig/events", "mb_interfaces/msg/RigEvent")
    messages = [(i / FS, "/sensors/accelerometer", block("accelerometer", FS, i, "xy", accel[:, i:i + 500]))
                for i in range(0, t.size, 500)]
    messages += [(i / TACH_FS, "/sensors/tachometer", block("tachometer", TACH_FS, i, ("speed", "angle", "keyphasor"),
                                                            tach[:, i:i + 50])) for i in range(0, tach_t.size, 50)]
    messages += [(at, "/rig/events", write_rig_event(round(at * 1e9), ALARM, "/vibration_monitor",
                                                     f"alarm {check}: synthetic")) for at, check in node_alarms]
    for at, topic, data in sorted(messages, key=lambda m: m[0]):
        writer.write(topic, data, round(at * 1e9), round(at * 1e9))
    path = writer.close()[0]
    alarms = [{"t_s": at, "check": check, "category": "sensor" if check == "balance" else "vibration", "text": ""}
              for at, check in node_alarms]
    fault = {"name": "accelerometer gain change", "caught": True, "latency_s": 0.5, "expect": "sensor",
             "kind": "gain", "target": "accelerometer", "onset_s": ONSET, "end_s": SECONDS, "alarms": alarms,
             "checks_fired": sorted({a["check"] for a in alarms}), "caught_by": ["balance"], "status": "ok"}
    (tmp_path / "results.json").write_text(json.dumps({
        "campaign": "faults", "recording": str(path), "params": {"speed_hz": SPEED}, "results": {
            "faults": [fault], "false_alarms": 0, "false_alarm_events": [],
            "monitor": {"window_s": 0.5, "baseline_windows": 4},
            "accelerometer": {"location": "base", "mount_stiffness": 1.25e5, "mount_damping": 25.0}}}))
    return tmp_path


def test_faults_report_trend_figure_and_the_replayed_alarms(tmp_path):
    # windows of 0.5 s from 0: the first to hold the change ends at ONSET + 0.5 s, where X's 1X is 30 % down: the
    # 1X vector check (X moved by 0.03 m/s^2, over the 0.01 of 10 % of the baseline) and the axis balance fire
    page = Page(run_folder(tmp_path, [(ONSET + 0.5, "1X"), (ONSET + 0.5, "balance")]))
    faults_procedure.report(page)
    page.draw_figures()
    html = "\n".join(page.parts)
    assert [p.name for p in page.figures] == ["faults_monitor_trend.png"]
    assert page.figures[0].read_bytes().startswith(b"\x89PNG")
    assert "The replay of the recording raises the 2 alarms the live monitor raised" in html
    assert "79.6 Hz" in html  # the mount's resonance, sqrt(k / m) / 2 pi with the 0.5 kg base
    assert "<td>balance</td>" in html and "What the monitor misses" in html
    assert not page.notes


def test_faults_report_says_when_the_replay_differs_from_the_live_monitor(tmp_path, monkeypatch):
    monkeypatch.setattr(faults_procedure.figures, "monitor_trend_figure", lambda *args, **kwargs: None)  # not drawn
    page = Page(run_folder(tmp_path, [(ONSET + 0.5, "1X"), (2.5, "spikes")]))
    faults_procedure.report(page)
    page.draw_figures()
    assert any("differs from the live monitor" in n and "spikes" in n and "balance" in n for n in page.notes)
