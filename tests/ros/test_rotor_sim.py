"""The virtual bench on ROS: rotor_sim and the instruments, started through their launchers, checked on topics."""
import math

import numpy as np
import pytest
from mb_interfaces.msg import RigEvent, SampleBlock
from mb_interfaces.srv import FireHammer
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from mb_analysis.damping import log_decrement
from mb_sensors.models import InstrumentSettings, calibration_error
from mb_sim import linear
from mb_sim.params import resolve_params

PRESET = 'src/mb_sim/config/wang2005.yaml'
INSTRUMENTS = ['/accelerometer', '/laser_displacement', '/torque_meter', '/load_cell', '/tachometer',
               '/hammer_force']
EVENTS_QOS = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
CLOCK_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)


def start_sim(ros, *, fast=True, pace_instruments=True, **params):
    """rotor_sim on the wang2005 preset; in fast mode paced with the instruments and the harness."""
    from harness import ROOT
    base = {'mode': 'fast' if fast else 'realtime'}
    if fast or pace_instruments is None:  # realtime: the harness only gates the start
        base['pace_with'] = '[' + ','.join((INSTRUMENTS if pace_instruments else []) + [ros.name]) + ']'
    base.update(params)
    return ros.start('mb_sim', 'rotor_sim', params=base, params_file=ROOT / PRESET)


def start_instruments(ros):
    return ros.start('mb_sensors', 'instruments', params={'use_sim_time': True})


def samples(blocks, channel):
    """Concatenate one channel of consecutive blocks, asserting that no sample is missing."""
    for a, b in zip(blocks, blocks[1:]):
        assert b.first_index == a.first_index + a.samples_per_channel, (a.first_index, b.first_index)
    c = list(blocks[0].channel_names).index(channel)
    return np.concatenate([np.frombuffer(b.data, dtype=np.float64).reshape(-1, b.samples_per_channel)[c]
                           for b in blocks])


def dominant_frequency(x, rate):
    """Peak of the Hann-windowed, zero-padded spectrum, refined by a parabola through the top three bins."""
    x = (x - x.mean()) * np.hanning(len(x))
    n = 1 << 20
    spectrum = np.abs(np.fft.rfft(x, n))
    k = int(np.argmax(spectrum))
    a, b, c = np.log(spectrum[k - 1:k + 2])
    return (k + 0.5 * (a - c) / (a - 2 * b + c)) * rate / n


def end_time(block):
    return block.header.stamp.sec + block.header.stamp.nanosec * 1e-9 + block.samples_per_channel / block.sample_rate_hz


def test_clock_advances_and_truth_is_continuous_in_realtime(ros):
    clocks = ros.subscribe(Clock, '/clock', CLOCK_QOS)
    truth = ros.subscribe_blocks('/rig/truth')  # its ready report lets the run start
    start_sim(ros, fast=False, pace_instruments=None, start='spinning')
    ros.spin_until(lambda: len(truth) >= 60, 60, '60 truth blocks')
    assert truth[0].first_index == 0
    samples(truth, 'laser_x')  # asserts continuity
    from mb_sim.node import REALTIME_BLOCK_S  # the default block in realtime (block_duration_s = 0)
    assert {b.samples_per_channel for b in truth} == {round(REALTIME_BLOCK_S * truth[0].sample_rate_hz)}
    times = [c.clock.sec + c.clock.nanosec * 1e-9 for c in clocks]
    assert len(times) > 10 and all(b > a for a, b in zip(times, times[1:]))
    assert times[-1] >= 0.5


def test_invalid_preset_value_exits_2_naming_it(ros):
    proc = ros.start('mb_sim', 'rotor_sim', params={'m': -1.0})
    assert proc.wait(60) == 2
    log = ros.log_of(proc)
    assert "'m'" in log or ' m ' in log, log
    assert '-1' in log


def test_fast_mode_with_a_pace_window_shorter_than_half_a_block_goes_on_in_shorter_blocks(ros):
    """Blocks of 0.4 s, a window of 0.1 s: each block as long as the window allows (at least half of it), every
    sample there, to the end of the run; it used to wait for ever for room for half a block (0.2 s)."""
    truth = ros.subscribe_blocks('/rig/truth')
    start_sim(ros, pace_instruments=False, start='spinning', block_duration_s=0.4, pace_window_s=0.1,
              run_until_s=1.0)
    ros.spin_until(lambda: truth and end_time(truth[-1]) >= 1.0 - 1e-9, 120, '1 s of truth')
    samples(truth, 'laser_x')  # no sample missing
    lengths = [b.samples_per_channel / b.sample_rate_hz for b in truth]
    assert max(lengths) <= 0.1 + 1e-9 and min(lengths[:-1]) >= 0.05 - 1e-9, lengths


