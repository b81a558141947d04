"""Campaign report: reported values beside the dissertation's, and the HTML report built from a synthetic run.

The run folders are made here: a small MCAP bag of sample blocks with known content (a damped sinusoid after an
impulse, a whirling laser target) written with the rig's own recording writer, and a results.json.
"""
import json
import math
import re

import numpy as np
import pytest
from numpy.testing import assert_allclose

from mb_campaigns.report import build_report, reported_values
from mb_campaigns.report import figures as report_figures
from mb_campaigns.report import page as report_page
from mb_recording.writer import McapRecordingWriter
from mb_sim.params import PARAMS, default_params

rclpy_serialization = pytest.importorskip("rclpy.serialization")
mb_msgs = pytest.importorskip("mb_interfaces.msg")

SAMPLE_BLOCK = "mb_interfaces/msg/SampleBlock"
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def block_message(sensor, fs, first_index, names, rows):
    """A SampleBlock of ``rows`` (channels x samples) whose first sample is at index ``first_index``."""
    msg = mb_msgs.SampleBlock()
    t = first_index / fs
    msg.header.stamp.sec = int(math.floor(t))
    msg.header.stamp.nanosec = int(round((t - math.floor(t)) * 1e9))
    msg.sensor = sensor
    msg.sample_rate_hz = float(fs)
    msg.first_index = int(first_index)
    msg.channel_names = list(names)
    msg.units = ["m"] * len(names)
    msg.samples_per_channel = int(rows.shape[1])
    msg.data = np.ascontiguousarray(rows, dtype=float).ravel().tolist()
    return msg


def write_bag(folder, streams, block=500):
    """Write ``{topic: (fs, names, rows)}`` as blocks of ``block`` samples; returns the MCAP path."""
    writer = McapRecordingWriter(folder)
    for topic in streams:
        writer.add_topic(topic, SAMPLE_BLOCK)
    messages = []
    for topic, (fs, names, rows) in streams.items():
        for start in range(0, rows.shape[1], block):
            msg = block_message(topic.rsplit("/", 1)[-1], fs, start, names, rows[:, start:start + block])
            messages.append((start / fs, topic, msg))
    for t, topic, msg in sorted(messages, key=lambda m: m[0]):
        ns = int(round(t * 1e9))
        writer.write(topic, rclpy_serialization.serialize_message(msg), ns, ns)
    return writer.close()[0]


FS = 2000.0
ZETA, FN = 0.05, 20.0          # the decay inside the window
DISTRACTOR_HZ = 45.0           # a decay outside the window: a wrong window would find it
IMPULSE_S, WINDOW = 1.5, (1.45, 3.5)


def decay(t, t0, fn, zeta, amplitude):
    wn = 2 * math.pi * fn
    wd = wn * math.sqrt(1 - zeta**2)
    tau = np.clip(t - t0, 0.0, None)
    return np.where(t >= t0, amplitude * np.exp(-zeta * wn * tau) * np.sin(wd * tau), 0.0)


DAMPER_ZETA, DAMPER_FN = 0.12, 30.0   # the decay of the second run, recorded in its own bag at the same times


