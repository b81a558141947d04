"""Each fault does to the truth or to the instrument output what its definition says."""
import math

import numpy as np
import pytest

from mb_rig_common.quantities import order_fit, whole_revolutions
from mb_sensors.faults import InstrumentFaultError, InstrumentFaults, make_instrument_fault
from mb_sim.faults import FaultSchedule, make_fault
from mb_sim.linear import steady_response
from mb_sim.params import ParameterError, resolve_params
from mb_sim.simulation import RotorSimulation

RATE = 10_000.0


def run(sim, schedule, seconds, block=500):
    """Advance ``sim`` under ``schedule``; the truth blocks joined."""
    parts = []
    for _ in range(int(round(seconds * RATE / block))):
        schedule.apply(sim, sim.t)
        t0 = sim.t
        truth = sim.advance(block, RATE)
        schedule.accumulate(t0, sim.t, sim.params["speed_hz"])
        parts.append(truth)
    return {name: np.concatenate([p[name] for p in parts]) for name in ("laser_x", "laser_y", "spin_angle")}


def laser_1x(record):
    """The 1X complex amplitude of the laser target's X and Y over the record's whole revolutions [m 0-pk]."""
    _, n = whole_revolutions(record["spin_angle"])
    fit = order_fit(record["spin_angle"][:n], np.vstack([record["laser_x"][:n], record["laser_y"][:n]]).T, [1])
    return fit.amplitudes[0] * np.exp(1j * np.radians(fit.phases_deg[0]))


def test_unbalance_step_changes_the_1x_by_the_predicted_steady_response():
    params = resolve_params("wang2005", {})
    sim = RotorSimulation(params, start="steady")
    schedule = FaultSchedule(params)
    du, phase = 1.5e-6, 2.0
    schedule.add(make_fault("unbalance", du, start_s=0.5, options={"phase": phase}))
    before = laser_1x(run(sim, schedule, 0.5))
    run(sim, schedule, 2.5)  # the step's transient decays (zeta 0.065 at 24 Hz: 1/e in 0.1 s)
    after = laser_1x(run(sim, schedule, 1.0))
    # the linear model's steady response to the unbalance vector U0 + dU e^(i phase)
    new_u = params["U"] + du * complex(math.cos(phase), math.sin(phase))
    changed = {**params, "U": abs(new_u), "unbalance_phase": math.atan2(new_u.imag, new_u.real)}
    predicted = (np.array(steady_response(changed).body_point_amplitude(params["h_laser"]))
                 - np.array(steady_response(params).body_point_amplitude(params["h_laser"])))
    assert sim.params["U"] == pytest.approx(abs(new_u), rel=1e-12)
    measured = after - before
    assert np.abs(measured - predicted).max() < 0.03 * np.abs(predicted).max()


def test_unbalance_ramp_and_the_end_restore_the_healthy_unbalance():
    params = resolve_params("wang2005", {})
    sim = RotorSimulation(params, start="steady")
    schedule = FaultSchedule(params)
    schedule.add(make_fault("unbalance", 2e-6, start_s=0.1, ramp_s=0.4, duration_s=0.6))
    run(sim, schedule, 0.3, block=100)
    assert sim.params["U"] == pytest.approx(params["U"] + 2e-6 * (0.3 - 0.01 - 0.1) / 0.4, rel=1e-9)
    run(sim, schedule, 0.5, block=100)
    assert sim.params["U"] == params["U"] and not schedule.faults
    # times summed block by block miss the end by round-off: the fault ends there all the same
    schedule.add(make_fault("unbalance", 2e-6, start_s=0.0, duration_s=0.3))
    t = 0.0
    for _ in range(4):
        schedule.apply(sim, t)
        t += 0.1  # 0.30000000000000004 after three
    assert sim.params["U"] == params["U"] and not schedule.faults