def test_instruments_in_fast_mode(rig):
    """Laser at the spin speed, torque meter mean = the model's friction loss, no gap anywhere, speed change."""
    rig.start(preset='wang2005', start='spinning')  # rotor_sim paced with the instruments and the fixture
    rig.run(3.0)
    laser = rig.collect('/sensors/laser_displacement')  # a gap would raise
    assert laser['t'][-1] >= 2.999 - 1e-4

    rate = round(1.0 / (laser['t'][1] - laser['t'][0]))
    x = laser['x'][int(1.0 * rate):]
    assert dominant_frequency(x, rate) == pytest.approx(60.5, rel=0.005)

    params = resolve_params('wang2005')
    normal = params['m'] * params['g'] + params['Fa']
    omega = 2 * math.pi * params['speed_hz']
    loss = 2.0 / 3.0 * params['mu'] * normal * params['a_c'] + params['b_v'] * omega
    torque = rig.collect('/sensors/torque_meter')
    t_rate = round(1.0 / (torque['t'][1] - torque['t'][0]))
    measured = torque['drive_torque'][int(1.0 * t_rate):]
    sigma_mean = measured.std() / math.sqrt(len(measured))
    # the meter's accuracy is a systematic error fixed by its seed (before, a white noise that averaged out)
    meter = InstrumentSettings.defaults('torque_meter')
    gain_error, offset = calibration_error(meter.seed, meter.options['accuracy'], meter.range_max[0])
    reading = (1 + gain_error) * loss + offset
    # 2 % for the whirl's own share of the pivot losses, plus 4 standard errors of the mean
    assert abs(measured.mean() - reading) < 0.02 * loss + 4 * sigma_mean, (measured.mean(), reading)
    rig.collect('/sensors/tachometer')

    # change the speed while running: the tachometer follows
    rig.set(speed_hz=40.0)
    rig.run(3.0)
    tacho = rig.collect('/sensors/tachometer')
    assert tacho['t'][-1] >= 5.999 - (tacho['t'][1] - tacho['t'][0])
    tail = tacho['speed'][-int(0.5 / (tacho['t'][1] - tacho['t'][0])):]
    assert np.mean(tail) == pytest.approx(40.0, rel=0.005)
    assert any(e.type == RigEvent.SPEED_REACHED and abs(e.value - 40.0) < 0.5 for e in rig.messages('/rig/events'))


def test_invalid_parameter_is_refused_and_the_node_keeps_publishing(ros):
    truth = ros.subscribe(SampleBlock, '/rig/truth')
    start_sim(ros, fast=False)
    ros.spin_until(lambda: len(truth) >= 5, 60, 'truth blocks')
    client = AsyncParameterClient(ros.node, '/rotor_sim')
    ros.spin_until(lambda: client.services_are_ready(), 30, 'rotor_sim parameter services')
    future = client.set_parameters([Parameter('k', value=-5.0)])
    ros.spin_until(future.done, 30, 'set_parameters')
    result = future.result().results[0]
    assert not result.successful
    assert 'k' in result.reason and '-5' in result.reason, result.reason
    before = len(truth)
    ros.spin_until(lambda: len(truth) >= before + 20, 30, 'truth blocks after the refusal')
    samples(truth, 'laser_x')


def test_hammer_at_rest_decays_at_the_linear_model_frequency(ros):
    """mu = 0: the pivot slides freely, so the linear 'sliding' model applies (MODEL.md, the hammer test)."""
    events = ros.subscribe(RigEvent, '/rig/events', EVENTS_QOS)
    accel = ros.subscribe_blocks('/sensors/accelerometer')
    start_instruments(ros)
    start_sim(ros, start='rest', speed_hz=0.0, mu=0.0, run_until_s=0.2)
    ros.spin_until(lambda: any(e.type == RigEvent.RUN_FINISHED for e in events), 60, 'the first 0.2 s')
    hammer = ros.node.create_client(FireHammer, '/rotor_sim/fire_hammer')
    request = FireHammer.Request(peak_force_n=0.5, duration_s=1e-3, z_body_m=0.0)
    request.direction.x = 1.0
    reply = ros.call(hammer, request)
    assert reply.accepted, reply.message
    client = AsyncParameterClient(ros.node, '/rotor_sim')
    future = client.set_parameters([Parameter('run_until_s', value=3.2)])
    ros.spin_until(future.done, 30, 'set_parameters')
    ros.spin_until(lambda: accel and end_time(accel[-1]) >= 3.199, 120, '3 s of decay')
    assert any(e.type == RigEvent.IMPULSE_APPLIED for e in events)

    rate = accel[0].sample_rate_hz
    x = samples(accel, 'x')[int(0.2 * rate):]
    result = log_decrement(x, rate)
    assert result.ok, result.status_text
    modes = linear.modal(resolve_params('wang2005', {'mu': 0.0, 'speed_hz': 0.0}), 0.0, pivot='sliding').modes
    nearest = min(modes, key=lambda m: abs(m.frequency_hz - result.fn_hz))
    assert result.fn_hz == pytest.approx(nearest.frequency_hz, rel=0.01)
    assert result.zeta == pytest.approx(nearest.zeta, rel=0.05)


