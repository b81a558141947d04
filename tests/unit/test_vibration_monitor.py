"""The vibration monitor's figures against signals with known answers, and its silence on the healthy rig."""
import math

import numpy as np
import pytest
from scipy import signal

from mb_analysis.vibration_monitor import (
    CheckStatus,
    MonitorSettings,
    MonitorSettingsError,
    VibrationMonitor,
    analyse_window,
    replay,
    velocity_rms,
    windows_of,
    zone_of,
)

FS = 10_000.0
SPEED = 60.5


def shaft(seconds, t0=0.0):
    t = t0 + np.arange(int(seconds * FS)) / FS
    return t, 2 * math.pi * SPEED * t


def tone(t, amplitude, f, phase=0.0):
    return amplitude * np.cos(2 * math.pi * f * t + phase)


def test_velocity_rms_of_a_tone_and_its_zone():
    t, _ = shaft(1.0)
    for f, v_rms in ((80.0, 0.5e-3), (315.3, 1.2e-3), (40.0, 3.0e-3), (500.0, 6.0e-3)):
        a = tone(t, v_rms * math.sqrt(2) * 2 * math.pi * f, f)  # the acceleration of that velocity
        assert velocity_rms(a, FS)[0] == pytest.approx(v_rms, rel=0.01)
    # outside 10-1000 Hz a tone hardly counts: 2 Hz and 2 kHz of the same velocity read under 3 % of it
    for f in (2.0, 2000.0):
        a = tone(t, 1e-3 * math.sqrt(2) * 2 * math.pi * f, f)
        assert velocity_rms(a, FS)[0] < 0.03e-3
    limits = (0.71e-3, 1.8e-3, 4.5e-3)
    assert [zone_of(v, limits) for v in (0.5e-3, 1.2e-3, 3.0e-3, 6.0e-3)] == ["A", "B", "C", "D"]


def test_zone_c_is_an_alarm_and_b_is_not():
    t, theta = shaft(0.5)
    settings = MonitorSettings()
    for v, alarm in ((1.2e-3, False), (3.0e-3, True)):
        a = tone(t, v * math.sqrt(2) * 2 * math.pi * 120.0, 120.0)
        r = analyse_window(np.vstack([a, 0 * a]), theta, FS, t[-1], settings)
        assert r.check("velocity").alarm is alarm, r.check("velocity").text


def test_1x_vector_amplitude_and_phase():
    t, theta = shaft(0.5)
    rng = np.random.default_rng(1)
    x = tone(t, 0.05, SPEED, 0.7) + 0.002 * rng.standard_normal(t.size)
    y = tone(t, 0.03, SPEED, -1.2) + 0.002 * rng.standard_normal(t.size)
    r = analyse_window(np.vstack([x, y]), theta, FS, t[-1], MonitorSettings())
    assert abs(r.vector_1x[0]) == pytest.approx(0.05, rel=0.01)
    assert abs(r.vector_1x[1]) == pytest.approx(0.03, rel=0.01)
    assert np.angle(r.vector_1x[0]) == pytest.approx(0.7, abs=0.02)
    assert np.angle(r.vector_1x[1]) == pytest.approx(-1.2, abs=0.02)
    assert r.speed_hz == pytest.approx(SPEED, rel=1e-6)


def test_1x_change_is_the_length_of_the_change_vector():
    """A change of phase alone, at the same level, is caught; its figure is |V - V0|."""
    monitor = VibrationMonitor(MonitorSettings(baseline_windows=3))
    rng = np.random.default_rng(2)
    v0 = 0.05
    t_end = 0.0
    for k in range(3):
        t, theta = shaft(0.5, 0.5 * k)
        a = np.vstack([tone(t, v0, SPEED), tone(t, v0, SPEED, -math.pi / 2)]) + 1e-3 * rng.standard_normal((2, t.size))
        monitor.update(a, theta, FS, t[-1])
        t_end = t[-1]
    assert monitor.baseline is not None
    # the same level, the phase moved by 40 degrees: |V - V0| = 2 v0 sin(20 deg) = 0.0342 m/s^2
    t, theta = shaft(0.5, t_end)
    moved = np.vstack([tone(t, v0, SPEED, math.radians(40)), tone(t, v0, SPEED, math.radians(40) - math.pi / 2)])
    result, raised, _ = monitor.update(moved, theta, FS, t[-1])
    check = result.check("1X")
    assert check.value == pytest.approx(2 * v0 * math.sin(math.radians(20)), rel=0.02)
    assert check.alarm and "1X" in [c.name for c in raised]
    assert result.zone == "A"  # the level alone says nothing
    # a change of 6 % of the level stays inside the acceptance region (10 % of the baseline amplitude here: the
    # scatter of this quiet baseline is far smaller)
    t, theta = shaft(0.5, t[-1])
    small = np.vstack([tone(t, 1.06 * v0, SPEED), tone(t, 1.06 * v0, SPEED, -math.pi / 2)])
    result, _, cleared = monitor.update(small, theta, FS, t[-1])
    assert result.check("1X").value == pytest.approx(0.06 * v0, rel=0.05)
    assert result.check("1X").limit == pytest.approx(0.1 * v0, rel=0.01)
    assert not result.check("1X").alarm and "1X" in [c.name for c in cleared]


