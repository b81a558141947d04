"""A bench data set as a physical bench's acquisition would write it, from a run of the rig's model.

For trying ``./rig import`` and ``./rig calibrate`` without a bench, and for checking them against known
parameters: the rotor model (:mod:`mb_sim.simulation`) runs the test points, the rig's instrument chains
(:mod:`mb_sensors.models`, datasheet noise and resolution) measure them, and the samples are written in the
units an acquisition keeps (the accelerometer in g, the hammer in mV of a 2.25 mV/N load cell, the laser in um,
the keyphasor as a 0-5 V pulse with 20 mV RMS of noise): an impulse point as CSV, the runout points as NI TDMS
(npTDMS), with the manifest that maps them to the rig's channels.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from mb_sensors.models import GRAVITY, INSTRUMENTS, InstrumentChain, InstrumentSettings, measure_record
from mb_sim.simulation import RotorSimulation

TRUTH_RATE_HZ = 20_000.0  # rotor_sim's truth rate: the DAQ's decimation filter anti-aliases its 10 kHz
DAQ_RATE_HZ = 10_000.0  # one rate for every channel of the acquisition
HAMMER_MV_PER_N = 2.25
PULSE_V = 5.0
PULSE_NOISE_V = 0.02


def _measure(instrument: str, block, seed: int, rate_hz: float = DAQ_RATE_HZ) -> np.ndarray:
    """The instrument's record of a truth block at the acquisition's rate, datasheet noise and resolution."""
    settings = InstrumentSettings.defaults(instrument)
    settings.seed, settings.sample_rate_hz = seed, rate_hz
    chain = InstrumentChain(INSTRUMENTS[instrument], settings, TRUTH_RATE_HZ)
    return measure_record(chain, np.vstack([block[name] for name in chain.source_channels]))


def write_bench_set(folder: str | Path, params: dict, speeds_rpm=(3000.0, 4500.0, 6000.0), record_s: float = 1.0,
                    decay_s: float = 2.5, pre_s: float = 0.2, hammer_peak_n: float = 0.5, seed: int = 7) -> Path:
    """Write the data files and ``manifest.yaml`` of an impulse point at rest and runout points; the manifest.

    ``params`` is a full parameter set (:func:`mb_sim.params.resolve_params`); the impulse point runs with the
    pivot free to slide (``mu = 0``), as the dissertation's identification assumes, and says so in its ``set``.
    """
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    n_pre, n_decay = int(round(pre_s * TRUTH_RATE_HZ)), int(round(decay_s * TRUTH_RATE_HZ))
    sim = RotorSimulation({**params, 'mu': 0.0}, start='rest')
    before = sim.advance(n_pre, TRUTH_RATE_HZ)
    sim.fire_hammer(peak_force_n=hammer_peak_n, duration_s=1e-3)
    after = sim.advance(n_decay, TRUTH_RATE_HZ)
    block = {k: np.concatenate([before[k], after[k]]) for k in before.data}
    accel = _measure('accelerometer', block, seed)
    force = _measure('hammer_force', block, seed + 1)[0]
    t = np.arange(accel.shape[1]) / DAQ_RATE_HZ + 0.1  # the acquisition's clock started 0.1 s earlier
    lines = ['# bench: mb-rig model run through the rig instrument chains', '# accelerometer: 100 mV/g ICP',
             f'# hammer: {HAMMER_MV_PER_N} mV/N', 'time_s,accel_x_g,accel_y_g,hammer_mv']
    lines += [f'{a:.6f},{b:.8g},{c:.8g},{d:.6g}' for a, b, c, d in
              zip(t, accel[0] / GRAVITY, accel[1] / GRAVITY, force * HAMMER_MV_PER_N)]
    (folder / 'hammer_at_rest.csv').write_text('\n'.join(lines) + '\n')
    points = [{'label': 'hammer at rest', 'kind': 'impulse', 'speed_rpm': 0, 'set': {'mu': 0.0}, 'files': [
        {'path': 'hammer_at_rest.csv', 'instrument': 'accelerometer',
         'columns': {'time': 'time_s', 'x': 'accel_x_g', 'y': 'accel_y_g'}, 'scale': {'x': GRAVITY, 'y': GRAVITY}},
        {'path': 'hammer_at_rest.csv', 'instrument': 'hammer_force', 'columns': {'time': 'time_s', 'force':
                                                                                 'hammer_mv'},
         'scale': {'force': 1.0 / HAMMER_MV_PER_N}}]}]
    from nptdms import ChannelObject, GroupObject, RootObject, TdmsWriter

    n_record = int(round(record_s * TRUTH_RATE_HZ))
    for k, rpm in enumerate(speeds_rpm):
        sim = RotorSimulation({**params, 'speed_hz': rpm / 60.0}, start='steady')
        block = sim.advance(n_record, TRUTH_RATE_HZ).data
        laser = _measure('laser_displacement', block, seed + 10 + k)
        tacho = _measure('tachometer', block, seed + 20 + k)
        pulse = tacho[2] * PULSE_V + rng.normal(0.0, PULSE_NOISE_V, tacho.shape[1])
        name = f'runout_{rpm:.0f}rpm.tdms'
        props = {'wf_increment': 1.0 / DAQ_RATE_HZ, 'wf_start_offset': 0.0}
        with TdmsWriter(str(folder / name)) as writer:
            writer.write_segment([
                RootObject(properties={'bench': 'mb-rig model run', 'speed_rpm': float(rpm)}),
                GroupObject('laser', properties={'sensor': 'laser displacement, 0.5 um resolution'}),
                ChannelObject('laser', 'x', laser[0] * 1e6, properties={**props, 'unit_string': 'um'}),
                ChannelObject('laser', 'y', laser[1] * 1e6, properties={**props, 'unit_string': 'um'}),
                ChannelObject('tach', 'keyphasor', pulse, properties={**props, 'unit_string': 'V'})])
        points.append({'label': f'{rpm:.0f} rpm', 'kind': 'runout', 'speed_rpm': float(rpm), 'files': [
            {'path': name, 'instrument': 'laser_displacement', 'columns': {'x': 'laser/x', 'y': 'laser/y'},
             'scale': {'x': 1e-6, 'y': 1e-6}},
            {'path': name, 'instrument': 'tachometer', 'columns': {'pulse': 'tach/keyphasor'}}]})
    manifest = folder / 'manifest.yaml'
    manifest.write_text(yaml.safe_dump({'name': 'bench-model', 'mass_kg': float(params['m']), 'points': points},
                                       sort_keys=False))
    return manifest