def test_pivot_wear_follows_the_sliding_distance():
    params = resolve_params("wang2005", {})
    sim = RotorSimulation(params, start="steady")
    schedule = FaultSchedule(params)
    rate, rf_rate = 2e-4, 1e-7  # per metre of sliding
    schedule.add(make_fault("pivot_wear", rate, start_s=0.0, options={"r_f_per_m": rf_rate}))
    run(sim, schedule, 1.0)
    schedule.apply(sim, sim.t)
    sliding = 2 * math.pi * params["speed_hz"] * params["a_c"] * 1.0  # rim of the contact patch over 1 s
    assert sim.params["mu"] == pytest.approx(params["mu"] + rate * sliding, rel=1e-9)
    assert sim.params["r_f"] == pytest.approx(params["r_f"] + rf_rate * sliding, rel=1e-9)


def test_stiffness_loss_and_bad_requests():
    params = resolve_params("wang2005", {})
    sim = RotorSimulation(params, start="steady")
    schedule = FaultSchedule(params)
    schedule.add(make_fault("stiffness_loss", 0.3, start_s=0.0, duration_s=0.2))
    run(sim, schedule, 0.1)
    assert sim.params["k"] == pytest.approx(0.7 * params["k"])
    run(sim, schedule, 0.2)
    assert sim.params["k"] == params["k"]
    with pytest.raises(ParameterError, match="one of unbalance"):
        make_fault("crack", 1.0, 0.0)
    with pytest.raises(ParameterError, match="fraction"):
        make_fault("stiffness_loss", 1.0, 0.0)
    with pytest.raises(ParameterError, match="ramp_s"):
        make_fault("unbalance", 1e-6, 0.0, ramp_s=-1.0)


def test_stiffness_asymmetry_weakens_one_plane_along_y():
    params = resolve_params("wang2005", {"k_asym_up": 0.2})
    sim = RotorSimulation(params, start="steady")
    schedule = FaultSchedule(params)
    fault = make_fault("stiffness_asymmetry", 0.5, start_s=0.0, ramp_s=0.2, duration_s=0.4, options={"plane": "upper"})
    assert "plane upper" in fault.describe()
    schedule.add(fault)
    run(sim, schedule, 0.11, block=100)  # last applied at 0.1 s: half-way up the ramp
    assert sim.params["k_asym_up"] == pytest.approx(1 - 0.8 * (1 - 0.5 * 0.5), rel=1e-12)
    assert sim.params["k_asym_low"] == 0.0 and sim.params["k"] == params["k"]
    run(sim, schedule, 0.15, block=100)
    assert sim.params["k_asym_up"] == pytest.approx(1 - 0.8 * 0.5, rel=1e-12)  # k_y = k (1 - a) = 0.4 k
    run(sim, schedule, 0.2, block=100)
    assert sim.params["k_asym_up"] == 0.2 and not schedule.faults
    # the default plane is the lower one; 0 / 1 name the planes too
    schedule.add(make_fault("stiffness_asymmetry", 0.3, start_s=sim.t))
    schedule.apply(sim, sim.t)
    assert sim.params["k_asym_low"] == pytest.approx(0.3) and sim.params["k_asym_up"] == 0.2
    assert make_fault("stiffness_asymmetry", 0.3, 0.0, options={"plane": "0"}).options["plane"] == 0.0
    with pytest.raises(ParameterError, match="plane = 'middle': upper or lower"):
        make_fault("stiffness_asymmetry", 0.3, 0.0, options={"plane": "middle"})
    with pytest.raises(ParameterError, match="fraction"):
        make_fault("stiffness_asymmetry", 1.0, 0.0)