@pytest.fixture
def impulse_run(tmp_path):
    """Two runs as the campaign runner writes them: each its own bag, windows naming their run."""
    t = np.arange(int(4.0 * FS)) / FS
    rng = np.random.default_rng(0)
    x = decay(t, IMPULSE_S, FN, ZETA, 2.0) + decay(t, 0.2, DISTRACTOR_HZ, 0.02, 5.0) * (t < 1.2)
    x += 1e-4 * rng.standard_normal(t.size)
    bag = write_bag(tmp_path / "recording_wang2005",
                    {"/sensors/accelerometer": (FS, ["x", "y"], np.vstack([x, 0.5 * x]))})
    x2 = decay(t, IMPULSE_S, DAMPER_FN, DAMPER_ZETA, 2.0) + 1e-4 * rng.standard_normal(t.size)
    bag2 = write_bag(tmp_path / "recording_damper",
                     {"/sensors/accelerometer": (FS, ["x", "y"], np.vstack([x2, x2]))})
    case = {"label": "sliding pivot (mu = 0)", "preset": "wang2005", "mu": 0.0, "zeta": 0.0612, "fn_hz": 23.1,
            "fd_hz": 23.06, "delta": 0.385, "k_n_per_m": 1495.0, "c_ns_per_m": 1.26, "status": "ok",
            "linear": {"pivot": "sliding", "fn_hz": 23.8, "zeta": 0.064}, "impulse_time_s": IMPULSE_S}
    damper = {"label": "damper, sliding pivot (mu = 0)", "preset": "wang2005_damper", "mu": 0.0, "zeta": 0.02,
              "fn_hz": 21.0, "status": "ok", "linear": {"pivot": "sliding", "fn_hz": 21.5, "zeta": 0.015},
              "impulse_time_s": IMPULSE_S}
    results = {
        "campaign": "impulse", "preset": "wang2005", "presets": ["wang2005", "wang2005_damper"],
        "started": "2025-01-01T00:00:00", "wall_s": 1.0, "params": default_params(),
        "assumed": [name for name, spec in PARAMS.items() if spec.assumed],
        "results": {"damping": {"zeta": 0.0612, "fn_hz": 23.1, "k_n_per_m": 1495.0, "c_ns_per_m": 1.26,
                                "cases": [case, damper]}},
        "recording": str(bag), "recordings": [str(bag), str(bag2)], "dropped_samples": 0,
        "runs": [{"label": "wang2005", "preset": "wang2005", "recordings": [str(bag)]},
                 {"label": "wang2005_damper", "preset": "wang2005_damper", "recordings": [str(bag2)]}],
        "windows": [{"label": case["label"], "t_start_s": WINDOW[0], "t_end_s": WINDOW[1], "kind": "impulse",
                     "run": "wang2005"},
                    {"label": damper["label"], "t_start_s": WINDOW[0], "t_end_s": WINDOW[1], "kind": "impulse",
                     "run": "wang2005_damper"}],
    }
    (tmp_path / "results.json").write_text(json.dumps(results))
    return tmp_path


SPIN_HZ, R1, R2 = 50.0, 30e-6, 4e-6   # 1X circle radius and a 2X component [m, 0-pk]


@pytest.fixture
def runout_run(tmp_path):
    fs = 5000.0
    t = np.arange(int(2.0 * fs)) / fs
    theta = 2 * math.pi * SPIN_HZ * t
    x = R1 * np.cos(theta) + R2 * np.cos(2 * theta)
    y = R1 * np.sin(theta)
    bag = write_bag(tmp_path / "bag", {
        "/sensors/laser_displacement": (fs, ["x", "y"], np.vstack([x, y])),
        "/sensors/tachometer": (fs, ["speed", "angle"], np.vstack([np.full_like(t, SPIN_HZ), theta]))})
    params = default_params() | {"speed_hz": SPIN_HZ}
    results = {"campaign": "runout", "preset": "wang2005", "params": params, "assumed": [],
               "results": {"runout": {"rro_um": 85.0, "rro_x_um": 64.0, "rro_y_um": 60.0,
                                      "harmonics_um": {"1X": 30.0, "2X": 4.0, "3X": 0.0}}},
               "recording": str(bag), "dropped_samples": 0,
               "windows": [{"label": "steady state", "t_start_s": 1.0, "t_end_s": 2.0, "kind": "runout"}]}
    (tmp_path / "results.json").write_text(json.dumps(results))
    return tmp_path


def figure_names(html):
    return re.findall(r'<img src="figures/([^"]+)"', html)


def assert_pngs(run_dir, names):
    for name in names:
        path = run_dir / "figures" / name
        assert path.is_file(), name
        data = path.read_bytes()
        assert data.startswith(PNG_MAGIC) and len(data) > 1000, name