def test_1x_acceptance_region_is_k_sigma_of_the_baseline_scatter():
    """With white noise of sigma s on n samples, a window's 1X vector scatters by 2 s / sqrt(n) RMS (each of its two
    least-squares components by s sqrt(2 / n)); the region's radius is vector_sigma times the scatter learned."""
    s, v0, windows = 0.1, 0.05, 40
    monitor = VibrationMonitor(MonitorSettings(baseline_windows=windows))
    rng = np.random.default_rng(4)
    t_end = 0.0
    for k in range(windows):
        t, theta = shaft(0.5, 0.5 * k)
        monitor.update(np.vstack([tone(t, v0, SPEED), tone(t, v0, SPEED, -math.pi / 2)])
                       + s * rng.standard_normal((2, t.size)), theta, FS, t[-1])
        t_end = t[-1]
    expected = 2 * s / math.sqrt(t.size)
    # the larger of two axes' estimates from 40 windows (78 degrees of freedom each): within 20 %
    assert monitor.baseline["vector_scatter"] == pytest.approx(expected, rel=0.2)
    radius = 6.0 * monitor.baseline["vector_scatter"]
    assert radius > 0.1 * v0  # the scatter sets the region here, not the 10 % floor
    for step, alarm in ((0.5 * radius, False), (1.6 * radius, True)):
        t, theta = shaft(0.5, t_end)
        moved = np.vstack([tone(t, v0 + step, SPEED), tone(t, v0, SPEED, -math.pi / 2)])  # noise-free: no scatter
        check = monitor.update(moved, theta, FS, t[-1])[0].check("1X")
        assert check.limit == pytest.approx(radius, rel=1e-9)
        assert check.value == pytest.approx(step, rel=0.02) and check.alarm is alarm


def test_axis_balance_tells_a_one_channel_gain_from_a_machine_change():
    """A gain change of X alone moves the X/Y 1X ratio by the change (a sensor alarm); a change of the machine alike
    in X and Y (here the 1X of both doubled and turned) leaves it, and so does a gain change of both channels."""
    monitor = VibrationMonitor(MonitorSettings(baseline_windows=3))
    t, theta, a = healthy_window()
    for _ in range(3):
        monitor.update(a, theta, FS, t[-1])
    assert monitor.baseline["balance"] == pytest.approx(1.0, abs=0.01)
    for name, changed, balance_alarm in (
            ("X gain -30 %", a * np.array([[0.7], [1.0]]), True),
            ("X gain +4 %", a * np.array([[1.04], [1.0]]), False),  # inside the 5 % floor
            ("both gains -30 %", 0.7 * a, False),
            ("machine", np.vstack([tone(t, 0.1, SPEED, 0.8), tone(t, 0.1, SPEED, 0.8 - math.pi / 2)]), False)):
        monitor.relearn()
        for _ in range(3):
            monitor.update(a, theta, FS, t[-1])
        result, raised, _ = monitor.update(changed, theta, FS, t[-1])
        balance = result.check("balance")
        expected = np.abs(result.vector_1x[0] / result.vector_1x[1]) / monitor.baseline["balance"]
        assert balance.value == pytest.approx(expected, rel=1e-9), name
        assert balance.alarm is balance_alarm and balance.category == "sensor", (name, balance.text)
    assert balance.value == pytest.approx(1.0, abs=0.01)  # the machine's change