def test_rub_closes_the_clearance_and_the_rotor_rubs_on():
    # wang2005 at 60.5 Hz whirls 17 um at the upper and 16 um at the lower plane: a gap closed from 500 um to 14 um
    # makes both rub; the run goes on and the rub ends with the fault (clearance and stop back)
    params = resolve_params("wang2005", {})
    sim = RotorSimulation(params, start="steady")
    schedule = FaultSchedule(params)
    schedule.add(make_fault("rub", 4.86e-4, start_s=0.1, ramp_s=0.1, duration_s=0.4))
    run(sim, schedule, 0.11, block=100)  # last applied at 0.1 s: the ramp's start
    assert sim.params["touchdown"] == 0.0 and sim.params["clearance"] == params["clearance"]
    run(sim, schedule, 0.1, block=100)
    assert sim.params["clearance"] == pytest.approx(params["clearance"] - 4.86e-4, rel=1e-9)
    assert sim.params["touchdown"] == 1.0
    contact = sim.advance(1000, RATE)
    assert sim.touchdown is None and contact.rub is not None and contact.n == 1000
    assert np.mean(contact["rub_normal_force"]) > 0.05  # N: a full rub
    run(sim, schedule, 0.3, block=100)
    assert sim.params["touchdown"] == 0.0 and sim.params["clearance"] == params["clearance"] and not schedule.faults
    assert np.all(sim.advance(100, RATE)["rub_normal_force"] == 0.0)
    with pytest.raises(ParameterError, match="fault rub: magnitude = 0.0005 m"):
        schedule.add(make_fault("rub", 5e-4, start_s=0.0))
    # a rub the step cannot integrate is refused when scheduled, not when it begins
    stiff = FaultSchedule({**params, "rub_stiffness": 1e8})
    with pytest.raises(ParameterError, match="rub contact mode"):
        stiff.add(make_fault("rub", 1e-4, start_s=0.0))


FS = 1000.0


def faulty(kind, magnitude, seconds=2.0, block=100, **kw):
    """Two channels of a known signal through the faults in blocks: (t, data, first indices of the pieces)."""
    options = kw.pop("options", {})
    faults = InstrumentFaults(("x", "y"), FS)
    faults.add(make_instrument_fault(kind, magnitude, channels=("x", "y"), options=options, **kw))
    t_all = np.arange(int(seconds * FS)) / FS
    clean = np.vstack([np.sin(2 * math.pi * 7 * t_all), np.cos(2 * math.pi * 7 * t_all)])
    pieces = []
    for i0 in range(0, t_all.size, block):
        pieces += faults.apply(clean[:, i0:i0 + block], t_all[i0:i0 + block], i0)
    index = np.concatenate([first + np.arange(d.shape[1]) for d, first in pieces])
    data = np.hstack([d for d, _ in pieces])
    return t_all, clean, index, data


def test_dropout_is_a_gap_in_first_index():
    t, clean, index, data = faulty("dropout", 0.0, start_s=0.55, duration_s=0.3)
    jumps = np.flatnonzero(np.diff(index) != 1)
    assert jumps.size == 1
    assert index[jumps[0]] == 549 and index[jumps[0] + 1] == 850  # 300 samples missing, 0.55 s to 0.85 s
    assert np.array_equal(data, clean[:, index])  # what is there is untouched


def test_stuck_saturation_drift_gain():
    t, clean, _, data = faulty("stuck", 0.0, start_s=0.5, options={"channel": "x"})
    assert np.all(data[0, 500:] == clean[0, 499]) and np.array_equal(data[1], clean[1])
    _, clean, _, data = faulty("saturation", 0.6, start_s=1.0)
    assert np.abs(data[:, 1000:]).max() == 0.6 and np.array_equal(data[:, :1000], clean[:, :1000])
    t, clean, _, data = faulty("bias_drift", 0.2, start_s=0.5, options={"channel": "y"})
    assert data[1, 1500] - clean[1, 1500] == pytest.approx(0.2 * (1.5 - 0.5))
    _, clean, _, data = faulty("gain", -0.25, start_s=0.0, ramp_s=1.0)
    assert data[0, 250] == pytest.approx(0.9375 * clean[0, 250])
    assert data[0, 1500] == pytest.approx(0.75 * clean[0, 1500])