def test_impulse_report_figures_tables_and_peaks_from_the_window(impulse_run, monkeypatch):
    drawn = []
    original = report_figures.decay_figure

    def spy(result, path, **kwargs):
        drawn.append((result, kwargs))
        return original(result, path, **kwargs)

    monkeypatch.setattr(report_figures, "decay_figure", spy)
    monkeypatch.setattr(report_page, "PARALLEL_FIGURES", False)  # the spy sees every draw in this process
    path = build_report(impulse_run)
    html = path.read_text()
    names = figure_names(html)
    for expected in ("impulse_1_decay.png", "impulse_1_spectrum.png", "impulse_2_decay.png", "campbell.png",
                     "timeline_1.png", "timeline_2.png"):
        assert expected in names
    assert_pngs(impulse_run, names)

    # the decay drawn is the one inside the window (20 Hz, zeta 0.05), not the 45 Hz decay before it,
    # and the damper case is read from its own run's bag
    (result, kwargs), (damper, _) = drawn
    assert_allclose([damper.fn_hz, damper.zeta], [DAMPER_FN, DAMPER_ZETA], rtol=0.03)
    assert result.ok
    assert_allclose(result.fn_hz, FN, rtol=0.01)
    assert_allclose(result.zeta, ZETA, rtol=0.03)
    assert kwargs["t_offset_s"] == pytest.approx(WINDOW[0])
    assert result.peak_times_s.size >= 8
    # the marked peaks are peaks of the analytic decay: |x| there is close to its envelope
    envelope = 2.0 * np.exp(-ZETA * 2 * math.pi * FN * (result.peak_times_s + WINDOW[0] - IMPULSE_S))
    assert_allclose(np.abs(result.peak_values), envelope, rtol=0.05)
    assert "peaks used by the log decrement are marked" in html

    # reported values: the dissertation's numbers; assumed parameters flagged
    for number in ("23.5", "0.0655", "1548", "1305", "0.1401", "0.117", "21.75", "19", "214"):
        assert f">{number}<" in html
    for name, spec in PARAMS.items():
        if spec.assumed:
            assert re.search(rf'<tr class="assumed"><td>{re.escape(name)}</td>', html), name
    assert not re.search(r'<tr class="assumed"><td>m</td>', html)


def test_runout_report_and_missing_topic_note(runout_run):
    html = build_report(runout_run).read_text()
    names = figure_names(html)
    for expected in ("runout_time_orbit.png", "runout_trajectory.png", "runout_orders.png", "campbell.png"):
        assert expected in names
    assert_pngs(runout_run, names)
    assert ">56<" in html and ">60<" in html and "um pk-pk" in html
    assert "/sensors/accelerometer" not in html  # not needed by a runout report, so not asked for


def test_missing_recording_and_window_give_notes(tmp_path):
    results = {"campaign": "impulse", "params": default_params(),
               "results": {"damping": {"zeta": 0.06, "cases": [{"label": "no window"}]}},
               "recording": str(tmp_path / "absent.mcap")}
    (tmp_path / "results.json").write_text(json.dumps(results))
    html = build_report(tmp_path).read_text()
    assert "no decay window and no impulse time" in html
    assert "absent.mcap" in html and 'class="note"' in html
    assert "campbell.png" in figure_names(html)


def test_report_without_results_json(tmp_path):
    html = build_report(tmp_path).read_text()
    assert "results.json not readable" in html


