"""Synthetic instrument streams with known answers, for the graph tests: sample blocks, rig events, and the hammer
test of a single-degree-of-freedom oscillator (scipy.signal.lsim, independent of the rig's model)."""
import array
import math

import numpy as np
from mb_interfaces.msg import RigEvent, SampleBlock
from scipy import signal

from mb_rig_common.stamps import set_stamp_s, stamp_s  # noqa: F401 (stamp_s: for the tests)


def sample_block(sensor: str, channels: dict, rate: float, first_index: int) -> SampleBlock:
    """One SampleBlock of the given channels starting at sample first_index (time first_index / rate)."""
    names = list(channels)
    n = len(channels[names[0]])
    msg = SampleBlock(sensor=sensor, sample_rate_hz=rate, first_index=first_index, channel_names=names,
                      units=['-'] * len(names), samples_per_channel=n, resolution=[0.0] * len(names))
    set_stamp_s(msg.header.stamp, first_index / rate)
    msg.data = array.array('d', np.concatenate([np.asarray(channels[c], dtype=float) for c in names]).tobytes())
    return msg


def rig_event(kind: int, t: float, value: float = 0.0, **details) -> RigEvent:
    msg = RigEvent(type=kind, source='/test', description='synthetic', value=value, keys=list(details),
                   values=[str(v) for v in details.values()])
    set_stamp_s(msg.header.stamp, t)
    return msg


def blocks_of(topic: str, sensor: str, channels: dict, rate: float, block: int, skip: set = frozenset()):
    """(start time, topic, block) items cutting the channels into blocks; block numbers in ``skip`` are lost."""
    n = len(next(iter(channels.values())))
    items = []
    for k, i0 in enumerate(range(0, n, block)):
        if k not in skip:
            items.append((i0 / rate, topic, sample_block(sensor, {c: v[i0:i0 + block] for c, v in channels.items()},
                                                         rate, i0)))
    return items


# the oscillator of the damping tests
FS = 10_000.0
FN, ZETA, MASS = 23.8, 0.05, 0.071


def sdof_hammer_test(t_impulse: float, duration_s: float, noise: float = 1e-3, seed: int = 0):
    """Hammer force (half-sine, 0.5 N over 1 ms) and the acceleration of a single-degree-of-freedom oscillator."""
    t = np.arange(int(duration_s * FS)) / FS
    pulse = (t >= t_impulse) & (t < t_impulse + 1e-3)
    force = np.where(pulse, 0.5 * np.sin(math.pi * (t - t_impulse) / 1e-3), 0.0)
    wn = 2 * math.pi * FN
    system = signal.StateSpace([[0.0, 1.0], [-wn**2, -2 * ZETA * wn]], [[0.0], [1.0 / MASS]],
                               [[-wn**2, -2 * ZETA * wn]], [[1.0 / MASS]])
    _, accel, _ = signal.lsim(system, force, t)
    accel = accel + np.random.default_rng(seed).normal(0.0, noise, t.size)
    return t, force, accel


def damping_items(t_impulse=0.2, duration_s=2.5, skip=frozenset(), event=True):
    t, force, accel = sdof_hammer_test(t_impulse, duration_s)
    items = blocks_of('/sensors/accelerometer', 'accelerometer', {'x': accel, 'y': 0.0 * accel}, FS, 500, skip)
    items += blocks_of('/sensors/hammer_force', 'hammer_force', {'force': force}, FS, 500)
    if event:
        items.append((t_impulse, None, rig_event(RigEvent.IMPULSE_APPLIED, t_impulse, 3.2e-4,
                                                 start_s=f'{t_impulse:.9f}')))
    return items