def test_touchdown_is_an_event_and_reset_goes_on(ros):
    """A touchdown (U large enough that the steady orbit reaches the clearance) is reported on /rig/events with
    the plane and the radial displacement, as the model alone reports it; the node stays up, takes a smaller
    unbalance, and ~/reset restarts the rotor (simulated time and sample indices go on). Then a rub fault
    (~/inject_fault: the gap closed to 14 um, touchdown = rub): a RUB event at the first contact, and the run
    goes on rubbing, without a TOUCHDOWN."""
    from mb_interfaces.srv import InjectFault
    from rcl_interfaces.srv import SetParameters
    from std_srvs.srv import Trigger

    from mb_sim.steady import simulate
    params = resolve_params('wang2005', {'U': 5e-5})
    alone = simulate(params, duration_s=0.05, start='steady').touchdown
    assert alone is not None
    events = ros.subscribe(RigEvent, '/rig/events', EVENTS_QOS)
    truth = ros.subscribe_blocks('/rig/truth')
    proc = start_sim(ros, pace_instruments=False, U=5e-5, start='steady')
    ros.spin_until(lambda: any(e.type == RigEvent.TOUCHDOWN for e in events), 60, 'a TOUCHDOWN event')
    td = next(e for e in events if e.type == RigEvent.TOUCHDOWN)
    details = dict(zip(td.keys, td.values))
    assert details['plane'] == alone.plane
    assert float(details['time_s']) == pytest.approx(alone.time_s, abs=2e-4)
    assert td.value == pytest.approx(float(details['radial_m'])) and td.value_unit == 'm'
    assert float(details['radial_m']) >= float(details['clearance_m']) == params['clearance']
    assert proc.poll() is None, ros.log_of(proc)
    blocks_before = len(truth)
    setter = ros.node.create_client(SetParameters, '/rotor_sim/set_parameters')
    reply = ros.call(setter, SetParameters.Request(parameters=[Parameter('U', value=1e-6).to_parameter_msg()]), 30)
    assert reply.results[0].successful, reply.results[0].reason
    client = ros.node.create_client(Trigger, '/rotor_sim/reset')
    reply = ros.call(client, Trigger.Request(), timeout=30)
    assert reply.success, reply.message
    ros.spin_until(lambda: any(e.type == RigEvent.RESET for e in events), 30, 'a RESET event')
    ros.spin_until(lambda: len(truth) > blocks_before + 2, 30, 'truth blocks after the reset')
    samples(truth, 'laser_x')  # sample indices stay continuous across the touchdown and the reset
    assert proc.poll() is None, ros.log_of(proc)
    injector = ros.node.create_client(InjectFault, '/rotor_sim/inject_fault')
    reply = ros.call(injector, InjectFault.Request(kind='rub', magnitude=params['clearance'] - 1.4e-5), 30)
    assert reply.accepted, reply.message
    ros.spin_until(lambda: any(e.type == RigEvent.RUB for e in events), 60, 'a RUB event')
    rub = next(e for e in events if e.type == RigEvent.RUB)
    details = dict(zip(rub.keys, rub.values))
    assert float(details['clearance_m']) == pytest.approx(1.4e-5) and rub.value >= 1.4e-5 and rub.value_unit == 'm'
    seen = len(truth)
    ros.spin_until(lambda: len(truth) > seen + 20, 30, 'truth blocks while rubbing')
    assert sum(e.type == RigEvent.TOUCHDOWN for e in events) == 1  # the first touchdown's, none for the rub
    rub_force = samples(truth[seen:], 'rub_normal_force')
    assert np.all(np.isfinite(rub_force)) and rub_force.mean() > 0.05  # N: both planes rub
    assert proc.poll() is None, ros.log_of(proc)


def test_realtime_that_cannot_keep_up_reports_realtime_lag_once(ros):
    """A real-time factor far beyond what the machine integrates: one REALTIME_LAG event with the achieved factor
    (positive, below the commanded one), and the run goes on (it slips instead of piling up a backlog)."""
    events = ros.subscribe(RigEvent, '/rig/events', EVENTS_QOS)
    truth = ros.subscribe_blocks('/rig/truth')
    proc = start_sim(ros, fast=False, pace_instruments=None, start='steady', real_time_factor=1e5, max_lag_s=0.2)
    ros.spin_until(lambda: any(e.type == RigEvent.REALTIME_LAG for e in events), 60, 'a REALTIME_LAG event')
    lag = next(e for e in events if e.type == RigEvent.REALTIME_LAG)
    assert 0.0 < lag.value < 1e5 and dict(zip(lag.keys, lag.values))['commanded'] == '100000'
    seen = len(truth)
    ros.spin_until(lambda: len(truth) > seen + 20, 30, 'blocks after the lag was reported')
    assert sum(e.type == RigEvent.REALTIME_LAG for e in events) == 1  # once per episode, not once per tick
    assert proc.poll() is None, ros.log_of(proc)