def test_reported_values_pass_numbers_through_and_relative_difference():
    results = {
        "damping": {"zeta": 0.07, "fn_hz": 22.0, "k_n_per_m": 1400.0, "cases": [
            {"label": "free", "preset": "wang2005", "mu": 0.0, "zeta": 0.07, "fn_hz": 22.0},
            {"label": "damper", "preset": "wang2005_damper", "mu": 0.0, "zeta": 0.021, "fn_hz": 30.0,
             "linear": {"pivot": "sliding", "fn_hz": 29.0, "zeta": 0.015}}]},
        "run_up": {"peak_speed_rpm": 1400.0, "linear_critical_speeds_rpm": [1350.0, 3000.0]},
    }
    rows = {r["quantity"]: r for r in reported_values("impulse", results, default_params())}
    fn = rows["natural frequency (impulse test, sliding pivot)"]
    assert fn["rig"] == 22.0 and fn["dissertation"] == 23.5 and fn["unit"] == "Hz"
    assert_allclose(fn["relative_difference"], (22.0 - 23.5) / 23.5, rtol=1e-12)
    assert rows["damping ratio (impulse test, log decrement)"]["dissertation"] == 0.0655
    assert rows["radial stiffness of the rotor, k = m wn^2"]["dissertation"] == 1548.0
    measured = rows["damping ratio with the damping device, measured"]
    assert measured["rig"] == 0.021 and measured["dissertation"] == 0.1401
    computed = rows["damping ratio with the damping device, computed (eqs. 44-45)"]
    assert computed["rig"] == 0.015 and computed["dissertation"] == 0.1170 and "0.015" in computed["note"]
    assert rows["natural frequency with the damping device, measured"]["dissertation"] == 21.75
    assert rows["natural frequency with the damping device, computed (eqs. 44-45)"]["dissertation"] == 19.0
    ratio = rows["damping ratio with the device / without it"]
    assert_allclose(ratio["rig"], 100.0 * 0.021 / 0.07, rtol=1e-12)
    assert ratio["dissertation"] == 214.0 and ratio["unit"] == "%"
    assert rows["first critical speed (run-up 1X peak)"]["rig"] == 1400.0
    linear = rows["first critical speed (linear model)"]
    assert linear["rig"] == 1350.0 and linear["dissertation"] == 1305.0
    assert_allclose(linear["relative_difference"], 45.0 / 1305.0, rtol=1e-12)


def test_reported_values_sweeps_runout_and_friction():
    speed = reported_values("speed-sweep", {"runout": {"speeds_rpm": [3000.0, 4500.0], "rro_um": [70.0, 50.0]}},
                            {"U": 1e-6})
    by_name = {r["quantity"]: r for r in speed}
    assert [by_name[f"RRO at {s} rpm"]["dissertation"] for s in (3000, 4500, 6000)] == [64.0, 51.0, 47.0]
    assert by_name["RRO at 3000 rpm"]["rig"] == 70.0 and by_name["RRO at 3000 rpm"]["unit"] == "um pk-pk"
    assert_allclose(by_name["RRO at 4500 rpm"]["relative_difference"], (50.0 - 51.0) / 51.0, rtol=1e-12)
    assert by_name["RRO at 6000 rpm"]["rig"] is None and by_name["RRO at 6000 rpm"]["relative_difference"] is None

    points = [{"speed_rpm": 3000.0, "U_kg_m": u, "rro_um": r} for u, r in ((1e-6, 41.0), (2e-6, 80.0), (3e-6, 130.0))]
    unbalance = reported_values("unbalance-sweep", {"runout": {"points": points}}, {})
    assert [r["dissertation"] for r in unbalance if r["quantity"].startswith("RRO")] == [40.2, 87.4, 134.0]
    assert [r["rig"] for r in unbalance if r["quantity"].startswith("RRO")] == [41.0, 80.0, 130.0]

    runout = {r["dissertation"]: r for r in reported_values("runout", {"runout": {"rro_um": 58.0}},
                                                            {"speed_hz": 60.5})}
    assert runout[56.0]["rig"] == 58.0 and runout[60.0]["rig"] == 58.0 and runout[56.0]["unit"] == "um pk-pk"

    friction = reported_values("friction", {"friction": {"slope_nm_per_rpm": 5e-8, "intercept_nm": 1e-5}}, {})
    row = next(r for r in friction if r["unit"] == "N m")
    assert row["dissertation"] == 4.209e-4
    assert_allclose(row["rig"], 5e-8 * 3840.0 + 1e-5, rtol=1e-12)
    assert all(r["rig"] is None or math.isfinite(r["rig"]) for r in friction)


def test_bias_magnet_ratio_is_with_over_without():
    points = [{"label": "with", "rro_um": 45.0}, {"label": "without", "rro_um": 50.0}]
    (row,) = [r for r in reported_values("bias-magnet", {"runout": {"rro_um": 45.0, "points": points}}, {})
              if r["dissertation"] == 89.0 and "RRO" in r["note"]]
    assert_allclose(row["rig"], 90.0, rtol=1e-12)
    assert_allclose(row["relative_difference"], 1.0 / 89.0, rtol=1e-9)
    assert "pivot load" in row["note"]
    (missing,) = [r for r in reported_values("bias-magnet", {"runout": {"points": points[:1]}}, {})
                  if r["dissertation"] == 89.0 and "RRO" in r["note"]]
    assert missing["rig"] is None


