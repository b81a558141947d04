"""The DAQ chain on the running bench: rotor_sim on the wang2005 preset, spinning steadily at 60.5 Hz, and three
accelerometer nodes (noise and resolution 0) at 100 Hz, 1 kHz and 10 kHz on rotor_sim's default 20 kHz truth (ratios
200, 20 and 2: each through the DAQ's decimation filter)."""
import math

import numpy as np
from harness import ROOT
from mb_interfaces.msg import RigEvent, SampleBlock

from mb_rig_common.qos import EVENT_QOS
from mb_sensors.models import GRAVITY, InstrumentSettings

PRESET = 'src/mb_sim/config/wang2005.yaml'
RATES = {'accel_100': 100.0, 'accel_1k': 1000.0, 'accel_10k': 10_000.0}
SPEED_HZ = 60.5
RUN_S = 5.0
# past the ICP high-pass's start (time constant 0.32 s) and before the last 0.3 s, which the 100 Hz filter gives
# out at the end of the run with the last truth sample held
WINDOW_S = (2.5, 4.6)


def record(blocks, channel):
    """Times (the stamps: the instants the samples represent) and values of one channel; no sample missing."""
    for a, b in zip(blocks, blocks[1:]):
        assert b.first_index == a.first_index + a.samples_per_channel, (a.first_index, b.first_index)
    c = list(blocks[0].channel_names).index(channel)
    t = np.concatenate([b.header.stamp.sec + b.header.stamp.nanosec * 1e-9 + np.arange(b.samples_per_channel)
                        / b.sample_rate_hz for b in blocks])
    y = np.concatenate([np.frombuffer(b.data, dtype=np.float64).reshape(-1, b.samples_per_channel)[c]
                        for b in blocks])
    inside = (t >= WINDOW_S[0]) & (t < WINDOW_S[1])
    return t[inside], y[inside]


def one_x(t, y, tau):
    """Least-squares A exp(j phi) of A sin(2 pi 1X t + phi), beside a constant and the ICP's decaying start."""
    w = 2 * np.pi * SPEED_HZ * t
    basis = np.column_stack([np.sin(w), np.cos(w), np.ones_like(t), np.exp(-t / tau)])
    (a, b, _, _), *_ = np.linalg.lstsq(basis, y, rcond=None)
    return complex(a, b)


def test_accelerometer_daq_chain_on_the_bench(ros):
    events = ros.subscribe(RigEvent, '/rig/events', EVENT_QOS)
    truth = ros.subscribe_blocks('/rig/truth')  # paces the simulation with this test
    accel = {name: ros.subscribe(SampleBlock, f'/sensors/{name}') for name in RATES}
    for name, rate in RATES.items():
        ros.start('mb_sensors', 'accelerometer', '--ros-args', '-r', f'/sensors/accelerometer:=/sensors/{name}',
                  params={'use_sim_time': True, 'sample_rate_hz': rate, 'noise_density': 0.0, 'resolution': 0.0},
                  node_name=name)
    pace_with = '[' + ','.join([f'/{name}' for name in RATES] + [ros.name]) + ']'
    ros.start('mb_sim', 'rotor_sim', params={'mode': 'fast', 'pace_with': pace_with, 'start': 'steady',
                                             'speed_hz': SPEED_HZ, 'run_until_s': RUN_S},
              params_file=ROOT / PRESET)

    def end_s(blocks):
        b = blocks[-1]
        return b.header.stamp.sec + b.header.stamp.nanosec * 1e-9 + b.samples_per_channel / b.sample_rate_hz

    ros.spin_until(lambda: any(e.type == RigEvent.RUN_FINISHED for e in events)
                   and all(blocks and end_s(blocks) >= RUN_S - 1e-9 for blocks in accel.values()), 180,
                   'the run, and every accelerometer sample up to its end')

    corner = InstrumentSettings.defaults('accelerometer').options['highpass_hz']
    tau = 1 / (2 * np.pi * corner)
    # the truth's specific force along the sensor's x axis, tilting with the rotor: a_x - g sin(tilt_y) to second
    # order in the small tilts, through the ICP high-pass H(f) = j f/fc / (1 + j f/fc)
    t, accel_x = record(truth, 'accel_x')
    _, tilt_y = record(truth, 'tilt_y')
    ratio = SPEED_HZ / corner
    expected = one_x(t, accel_x - GRAVITY * np.sin(tilt_y), tau) * (1j * ratio / (1 + 1j * ratio))
    measured = {name: one_x(*record(blocks, 'x'), tau) for name, blocks in accel.items()}

    for name in ('accel_1k', 'accel_10k'):
        assert abs(20 * math.log10(abs(measured[name] / expected))) < 0.1, name
        assert abs(math.degrees(np.angle(measured[name] / expected))) < 1.0, name
    # 60.5 Hz is above the 100 Hz instrument's Nyquist frequency: rejected, not aliased to 39.5 Hz
    assert abs(measured['accel_100']) < 1e-4 * abs(measured['accel_10k'])