def test_spikes_and_mains():
    _, clean, _, data = faulty("spikes", 5.0, seconds=20.0, start_s=0.0, options={"rate_hz": 10.0})
    hits = np.abs(data - clean)[0] > 1.0
    assert 140 < hits.sum() < 260  # 200 expected over 20 s, Poisson 1-sigma 14
    _, _, _, again = faulty("spikes", 5.0, seconds=20.0, block=37, start_s=0.0, options={"rate_hz": 10.0})
    assert np.array_equal(again, data)  # the same spikes whatever the blocks
    t, clean, _, data = faulty("mains", 0.1, start_s=0.0, options={"mains_hz": 50.0})
    added = data[0] - clean[0]
    for h in (1, 2, 3):
        line = 2 * np.abs(np.mean(added * np.exp(-2j * math.pi * 50.0 * h * t)))
        assert line == pytest.approx(0.1 / h, rel=1e-6)
    with pytest.raises(InstrumentFaultError, match="channel"):
        make_instrument_fault("gain", 0.1, 0.0, channels=("x", "y"), options={"channel": "z"})


def test_stator_loosening_softens_the_base_mount_as_a_mass_spring_damper():
    """The base's 1X under a known harmonic reaction before and after the mount loses 30 % of its stiffness, as a
    step on both axes and as a ramp on X only, against w^2 F / (k - m w^2 + i c w) of a mass on a spring."""
    from mb_sensors.models import INSTRUMENTS, InstrumentChain, InstrumentSettings

    m, k, c, f, amplitude = 0.5, 1.25e5, 25.0, 60.5, 0.04
    w = 2 * math.pi * f

    def closed_form(stiffness):
        return w ** 2 * amplitude / (stiffness - m * w ** 2 + 1j * c * w)

    def base_1x(t, x, t0, t1):
        window = (t >= t0) & (t < t1)
        basis = np.vstack([np.cos(w * t[window]), -np.sin(w * t[window]), np.ones(window.sum())]).T
        (re, im, _), *_ = np.linalg.lstsq(basis, x[window], rcond=None)
        return complex(re, im)

    t = np.arange(int(3.0 * RATE)) / RATE
    force = amplitude * np.vstack([np.cos(w * t), np.sin(w * t)])
    for options, ramp in (({}, 0.0), ({"channel": "x"}, 0.5)):
        settings = InstrumentSettings.defaults("accelerometer")
        settings.location, settings.aaf_enabled = "base", False
        settings.noise_density, settings.resolution = np.zeros(2), np.zeros(2)
        settings.options.update(base_mass=m, highpass_hz=0.0, mount_stiffness=k, mount_damping=c)
        chain = InstrumentChain(INSTRUMENTS["accelerometer"], settings, RATE)
        faults = InstrumentFaults(("x", "y"), RATE)
        chain.reading.stiffness_scale = faults.mount_scale
        faults.add(make_instrument_fault("stator_loosening", 0.3, start_s=1.0, ramp_s=ramp, options=options,
                                         channels=("x", "y")))
        assert faults.mount_scale(np.array([0.5, 1.0 + 0.5 * ramp, 2.0]))[0] == pytest.approx([1.0, 0.85 if ramp
                                                                                               else 0.7, 0.7])
        out = np.hstack([chain.process(np.vstack([force[:, i:i + 500], 0 * force[:, i:i + 500]]), i,
                                       t[i:i + 500]).data for i in range(0, t.size, 500)])
        # the output samples are not the fault's: apply() leaves them alone
        assert np.array_equal(faults.apply(out[:, :1000], t[:1000] + 1.5, 0)[0][0], out[:, :1000])
        # the mount's transients (zeta 0.05 at 79.6 Hz: 1/e in 40 ms) are over in each window
        x_loose = closed_form(0.7 * k)
        y_loose = x_loose if not options else closed_form(k)
        for got, expected in ((base_1x(t, out[0], 0.5, 1.0), closed_form(k)), (base_1x(t, out[0], 2.0, 3.0), x_loose),
                              (1j * base_1x(t, out[1], 2.0, 3.0), y_loose)):
            # first-order hold of the force: a few 1e-4 (tests/unit/test_sensor_models.py)
            assert abs(got / expected - 1) < 2e-3, (options, got, expected)
        assert abs(x_loose) > 2.5 * abs(closed_form(k))  # the resonance came down towards the running speed
    with pytest.raises(InstrumentFaultError, match="fraction of the mount stiffness"):
        make_instrument_fault("stator_loosening", 1.0, 0.0, channels=("x", "y"))