def test_sweep_friction_and_run_up_reports(tmp_path):
    fs = 4000.0
    t = np.arange(int(2.0 * fs)) / fs
    speed_hz = np.where(t < 1.0, 50.0, 75.0)
    theta = 2 * math.pi * np.cumsum(speed_hz) / fs
    radius = np.where(t < 1.0, 30e-6, 20e-6)
    bag = write_bag(tmp_path / "sweep" / "bag", {
        "/sensors/laser_displacement": (fs, ["x", "y"], np.vstack([radius * np.cos(theta), radius * np.sin(theta)])),
        "/sensors/tachometer": (fs, ["speed", "angle"], np.vstack([speed_hz, theta]))})
    points = [{"speed_rpm": 3000.0, "rro_um": 84.9, "rro_x_um": 60.0, "rro_y_um": 60.0,
               "harmonics_um": {"1X": 30.0, "2X": 0.0, "3X": 0.0}, "t_start_s": 0.5, "t_end_s": 1.0},
              {"speed_rpm": 4500.0, "rro_um": 56.6, "rro_x_um": 40.0, "rro_y_um": 40.0,
               "harmonics_um": {"1X": 20.0, "2X": 0.0, "3X": 0.0}, "t_start_s": 1.5, "t_end_s": 2.0}]
    sweep = {"campaign": "speed-sweep", "params": default_params(), "recording": str(bag),
             "results": {"runout": {"speeds_rpm": [3000.0, 4500.0], "rro_um": [84.9, 56.6], "points": points}}}
    (tmp_path / "sweep" / "results.json").write_text(json.dumps(sweep))
    html = build_report(tmp_path / "sweep").read_text()
    names = figure_names(html)
    for expected in ("sweep_rro.png", "point_1_time_orbit.png", "point_1_trajectory.png", "point_1_orders.png",
                     "point_2_orders.png", "campbell.png"):
        assert expected in names
    assert_pngs(tmp_path / "sweep", names)
    assert ">64<" in html and ">51<" in html and ">47<" in html

    friction = {"campaign": "friction", "params": default_params(),
                "results": {"friction": {"speeds_rpm": [1000.0, 2000.0, 3000.0], "torques_nm": [1e-5, 2e-5, 3e-5],
                                         "slope_nm_per_rpm": 1e-8, "intercept_nm": 0.0}}}
    (tmp_path / "friction").mkdir()
    (tmp_path / "friction" / "results.json").write_text(json.dumps(friction))
    html = build_report(tmp_path / "friction").read_text()
    assert "friction.png" in figure_names(html) and ">0.0004209<" in html
    assert "names no recording" in html

    run_up = {"campaign": "run-up", "params": default_params(),
              "results": {"run_up": {"speeds_rpm": [500.0, 1000.0, 1400.0, 2000.0],
                                     "amplitude_1x_um": [5.0, 20.0, 80.0, 30.0], "peak_speed_rpm": 1400.0,
                                     "linear_critical_speeds_rpm": [1384.0]}}}
    (tmp_path / "run_up").mkdir()
    (tmp_path / "run_up" / "results.json").write_text(json.dumps(run_up))
    html = build_report(tmp_path / "run_up").read_text()
    assert {"run_up_1x.png", "campbell.png"} <= set(figure_names(html)) and ">1305<" in html