def test_orbit_phase_tells_a_one_plane_change_of_the_machine_from_a_one_channel_gain():
    """The Y 1X turned by 4 degrees against X (a bearing plane soft along one axis) is an orbit alarm (vibration);
    a gain change of X alone leaves the relative phase as it was (a balance alarm only); a change of the machine
    alike in X and Y leaves both. The turn read is the one put in, within the noise's 0.1 degree."""
    monitor = VibrationMonitor(MonitorSettings(baseline_windows=3))
    t, theta, a = healthy_window()
    for _ in range(3):
        monitor.update(a, theta, FS, t[-1])
    assert math.degrees(monitor.baseline["orbit_phase"]) == pytest.approx(-90.0, abs=0.2)
    for name, changed, turn, orbit_alarm, balance_alarm in (
            ("Y turned 4 deg", np.vstack([a[0], tone(t, 0.05, SPEED, -math.pi / 2 + math.radians(4.0))]), 4.0,
             True, False),
            ("Y turned 1 deg", np.vstack([a[0], tone(t, 0.05, SPEED, -math.pi / 2 + math.radians(1.0))]), 1.0,
             False, False),  # inside the 1.5 degree floor
            ("X gain -30 %", a * np.array([[0.7], [1.0]]), 0.0, False, True),
            ("machine", np.vstack([tone(t, 0.1, SPEED, 0.8), tone(t, 0.1, SPEED, 0.8 - math.pi / 2)]), 0.0,
             False, False)):
        monitor.relearn()
        for _ in range(3):
            monitor.update(a, theta, FS, t[-1])
        result, _, _ = monitor.update(changed, theta, FS, t[-1])
        orbit, balance = result.check("orbit"), result.check("balance")
        assert orbit.value == pytest.approx(turn, abs=0.1), (name, orbit.text)
        assert orbit.alarm is orbit_alarm and orbit.category == "vibration", (name, orbit.text)
        assert balance.alarm is balance_alarm, (name, balance.text)


def test_mains_is_a_line_at_its_frequency_not_a_mode_ringing_near_it():
    """The rotor's forward conical whirl (101.5 Hz, zeta 0.0065 at 3630 rpm) rings after a step of the machine: a
    narrow line 1.5 Hz off the 100 Hz harmonic, which is not mains pick-up; a hum at 100 Hz is, and a broad hump
    (a transient of the machine) over 100 Hz is not."""
    t, theta, a = healthy_window()
    ring = 0.02 * np.exp(-t / 0.24) * np.cos(2 * math.pi * 101.5 * t)
    assert not sensor_checks(a + ring, theta, t)["mains"].alarm
    assert sensor_checks(a + tone(t, 0.005, 100.0), theta, t)["mains"].alarm
    rng = np.random.default_rng(3)
    sos = signal.butter(2, (92.0, 108.0), btype="bandpass", fs=FS, output="sos")
    hump = signal.sosfilt(sos, rng.standard_normal(t.size))
    hump *= 0.02 / hump.std()
    check = sensor_checks(a + hump, theta, t)["mains"]
    assert not check.alarm, check.text


def test_replay_cuts_the_windows_from_the_first_sample():
    """replay() of a record with its times and a tachometer gives the windows of windows_of() from its first sample,
    and the same verdicts as the monitor fed by hand."""
    t, theta = shaft(3.0, t0=1.23)
    a = np.vstack([tone(t, 0.05, SPEED), tone(t, 0.05, SPEED, -math.pi / 2)])
    a[:, t >= 1.23 + 2.0] *= 1.5  # a change at the start of the fifth window
    a += 1e-3 * np.random.default_rng(5).standard_normal(a.shape)
    monitor, events = replay(t, a, t[::10], theta[::10], FS, MonitorSettings(baseline_windows=3))
    by_hand = VibrationMonitor(MonitorSettings(baseline_windows=3))
    for w, th, t_end in windows_of(a, theta, FS, 0.5, t0_s=1.23):
        by_hand.update(w, th, FS, t_end)
    assert [r.t_end_s for r in monitor.results] == pytest.approx([r.t_end_s for r in by_hand.results], abs=1e-9)
    assert [r.check("1X").status for r in monitor.results] == [r.check("1X").status for r in by_hand.results]
    assert events == [(pytest.approx(1.23 + 2.5), "1X", True)]


def healthy_window(seconds=0.5, seed=0):
    t, theta = shaft(seconds)
    noise = 1e-3 * np.random.default_rng(seed).standard_normal((2, t.size))
    a = np.vstack([tone(t, 0.05, SPEED), tone(t, 0.05, SPEED, -math.pi / 2)]) + noise
    return t, theta, np.round(a / 1.6e-3) * 1.6e-3  # quantised as the accelerometer is