def diagnostics_of(arrays, name: str):
    """The statuses named ``name`` in the DiagnosticArrays received, in order."""
    return [s for a in arrays for s in a.status if s.name == name]


SIM_HEALTH = 'rotor_sim: rotor simulation'


def test_diagnostics_report_a_touchdown_as_error(ros):
    """rotor_sim's health on /diagnostics: OK while running, ERROR at a touchdown (as the event says)."""
    from diagnostic_msgs.msg import DiagnosticArray
    arrays = ros.subscribe(DiagnosticArray, '/diagnostics')
    ros.subscribe_blocks('/rig/truth')
    start_sim(ros, pace_instruments=False, U=5e-5, start='steady')
    name = SIM_HEALTH
    ros.spin_until(lambda: any(s.level == b'\x02' for s in diagnostics_of(arrays, name)), 30, 'an ERROR status')
    error = next(s for s in diagnostics_of(arrays, name) if s.level == b'\x02')
    assert 'touchdown' in error.message and {kv.key: kv.value for kv in error.values}['plane'] in ('upper', 'lower')


def test_diagnostics_report_real_time_not_kept_as_warn(ros):
    """WARN with the achieved factor when real time is not kept."""
    from diagnostic_msgs.msg import DiagnosticArray
    arrays = ros.subscribe(DiagnosticArray, '/diagnostics')
    ros.subscribe_blocks('/rig/truth')
    name = SIM_HEALTH
    start_sim(ros, fast=False, pace_instruments=None, start='steady', real_time_factor=1e5, max_lag_s=0.2)
    ros.spin_until(lambda: any(s.level == b'\x01' for s in diagnostics_of(arrays, name)), 30, 'a WARN status')
    warn = next(s for s in diagnostics_of(arrays, name) if s.level == b'\x01')
    values = {kv.key: kv.value for kv in warn.values}
    assert 'real time not kept' in warn.message and 0.0 < float(values['real_time_factor_achieved']) < 1e5


def test_a_new_run_starts_as_a_node_just_started(ros):
    """A new value of ``run`` (set atomically with the run's parameters) starts the run again from time 0: the
    same parameters give the same truth, sample for sample, as the run before; dt, refused while a run is under
    way, is taken with a new run; a refused value leaves the run as it was."""
    from rcl_interfaces.srv import SetParametersAtomically
    events = ros.subscribe(RigEvent, '/rig/events', EVENTS_QOS)
    truth = ros.subscribe_blocks('/rig/truth')
    start_sim(ros, pace_instruments=False, start='steady', run_until_s=0.3, block_duration_s=0.05)
    setter = ros.node.create_client(SetParametersAtomically, '/rotor_sim/set_parameters_atomically')

    def set_atomically(**values):
        request = SetParametersAtomically.Request(parameters=[Parameter(k, value=v).to_parameter_msg()
                                                              for k, v in values.items()])
        return ros.call(setter, request, 30).result

    def run_to_the_end(count):
        ros.spin_until(lambda: sum(e.type == RigEvent.RUN_FINISHED for e in events) >= count, 60, f'run {count}')
        ros.spin_until(lambda: truth and end_time(truth[-1]) >= 0.3 - 1e-9, 60, 'the run\'s last block')

    run_to_the_end(1)
    first = list(truth)
    refused = set_atomically(dt=5e-5)
    assert not refused.successful and 'dt cannot change once the run has begun' in refused.reason
    refused = set_atomically(run=1, k=-5.0)
    assert not refused.successful and 'k' in refused.reason  # and the run stays as it was: no RUN_STARTED
    truth.clear()
    assert set_atomically(run=1).successful
    run_to_the_end(2)
    assert sum(e.type == RigEvent.RUN_STARTED for e in events) == 2
    assert [b.first_index for b in truth] == [b.first_index for b in first] and truth[0].first_index == 0
    assert all(a.header.stamp == b.header.stamp and bytes(a.data) == bytes(b.data) for a, b in zip(first, truth))
    truth.clear()
    assert set_atomically(run=2, dt=5e-5, speed_hz=50.0).successful
    run_to_the_end(3)
    assert truth[0].first_index == 0 and truth[0].header.stamp.sec == 0 and truth[0].header.stamp.nanosec == 0
    speed = samples(truth, 'speed_hz')
    assert speed[-1] == pytest.approx(50.0, rel=1e-3)