def test_recording_streams_follow_stamps_across_a_reset_and_count_a_gap(tmp_path):
    from mb_campaigns.report.records import load_recording

    fs = 100.0
    writer = McapRecordingWriter(tmp_path / "bag")
    writer.add_topic("/sensors/laser_displacement", SAMPLE_BLOCK)
    # blocks of 10 samples: indices 0, 10, (20 lost), 30; then a reset at 5.0 s restarts the index at 0
    pieces = [(0, 0.0), (10, 0.1), (30, 0.3), (0, 5.0), (10, 5.1)]
    for first, stamp in pieces:
        rows = np.vstack([stamp + np.arange(10) / fs, np.zeros(10)])
        msg = block_message("laser_displacement", fs, first, ["x", "y"], rows)
        msg.header.stamp.sec, msg.header.stamp.nanosec = int(stamp), int(round((stamp % 1) * 1e9))
        ns = int(round(stamp * 1e9))
        writer.write("/sensors/laser_displacement", rclpy_serialization.serialize_message(msg), ns, ns)
    path = writer.close()[0]
    stream = load_recording(path).streams["/sensors/laser_displacement"]
    assert stream.dropped_samples == 10
    x = stream.channels["x"]
    finite = np.isfinite(x)
    assert np.isnan(x[20:30]).all() and finite.sum() == 50
    # each sample's value is its own simulated time, so the time axis is right where the two agree
    assert_allclose(stream.times_s[finite], x[finite], atol=1e-9)
    times, channels = stream.window(5.0, 5.2)
    assert_allclose(times, 5.0 + np.arange(20) / fs, atol=1e-9)


def whirl_bag(folder, speed_hz, streams=None, fs=5000.0, duration_s=2.0):
    """A laser target whirling at ``speed_hz`` (30 um 1X) with its tachometer, and any further ``streams``."""
    t = np.arange(int(duration_s * fs)) / fs
    theta = 2 * math.pi * speed_hz * t
    return write_bag(folder, {
        "/sensors/laser_displacement": (fs, ["x", "y"], np.vstack([R1 * np.cos(theta), R1 * np.sin(theta)])),
        "/sensors/tachometer": (fs, ["speed", "angle"], np.vstack([np.full_like(t, speed_hz), theta])),
        **(streams or {})})


def runout_point(label, speed_hz, rro_um, harmonics, t_start_s=1.0, t_end_s=2.0):
    return {"label": label, "speed_rpm": 60.0 * speed_hz, "U_kg_m": 1e-6, "rro_um": rro_um, "rro_x_um": rro_um / 1.41,
            "rro_y_um": rro_um / 1.41, "harmonics_um": harmonics, "harmonics_x_um": harmonics,
            "t_start_s": t_start_s, "t_end_s": t_end_s}


@pytest.mark.parametrize("load_cell_hz, resolved", [(5000.0, True), (500.0, False)])
def test_fan_report_reads_6x_from_the_load_cell_where_its_rate_reaches_it(tmp_path, load_cell_hz, resolved):
    speed_hz, ripple_n, mean_n = 50.0, 2e-3, 0.05   # 6X at 300 Hz: above the Nyquist frequency of a 500 Hz load cell
    t = np.arange(int(2.0 * load_cell_hz)) / load_cell_hz
    force = mean_n + ripple_n * np.cos(6 * 2 * math.pi * speed_hz * t)
    if load_cell_hz < 2 * 6 * speed_hz:
        force = np.full_like(t, mean_n)   # what an anti-alias filter leaves of a line above the Nyquist frequency
    bag = whirl_bag(tmp_path / "bag", speed_hz, {"/sensors/load_cell": (load_cell_hz, ["axial_force"], force[None])})
    point = runout_point("rated", speed_hz, 60.0, {"1X": 30.0, "2X": 0.01, "3X": 0.01})
    results = {"campaign": "fan", "params": default_params() | {"speed_hz": speed_hz, "axial_6x": ripple_n},
               "results": {"runout": point}, "recording": str(bag)}
    (tmp_path / "results.json").write_text(json.dumps(results))
    html = build_report(tmp_path).read_text()
    assert '<h2 id="fan">' in html and "not one the report knows" not in html
    names = figure_names(html)
    assert {"fan_axial_force.png", "runout_orders.png"} <= set(names)
    assert_pngs(tmp_path, names)
    measured = re.search(r"<td>6X at 300 Hz, load cell \(0-pk\)</td><td class=\"num\">([^<]+)</td>", html)
    if resolved:
        assert_allclose(float(measured.group(1)), ripple_n, rtol=0.02)
    else:
        assert measured is None and "above its Nyquist frequency 250 Hz" in html
        alias = re.search(r"<td>6X alias at 200 Hz, load cell [^<]*</td><td class=\"num\">([^<]+)</td>", html)
        assert float(alias.group(1)) < 0.01 * ripple_n   # the filtered line leaves nothing at its alias
    assert f">{mean_n:.4g}<" in html   # the mean axial force of the window