def sensor_checks(a, theta, t, **kw):
    r = analyse_window(a, theta, FS, t[-1], MonitorSettings(), **kw)
    return {c.name: c for c in r.checks if c.category == "sensor"}


def test_sensor_health_silent_on_a_healthy_window():
    t, theta, a = healthy_window()
    checks = sensor_checks(a, theta, t)
    assert not [c.text for c in checks.values() if c.alarm]


def test_sensor_health_each_fault():
    t, theta, a = healthy_window()
    stuck = a.copy()
    stuck[0, 2000:] = stuck[0, 1999]
    assert sensor_checks(stuck, theta, t)["stuck"].alarm
    clipped = np.clip(a, -0.04, 0.04)
    assert sensor_checks(clipped, theta, t)["saturation"].alarm
    assert sensor_checks(a, theta, t, gaps=100)["gap"].value == 100
    assert sensor_checks(a, theta, t, gaps=100)["gap"].alarm
    mains = a + tone(t, 0.01, 50.0) + tone(t, 0.005, 100.0)
    check = sensor_checks(mains, theta, t)["mains"]
    assert check.alarm and "50 Hz" in check.text
    assert not sensor_checks(a + tone(t, 0.0005, 50.0), theta, t)["mains"].alarm  # under the 2e-3 floor
    spiky = a.copy()
    spiky[0, [500, 2500, 4100]] += 0.2
    assert sensor_checks(spiky, theta, t)["spikes"].value == 3


def test_bias_drift_against_the_baseline():
    monitor = VibrationMonitor(MonitorSettings(baseline_windows=2))
    t, theta, a = healthy_window()
    for _ in range(2):
        monitor.update(a, theta, FS, t[-1])
    result, raised, _ = monitor.update(a + np.array([[0.08], [0.0]]), theta, FS, t[-1])
    assert result.check("bias").value == pytest.approx(0.08, rel=0.01)
    assert [c.name for c in raised] == ["bias"]


def test_no_data_is_a_status_not_an_exception():
    r = analyse_window(np.zeros((2, 4)), None, FS, 0.0, MonitorSettings())
    assert r.check("velocity").status == CheckStatus.NO_DATA
    t, _, a = healthy_window()
    r = analyse_window(a, None, FS, t[-1], MonitorSettings(), baseline={"vector_1x": np.zeros(2), "bands": {},
                                                                        "mean": np.zeros(2)})
    assert r.check("1X").status == CheckStatus.NO_DATA
    assert all(np.isfinite(r.velocity_rms))
    with pytest.raises(MonitorSettingsError, match="zone_limits"):
        MonitorSettings(zone_limits=(2e-3, 1e-3, 3e-3)).validate()


def test_no_alarm_over_60_s_of_the_healthy_rig():
    """wang2005 at its rated speed, the base accelerometer and the tachometer with their datasheet noise, at their
    10 kHz on rotor_sim's 20 kHz truth."""
    from mb_sensors.models import InstrumentChain, InstrumentSettings, instrument_defaults
    from mb_sim.params import resolve_params
    from mb_sim.simulation import RotorSimulation

    rate, block = 20_000.0, 10_000
    sim = RotorSimulation(resolve_params("wang2005", {}), start="steady")
    settings = InstrumentSettings.defaults("accelerometer")
    settings.location = "base"
    accel = InstrumentChain(instrument_defaults("accelerometer"), settings, rate)
    tach = InstrumentChain(instrument_defaults("tachometer"), InstrumentSettings.defaults("tachometer"), rate)
    assert accel.noise_sigma[0] > 0  # the datasheet's noise is on
    monitor = VibrationMonitor()
    a_parts, angle_parts = [], []
    for k in range(int(60.0 * rate / block)):
        truth = sim.advance(block, rate)
        a_parts.append(accel.process(np.vstack([truth[c] for c in accel.source_channels]), k * block).data)
        angle_parts.append(tach.process(np.vstack([truth[c] for c in tach.source_channels]), k * block).data[1])
    a_parts.append(accel.drain().data)  # the samples still inside the DAQ filter at the end
    a, angle = np.hstack(a_parts), np.concatenate(angle_parts)
    fs = settings.sample_rate_hz
    alarms = []
    for w, theta, t_end in windows_of(a, angle, fs, monitor.settings.window_s):
        _, raised, _ = monitor.update(w, theta, fs, t_end)
        alarms += [(t_end, c.name, c.text) for c in raised]
    assert len(monitor.results) == 120 and monitor.baseline is not None
    assert alarms == []
    assert {r.zone for r in monitor.results} == {"A"}
