"""The analysis nodes on a live graph: synthetic instrument blocks with known answers, gaps, services, bad
parameters, and the impulse test end to end (rotor_sim, instruments, damping_estimator) against the linear model."""
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from geometry_msgs.msg import Vector3
from mb_interfaces.msg import DampingEstimate, FrictionCurve, Progress, RigEvent, RunoutHarmonics, SampleBlock
from mb_interfaces.srv import FireHammer
from numpy.testing import assert_allclose
from rcl_interfaces.srv import SetParameters
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_srvs.srv import Trigger

from mb_sensors.keyphasor import keyphasor_pulses
from mb_sim.linear import modal

ROOT = Path(__file__).resolve().parents[2]
PRESET = ROOT / 'src' / 'mb_sim' / 'config' / 'wang2005.yaml'
RESULT_QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
EVENT_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
from synthetic import (  # noqa: E402,F401
    FN,
    FS,
    MASS,
    ZETA,
    blocks_of,
    damping_items,
    rig_event,
    sample_block,
    sdof_hammer_test,
    stamp_s,
)

from mb_rig_common.qos import BLOCK_QOS  # noqa: E402 (the rig's block QoS)


class Feeder:
    """Publishes instrument blocks and events in time order from the test, lock-stepped as the simulation does:
    never more than ``window_s`` ahead of the node's /rig/progress."""

    def __init__(self, ros, node_name: str, topics: list[str], window_s: float = 0.1):
        self.ros = ros
        self.node_name = node_name
        self.window_s = window_s
        self.publishers = {t: ros.node.create_publisher(SampleBlock, t, BLOCK_QOS) for t in topics}
        self.events = ros.node.create_publisher(RigEvent, '/rig/events', EVENT_QOS)
        self.progress: list[Progress] = []
        ros.node.create_subscription(Progress, '/rig/progress',
                                     lambda m: self.progress.append(m) if m.node == node_name else None,
                                     QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
        ros.spin_until(lambda: all(p.get_subscription_count() > 0 for p in self.publishers.values())
                       and self.events.get_subscription_count() > 0, 30.0, f'{node_name} subscribed')

    def reached(self) -> float:
        return stamp_s(self.progress[-1].header.stamp) if self.progress else 0.0

    def feed(self, items) -> None:
        """items: (time [s], topic or None for an event, message), published in time order; returns once the
        node reports it has processed them all."""
        end = 0.0
        for t, topic, msg in sorted(items, key=lambda item: (item[0], item[1] is not None)):
            if topic is None:
                self.events.publish(msg)
                continue
            self.ros.spin_until(lambda: self.reached() >= t - self.window_s, 20.0, f'progress of {self.node_name}')
            self.publishers[topic].publish(msg)
            end = max(end, t + msg.samples_per_channel / msg.sample_rate_hz)
        self.ros.spin_until(lambda: self.reached() >= end - 1e-9, 20.0, f'progress of {self.node_name} to {end} s')


def start_node(ros, name: str, **params):
    proc = ros.start('mb_analysis', name, params=dict(use_sim_time=True, **params))
    return proc


# --- damping_estimator ---------------------------------------------------------------------------------------------
def test_damping_estimator_synthetic_decay(ros):
    start_node(ros, 'damping_estimator', record_s=2.0, mass_kg=MASS)
    results = ros.subscribe(DampingEstimate, '/analysis/damping', RESULT_QOS)
    feeder = Feeder(ros, '/damping_estimator', ['/sensors/accelerometer', '/sensors/hammer_force'])
    feeder.feed(damping_items())
    ros.spin_until(lambda: results, 20.0, 'a DampingEstimate')
    msg = results[0]
    assert msg.status == DampingEstimate.OK, msg.status_text
    assert (msg.source_topic, msg.channel) == ('/sensors/accelerometer', 'x')
    assert_allclose(msg.zeta, ZETA, rtol=0.03)
    assert_allclose(msg.fn_hz, FN, rtol=0.01)
    assert_allclose(msg.fd_hz, FN * math.sqrt(1 - ZETA**2), rtol=0.01)
    wn = 2 * math.pi * FN
    assert_allclose(msg.k_n_per_m, MASS * wn**2, rtol=0.02)
    assert_allclose(msg.c_ns_per_m, 2 * ZETA * MASS * wn, rtol=0.04)
    # the H1 half-power cross-check from the hammer force, exact on the mobility of a single mode
    assert_allclose(msg.zeta_half_power, ZETA, rtol=0.03)
    assert_allclose(msg.fn_half_power_hz, FN, rtol=0.01)
    # the record ends record_s after the impulse: its stamp is the sim time of its end, from the data
    assert_allclose(stamp_s(msg.header.stamp), 0.2 + 2.0, atol=2e-4)
    assert feeder.progress[-1].dropped_samples == 0
    assert_allclose(feeder.reached(), 2.5, atol=1e-9)


def test_damping_estimator_gap_gives_status_gap(ros):
    proc = start_node(ros, 'damping_estimator', record_s=1.0)
    results = ros.subscribe(DampingEstimate, '/analysis/damping', RESULT_QOS)
    feeder = Feeder(ros, '/damping_estimator', ['/sensors/accelerometer', '/sensors/hammer_force'])
    feeder.feed(damping_items(duration_s=1.5, skip={10}))  # block 10: samples 5000..5499, inside the record
    ros.spin_until(lambda: results, 20.0, 'a DampingEstimate')
    msg = results[0]
    assert msg.status == DampingEstimate.GAP, msg.status_text
    assert 'gap' in msg.status_text
    assert (msg.zeta, msg.fn_hz, msg.k_n_per_m, msg.zeta_half_power) == (0.0, 0.0, 0.0, 0.0)
    assert feeder.progress[-1].dropped_samples == 500
    assert proc.poll() is None


def test_damping_estimator_health_warns_of_the_gap_and_its_result(ros):
    """/diagnostics: OK with a good result; WARN naming the missing samples after a gap, with the GAP status."""
    from diagnostic_msgs.msg import DiagnosticArray
    arrays = ros.subscribe(DiagnosticArray, '/diagnostics')
    start_node(ros, 'damping_estimator', record_s=1.0)
    feeder = Feeder(ros, '/damping_estimator', ['/sensors/accelerometer', '/sensors/hammer_force'])
    feeder.feed(damping_items(duration_s=1.5, skip={10}))

    def latest():
        mine = [st for a in arrays for st in a.status if st.name == 'damping_estimator: analysis']
        return mine[-1] if mine else None
    ros.spin_until(lambda: latest() is not None and latest().level == b'\x01'
                   and 'last_status' in {kv.key for kv in latest().values}, 20, 'a WARN with the last result')
    values = {kv.key: kv.value for kv in latest().values}
    assert values['dropped_samples'] == '500' and values['last_status'] == str(DampingEstimate.GAP)
    assert '500 input samples missing' in latest().message


def test_damping_estimator_services_analyze_and_clear(ros):
    start_node(ros, 'damping_estimator', record_s=2)  # an integer is taken as seconds too
    results = ros.subscribe(DampingEstimate, '/analysis/damping', RESULT_QOS)
    feeder = Feeder(ros, '/damping_estimator', ['/sensors/accelerometer', '/sensors/hammer_force'])
    feeder.feed(damping_items(duration_s=1.5, event=False))  # no event: nothing is analysed by itself
    assert not results
    analyze = ros.node.create_client(Trigger, '/damping_estimator/analyze')
    reply = ros.call(analyze, Trigger.Request())
    assert reply.success, reply.message
    ros.spin_until(lambda: results, 10.0, 'the DampingEstimate of ~/analyze')
    assert_allclose(results[0].zeta, ZETA, rtol=0.03)
    assert f'{results[0].zeta:.5f}' in reply.message
    reply = ros.call(ros.node.create_client(Trigger, '/damping_estimator/clear'), Trigger.Request())
    assert reply.success
    reply = ros.call(analyze, Trigger.Request())
    assert not reply.success and reply.message == 'nothing collected'


@pytest.mark.parametrize('name, params, named', [
    ('damping_estimator', {'record_s': -1.0}, 'record_s'),
    ('damping_estimator', {'response_kind': 'jerk'}, 'response_kind'),
    ('runout_analyzer', {'orders': '[0, 1]'}, 'orders'),
    ('friction_analyzer', {'plateau_s': 0.0}, 'plateau_s'),
])
def test_bad_parameter_exits_2_naming_it(ros, name, params, named):
    proc = start_node(ros, name, **params)
    assert proc.wait(30) == 2
    assert named in ros.log_of(proc)


def test_sigint_exits_0(ros):
    proc = start_node(ros, 'runout_analyzer')
    client = ros.node.create_client(Trigger, '/runout_analyzer/analyze')
    ros.wait_for_service(client, 30.0)
    assert ros.stop(proc) == 0


# --- runout_analyzer -----------------------------------------------------------------------------------------------
SPEED_HZ, A1, PHI1, A2, PHI2 = 50.0, 5e-6, 30.0, 1e-6, -60.0


def runout_items(duration_s: float, skip=frozenset(), keyphasor_only: bool = False):
    """Laser X/Y of a forward circular 1X orbit and an elliptic 2X on a steady 50 Hz shaft, junk before 0.3 s; the
    tachometer's speed and encoder angle, or its speed and keyphasor pulse alone."""
    t = np.arange(int(duration_s * FS)) / FS
    theta = 2 * math.pi * SPEED_HZ * t + 0.3
    x = A1 * np.cos(theta + math.radians(PHI1)) + A2 * np.cos(2 * theta + math.radians(PHI2)) + 2e-6
    y = A1 * np.sin(theta + math.radians(PHI1))
    junk = t < 0.3  # the run-up: must be left out by settle_s
    x, y = np.where(junk, 1e-4, x), np.where(junk, -1e-4, y)
    items = blocks_of('/sensors/laser_displacement', 'laser_displacement', {'x': x, 'y': y}, FS, 250, skip)
    tacho = {'speed': np.full(t.size, SPEED_HZ)}
    if keyphasor_only:  # a mark at 1 rad, 30 degrees wide, as the tachometer forms it
        tacho['keyphasor'] = keyphasor_pulses(theta, None, 1.0, math.radians(30.0))
    else:
        tacho['angle'] = theta
    items += blocks_of('/sensors/tachometer', 'tachometer', tacho, FS, 250)
    items.append((0.1, None, rig_event(RigEvent.SPEED_REACHED, 0.1, SPEED_HZ)))
    return items, t, x, y


def test_runout_analyzer_synthetic_orbit(ros):
    start_node(ros, 'runout_analyzer', record_revolutions=10, settle_s=0.2)
    results = ros.subscribe(RunoutHarmonics, '/analysis/runout', RESULT_QOS)
    feeder = Feeder(ros, '/runout_analyzer', ['/sensors/laser_displacement', '/sensors/tachometer'])
    items, t, x, y = runout_items(0.75)
    feeder.feed(items)
    ros.spin_until(lambda: len(results) >= 2, 20.0, 'two RunoutHarmonics')
    for k, msg in enumerate(results[:2]):
        assert msg.status == RunoutHarmonics.OK, msg.status_text
        # records of 10 revolutions (0.2 s) one after the other from settle_s after SPEED_REACHED
        assert msg.revolutions == 10
        assert_allclose(stamp_s(msg.header.stamp), 0.3 + 0.2 * (k + 1), atol=2e-4)
        assert_allclose(msg.speed_hz, SPEED_HZ, rtol=1e-6)
        assert list(msg.orders) == [1, 2, 3, 4, 5, 6]
        assert_allclose(msg.amplitude_x_0pk_m[:2], [A1, A2], rtol=0.01)
        assert_allclose(msg.phase_x_deg[:2], [PHI1, PHI2], atol=0.5)
        assert_allclose(msg.amplitude_y_0pk_m[0], A1, rtol=0.01)
        assert_allclose(msg.phase_y_deg[0], PHI1 - 90.0, atol=0.5)
        assert max(msg.amplitude_x_0pk_m[2:]) < 1e-3 * A1
        # a circular 1X orbit's radius; the 2X along X only is an ellipse of semi-major axis A2
        assert_allclose(msg.amplitude_radial_0pk_m[:2], [A1, A2], rtol=0.01)
        record = (t >= 0.3 + 0.2 * k) & (t < 0.3 + 0.2 * (k + 1))
        assert_allclose([msg.rro_x_pkpk_m, msg.rro_y_pkpk_m], [np.ptp(x[record]), np.ptp(y[record])], rtol=0.01)
        assert_allclose(msg.rro_pkpk_m, math.hypot(msg.rro_x_pkpk_m, msg.rro_y_pkpk_m), rtol=1e-12)


def test_runout_analyzer_takes_the_angle_from_the_keyphasor_when_that_is_all_it_has(ros):
    """The same orbit with the tachometer's pulse alone: records of 10 revolutions from a rising edge, the orders'
    amplitudes and the RRO as with the encoder angle (the phases are from the keyphasor mark instead)."""
    start_node(ros, 'runout_analyzer', record_revolutions=10, settle_s=0.2)
    results = ros.subscribe(RunoutHarmonics, '/analysis/runout', RESULT_QOS)
    feeder = Feeder(ros, '/runout_analyzer', ['/sensors/laser_displacement', '/sensors/tachometer'])
    items, t, x, y = runout_items(0.8, keyphasor_only=True)
    feeder.feed(items)
    ros.spin_until(lambda: len(results) >= 2, 20.0, 'two RunoutHarmonics')
    for msg in results[:2]:
        assert msg.status == RunoutHarmonics.OK, msg.status_text
        assert msg.revolutions == 10
        assert_allclose(msg.speed_hz, SPEED_HZ, rtol=1e-4)
        assert_allclose(msg.amplitude_x_0pk_m[:2], [A1, A2], rtol=0.01)
        assert_allclose(msg.amplitude_radial_0pk_m[:2], [A1, A2], rtol=0.01)
        assert max(msg.amplitude_x_0pk_m[2:]) < 1e-3 * A1
        steady = t >= 0.3  # whole revolutions of a steady orbit: its pk-pk, whichever revolution a record starts at
        assert_allclose([msg.rro_x_pkpk_m, msg.rro_y_pkpk_m], [np.ptp(x[steady]), np.ptp(y[steady])], rtol=0.01)
    # the keyphasor angle is 0 where the encoder angle passes the mark (1 rad): x = A1 cos(angle + 1 rad + PHI1)
    assert_allclose(results[0].phase_x_deg[0], PHI1 + math.degrees(1.0), atol=0.5)


def test_runout_analyzer_gap_gives_status_gap(ros):
    start_node(ros, 'runout_analyzer', record_revolutions=10, settle_s=0.2)
    results = ros.subscribe(RunoutHarmonics, '/analysis/runout', RESULT_QOS)
    feeder = Feeder(ros, '/runout_analyzer', ['/sensors/laser_displacement', '/sensors/tachometer'])
    items, *_ = runout_items(0.8, skip={16})  # samples 4000..4249, inside the first record
    feeder.feed(items)
    ros.spin_until(lambda: len(results) >= 2, 20.0, 'two RunoutHarmonics')
    assert results[0].status == RunoutHarmonics.GAP, results[0].status_text
    assert results[0].rro_pkpk_m == 0.0 and not results[0].orders
    # the next record starts after the gap and is whole again
    assert results[1].status == RunoutHarmonics.OK, results[1].status_text
    assert_allclose(results[1].amplitude_radial_0pk_m[0], A1, rtol=0.01)
    assert feeder.progress[-1].dropped_samples == 250


# --- friction_analyzer ---------------------------------------------------------------------------------------------
SLOPE, INTERCEPT = 1.2e-8, 2e-5  # N m / rpm, N m
PLATEAU_HZ = [50.0, 200.0 / 3.0, 250.0 / 3.0, 100.0]  # 3000 .. 6000 rpm


def test_friction_analyzer_synthetic_plateaus(ros):
    start_node(ros, 'friction_analyzer', settle_s=0.2, plateau_s=0.5)
    results = ros.subscribe(FrictionCurve, '/analysis/friction', RESULT_QOS)
    feeder = Feeder(ros, '/friction_analyzer', ['/sensors/torque_meter', '/sensors/tachometer'])
    rate, noise = 1000.0, 1e-6
    t = np.arange(int(4.0 * rate)) / rate
    step = np.minimum((t // 1.0).astype(int), 3)
    speed = np.array(PLATEAU_HZ)[step]
    torque = SLOPE * 60.0 * speed + INTERCEPT + np.random.default_rng(3).normal(0.0, noise, t.size)
    in_ramp = (t % 1.0) < 0.25  # speed change, then SPEED_REACHED at 0.15 s into each second
    torque = np.where(in_ramp, 1e-3, torque)
    items = blocks_of('/sensors/torque_meter', 'torque_meter', {'drive_torque': torque}, rate, 50)
    items += blocks_of('/sensors/tachometer', 'tachometer', {'speed': speed, 'angle': np.cumsum(speed) / rate},
                       rate, 50)
    for k, f in enumerate(PLATEAU_HZ):
        items.append((k + 0.0, None, rig_event(RigEvent.PARAMETER_CHANGED, k + 0.0, f, parameter='speed_hz')))
        items.append((k + 0.15, None, rig_event(RigEvent.SPEED_REACHED, k + 0.15, f)))
    feeder.feed(items)
    ros.spin_until(lambda: len(results) >= 4, 20.0, 'four FrictionCurves')
    first, last = results[0], results[3]
    assert first.status == FrictionCurve.TOO_FEW_POINTS, first.status_text
    assert first.slope_nm_per_rpm == 0.0 and len(first.speeds_rpm) == 1
    assert last.status == FrictionCurve.OK, last.status_text
    rpm = 60.0 * np.array(PLATEAU_HZ)
    assert_allclose(last.speeds_rpm, rpm, rtol=1e-9)
    # each point is the mean of 500 samples of noise sigma 1e-6 N m: within 5 standard errors of the line
    assert_allclose(last.torques_nm, SLOPE * rpm + INTERCEPT, atol=5 * noise / math.sqrt(500))
    assert_allclose(last.torque_std_err_nm, noise / math.sqrt(500), rtol=0.2)
    assert abs(last.slope_nm_per_rpm - SLOPE) < 4 * last.slope_uncertainty
    assert_allclose(last.slope_nm_per_rpm, SLOPE, rtol=0.01)
    assert abs(last.intercept_nm - INTERCEPT) < 4 * last.intercept_uncertainty
    assert last.reference_name == 'ball_bearing_fig_2_16' and last.reference_speed_rpm == 3840.0
    assert_allclose(last.ratio_to_reference, (SLOPE * 3840 + INTERCEPT) / 4.209e-4, rtol=0.01)


# --- end to end ----------------------------------------------------------------------------------------------------
def test_impulse_test_end_to_end_matches_linear_model(ros):
    """rotor_sim (wang2005, mu = 0: the pivot slides) at rest, the instruments and damping_estimator, lock-stepped;
    the hammer strikes at the node of the conical mode, so the decay is the cylindrical mode's alone."""
    params = yaml.safe_load(PRESET.read_text())['rotor_sim']['ros__parameters']
    params.update(mu=0.0, speed_hz=0.0)
    modes = modal(params, 0.0, pivot='sliding').modes
    conical = max((m for m in modes if m.frequency_hz == modes[0].frequency_hz), key=lambda m: abs(m.shape[3]))
    # body height where the conical mode moves nothing along X: X + z tilt_y = 0
    z_node = float(-(conical.shape[0] / conical.shape[3]).real)

    ros.start('mb_sensors', 'instruments', params={'use_sim_time': True})
    start_node(ros, 'damping_estimator', record_s=2.0)
    paced = '[/accelerometer, /hammer_force, /damping_estimator]'
    ros.start('mb_sim', 'rotor_sim', '--ros-args', '--params-file', str(PRESET),
              params={'mu': 0.0, 'speed_hz': 0.0, 'start': 'rest', 'mode': 'fast', 'pace_with': paced,
                      'running': False, 'run_until_s': 2.6})
    results = ros.subscribe(DampingEstimate, '/analysis/damping', RESULT_QOS)
    hammer = ros.node.create_client(FireHammer, '/rotor_sim/fire_hammer')
    reply = ros.call(hammer, FireHammer.Request(peak_force_n=0.5, duration_s=1e-3, z_body_m=z_node,
                                                direction=Vector3(x=1.0), delay_s=0.3), timeout=30.0)
    assert reply.accepted, reply.message
    run = SetParameters.Request(parameters=[Parameter('running', value=True).to_parameter_msg()])
    assert ros.call(ros.node.create_client(SetParameters, '/rotor_sim/set_parameters'), run).results[0].successful
    ros.spin_until(lambda: results, 60.0, 'the DampingEstimate of the hammer test')
    msg = results[0]
    assert msg.status == DampingEstimate.OK, msg.status_text
    measured = min(modes, key=lambda m: abs(m.undamped_hz - msg.fn_hz))
    assert measured.frequency_hz > conical.frequency_hz  # the cylindrical mode, as the hammer point intends
    assert_allclose(msg.zeta, measured.zeta, rtol=0.05)
    assert_allclose(msg.fn_hz, measured.undamped_hz, rtol=0.01)
    print(f'hammer at z = {z_node * 1e3:.3f} mm: zeta {msg.zeta:.5f} (linear {measured.zeta:.5f}), fn '
          f'{msg.fn_hz:.4f} Hz (linear {measured.undamped_hz:.4f} Hz); half-power zeta {msg.zeta_half_power:.5f}, '
          f'fn {msg.fn_half_power_hz:.4f} Hz')