def test_bias_magnet_and_umf_reports_have_their_own_sections(tmp_path):
    bag = whirl_bag(tmp_path / "bias" / "bag", 62.0, duration_s=3.0)
    with_magnet = runout_point("with", 62.0, 50.0, {"1X": 25.0, "2X": 0.01, "3X": 0.01}, 1.0, 2.0)
    without = runout_point("without", 62.0, 55.0, {"1X": 27.5, "2X": 0.01, "3X": 0.01}, 2.0, 3.0)
    bias = {"campaign": "bias-magnet", "params": default_params() | {"speed_hz": 62.0}, "recording": str(bag),
            "results": {"runout": {**with_magnet, "points": [with_magnet, without]}}}
    (tmp_path / "bias" / "results.json").write_text(json.dumps(bias))
    html = build_report(tmp_path / "bias").read_text()
    names = figure_names(html)
    assert '<h2 id="bias-magnet">' in html and {"bias_magnet_runout.png", "runout_2_orders.png"} <= set(names)
    assert_pngs(tmp_path / "bias", names)
    assert ">90.91<" in html and ">89<" in html   # 100 x 50 / 55 beside the dissertation's 89 %

    bag = whirl_bag(tmp_path / "umf" / "bag", 60.5)
    point = runout_point("umf", 60.5, 60.0, {"1X": 20.0, "2X": 1.1, "3X": 0.9})
    umf = {"campaign": "umf-4x4", "params": default_params(), "recording": str(bag),
           "results": {"runout": point, "umf_model": {"harmonics_x_um": {"1X": 20.0, "2X": 1.0, "3X": 1.0}}}}
    (tmp_path / "umf" / "results.json").write_text(json.dumps(umf))
    html = build_report(tmp_path / "umf").read_text()
    names = figure_names(html)
    assert '<h2 id="umf-4x4">' in html and "umf_orders.png" in names
    assert_pngs(tmp_path / "umf", names)
    assert re.search(r"<td>2X</td><td class=\"num\">1.1</td><td class=\"num\">1</td><td class=\"num\">10</td>", html)


def test_draw_all_draws_in_two_processes_in_order_with_each_failure(tmp_path):
    import os

    from mb_campaigns.report.page import draw_all
    parent = os.getpid()

    def draw(path):
        path.write_text(str(os.getpid()))

    def broken(path):
        raise ValueError(f'no {path.stem}')
    jobs = [(tmp_path / f'f{i}.png', broken if i in (2, 3) else draw) for i in range(6)]
    errors = draw_all(jobs)
    assert errors == [None, None, 'ValueError: no f2', 'ValueError: no f3', None, None]
    writers = {int((tmp_path / f'f{i}.png').read_text()) for i in (0, 1, 4, 5)}
    # every other figure in a child, where the machine has a second core (and no other thread runs here)
    from mb_campaigns import forked
    assert parent in writers and len(writers) == (2 if (os.cpu_count() or 1) >= 2 and forked.available() else 1)

    # a child that dies: its figures are drawn here, none lost
    def dies_in_the_child(path):
        if os.getpid() != parent:
            os._exit(3)
        draw(path)
    errors = draw_all([(tmp_path / f'g{i}.png', dies_in_the_child) for i in range(3)])
    assert errors == [None] * 3
    assert {(tmp_path / f'g{i}.png').read_text() for i in range(3)} == {str(parent)}


def test_draw_all_draws_here_while_another_thread_runs(tmp_path):
    # a fork beside a running thread (the action server's executor) could copy a lock held by it: no fork then
    import os
    import threading

    from mb_campaigns.report.page import draw_all
    release = threading.Event()
    thread = threading.Thread(target=release.wait, args=(60.0,))
    thread.start()
    try:
        errors = draw_all([(tmp_path / f'f{i}.png', lambda p: p.write_text(str(os.getpid()))) for i in range(4)])
    finally:
        release.set()
        thread.join()
    assert errors == [None] * 4
    assert {(tmp_path / f'f{i}.png').read_text() for i in range(4)} == {str(os.getpid())}
