"""Every campaign through the ROS graph with short durations (`./rig campaign NAME --quick`), as a user runs it:
the results' keys and values against the linearised model and the pure physics, the report's figures, no sample
lost; and `./rig analyze` of a recording gives the live results again."""
import json
import math
import os
import re
import subprocess
from pathlib import Path

import pytest
from harness import ROOT, next_domain_id

from mb_campaigns.cli import DEMO_CAMPAIGNS
from mb_sensors.models import InstrumentSettings, calibration_error
from mb_sim.linear import critical_speeds
from mb_sim.params import resolve_params
from mb_sim.steady import simulate


def rig_json(*args, timeout=600):
    env = dict(os.environ, ROS_DOMAIN_ID=str(next_domain_id()))
    out = subprocess.run([str(ROOT / 'rig'), *args, '--json'], capture_output=True, text=True, env=env,
                         timeout=timeout)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout)


@pytest.fixture(scope='session')
def campaign(tmp_path_factory):
    """``campaign(name)``: the results.json of ``./rig campaign NAME --quick``, run once per test session; the
    demo's campaigns all come from one ``./rig demo --quick`` (``campaign('demo')``: its whole output)."""
    runs: dict = {}

    def run(name):
        if name not in runs and (name == 'demo' or name in DEMO_CAMPAIGNS):
            runs['demo'] = rig_json('demo', '--quick', '--out', str(tmp_path_factory.mktemp('demo')))
            runs.update((doc['campaign'], doc) for doc in runs['demo']['campaigns'])
        if name not in runs:
            runs[name] = rig_json('campaign', name, '--quick', '--out', str(tmp_path_factory.mktemp(name)))
        return runs[name]
    return run


def test_demo_runs_its_campaigns_on_the_wang2005_preset_with_a_report_each(campaign):
    demo = campaign('demo')
    assert [doc['campaign'] for doc in demo['campaigns']] == list(DEMO_CAMPAIGNS)
    for doc in demo['campaigns']:
        check_common(doc, doc['campaign'])
        assert doc['preset'] == 'wang2005'
        assert doc['complete'] is True
    # one run folder each, and the index over them (rebuilt after each run)
    folders = {Path(doc['report']).parent for doc in demo['campaigns']}
    assert len(folders) == len(DEMO_CAMPAIGNS)
    index = (next(iter(folders)).parent / 'index.html').read_text()
    assert all(folder.name in index for folder in folders)


def torque_meter_reading(torque):
    """What the default torque meter reads for ``torque``: its systematic error is fixed by its seed."""
    meter = InstrumentSettings.defaults('torque_meter')
    gain_error, offset = calibration_error(meter.seed, meter.options['accuracy'], meter.range_max[0])
    return (1 + gain_error) * torque + offset


def check_common(doc, campaign_name):
    assert doc['campaign'] == campaign_name
    assert doc['dropped_samples'] == 0
    for key in ('results', 'recording', 'report', 'params', 'assumed', 'reported_values'):
        assert key in doc, key
    assert Path(doc['recording']).is_file()
    report = Path(doc['report'])
    html = report.read_text()
    figures = re.findall(r'src="(figures/[^"]+\.png)"', html)
    assert 'figures/campbell.png' in figures
    for fig in figures:
        png = report.parent / fig
        assert png.is_file() and png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n', fig
    assert 'l3' in doc['assumed'] and 'ASSUMED' in html  # assumed parameters are flagged
    return html, figures


def test_impulse(campaign):
    doc = campaign('impulse')
    html, figures = check_common(doc, 'impulse')
    damping = doc['results']['damping']
    for key in ('zeta', 'fn_hz', 'k_n_per_m', 'c_ns_per_m'):
        assert damping[key] is not None and damping[key] > 0, key
    cases = {c['label']: c for c in damping['cases']}
    sliding = cases['sliding pivot (mu = 0)']
    # the dissertation's identification, valid with the pivot free to slide: the linear 'sliding' model
    assert sliding['linear']['pivot'] == 'sliding'
    assert sliding['zeta'] == pytest.approx(sliding['linear']['zeta'], rel=0.05)
    assert sliding['fn_hz'] == pytest.approx(sliding['linear']['fn_hz'], rel=0.01)
    # k = m wn^2 and c = 2 zeta m wn with the rotor mass, as the dissertation does
    m = doc['params']['m']
    wn = 2 * math.pi * sliding['fn_hz']
    assert sliding['k_n_per_m'] == pytest.approx(m * wn ** 2, rel=1e-6)
    assert sliding['c_ns_per_m'] == pytest.approx(2 * sliding['zeta'] * m * wn, rel=1e-6)
    damper = cases['damper, sliding pivot (mu = 0)']
    assert damper['preset'] == 'wang2005_damper'
    assert damper['zeta'] == pytest.approx(damper['linear']['zeta'], rel=0.05)
    # with pivot friction the rotor rocks about the pivot: a different, lower mode than the sliding one
    friction = cases['pivot friction (mu = 0.01, Table 2-1)']
    assert friction['fn_hz'] < 0.75 * sliding['fn_hz']
    assert any('impulse' in f and 'decay' in f for f in figures)
    rows = {r['quantity']: r for r in doc['reported_values']}
    assert any(r['dissertation'] == 23.5 for r in rows.values())


def steady_rro_um(params):
    return simulate(params, duration_s=1.0, start='steady').to_dict()['rro_um']


def test_runout_matches_the_physics_alone(campaign):
    doc = campaign('runout')
    check_common(doc, 'runout')
    runout = doc['results']['runout']
    for key in ('rro_um', 'rro_x_um', 'rro_y_um'):
        assert runout[key] > 0
    assert set(runout['harmonics_um']) >= {'1X', '2X', '3X'}
    # through the laser (0.5 um steps dithered by its noise, the DAQ filter at 5 kHz), the tachometer and the
    # analysis, the RRO of the model alone within 1 %
    assert runout['rro_um'] == pytest.approx(steady_rro_um(doc['params']), rel=0.01)
    assert runout['harmonics_um']['2X'] < 0.01 * runout['harmonics_um']['1X']  # no 2X source in the model


def test_umf_campaign_shows_2x_and_3x_as_the_physics_gives(campaign):
    doc = campaign('umf-4x4')
    check_common(doc, 'umf-4x4')
    params = doc['params']
    assert params['umf_2x'] > 0 and params['umf_3x'] > 0
    measured = doc['results']['runout']['harmonics_x_um']
    alone = simulate(params, duration_s=1.0, start='steady')
    # through the laser (0.5 um resolution, noise) and the synchronous average: the model's own 0-pk 2X / 3X
    # along X within 10 %, each well above the no-UMF level (under 1 % of 1X, test_runout_matches_the_physics_alone)
    for order in (2, 3):
        assert measured[f'{order}X'] == pytest.approx(alone.harmonics_x_m[order] * 1e6, rel=0.10)
        assert measured[f'{order}X'] > 0.02 * measured['1X']


def test_speed_sweep_rro_falls_with_speed(campaign):
    doc = campaign('speed-sweep')
    check_common(doc, 'speed-sweep')
    runout = doc['results']['runout']
    assert runout['speeds_rpm'] == pytest.approx([3000, 4500, 6000])
    rro = runout['rro_um']
    assert rro[0] > rro[1] > rro[2]
    for speed, value in zip(runout['speeds_rpm'], rro):
        params = resolve_params('wang2005', {'speed_hz': speed / 60.0})
        assert value == pytest.approx(steady_rro_um(params), rel=0.01)


def test_unbalance_sweep_rro_grows_with_unbalance(campaign):
    doc = campaign('unbalance-sweep')
    check_common(doc, 'unbalance-sweep')
    runout = doc['results']['runout']
    assert runout['U_kg_m'] == pytest.approx([1e-6, 2e-6, 3e-6])
    rro = runout['rro_um']
    assert rro[0] < rro[1] < rro[2]
    per_unbalance = [r / u for r, u in zip(rro, runout['U_kg_m'])]
    assert max(per_unbalance) / min(per_unbalance) < 1.1  # about proportional (a linear response)


def test_friction_curve_is_the_model_loss(campaign):
    doc = campaign('friction')
    check_common(doc, 'friction')
    friction = doc['results']['friction']
    p = doc['params']
    normal = p['m'] * p['g'] + p['Fa']
    for rpm, torque in zip(friction['speeds_rpm'], friction['torques_nm']):
        loss = 2.0 / 3.0 * p['mu'] * normal * p['a_c'] + p['b_v'] * 2 * math.pi * rpm / 60.0
        # the meter's noise over 500 samples: ~0.1 %; its systematic error (within 1e-5 N m) as its seed fixes it
        assert torque == pytest.approx(torque_meter_reading(loss), rel=0.05), rpm
    assert friction['slope_nm_per_rpm'] == pytest.approx(p['b_v'] * 2 * math.pi / 60.0, rel=0.3)
    assert friction['ratio_to_reference'] < 1.0  # below the ball-bearing motor, as Fig. 2-16 shows


def test_run_up_peaks_near_the_critical_speed(campaign):
    doc = campaign('run-up')
    check_common(doc, 'run-up')
    run_up = doc['results']['run_up']
    critical = critical_speeds(doc['params'], max_speed_hz=100.0)[0] * 60.0
    assert run_up['linear_critical_speeds_rpm'][0] == pytest.approx(critical)
    # a ramp passes the resonance before the response has built up: the peak comes late, never early
    assert critical * 0.98 < run_up['peak_speed_rpm'] < critical * 1.3


# what each kind of recording holds results of: the others are not compared (None), not "equal"
HELD = {'impulse': {'damping': True, 'runout': None, 'friction': None},
        'speed-sweep': {'damping': None, 'runout': True, 'friction': True},
        'friction': {'damping': None, 'runout': True, 'friction': True}}


@pytest.mark.parametrize('name', sorted(HELD))
def test_analyze_replays_to_the_live_results(name, campaign):
    """Every result of the live run again, point by point: in the multi-point recordings an event that overtook
    the last blocks of a point (another topic) used to end its record early and lose the first RRO."""
    doc = campaign(name)
    replayed = rig_json('analyze', doc['recordings'][0], '--no-report')  # (the report: test_analysis_report)
    # on a failure: the records of each side (a result missing from the recording, or one made differently)
    assert replayed['replay_equals_live'] == HELD[name], {side: {k: (v.get('records'), v.get('all') or v.get('zeta'))
                                                                 for k, v in replayed[side].items() if k != 'points'}
                                                          for side in ('results', 'live')}
    assert replayed['dropped_samples'] == 0
    if name == 'impulse':
        live = doc['results']['damping']['cases'][0]
        assert replayed['results']['damping']['zeta'] == live['zeta']
    else:
        assert replayed['results']['runout']['records'] == replayed['live']['runout']['records'] > 1


def test_mmb_beside_the_ball_bearing_motor(campaign):
    doc = campaign('mmb')
    html, figures = check_common(doc, 'mmb')
    assert doc['presets'] == ['mmb_ch5', 'mbb_ch5']
    comparison = doc['results']['motors']
    motors = comparison['motors']
    for label in ('MMB', 'MBB'):
        housing = motors[label]['housing_vibration']
        for key in ('pkpk_mg', 'zero_pk_1x_mg', 'rms_mg'):
            assert housing[key] > 0, (label, key)
        # a 1X sinusoid: pk-pk = 2 x 0-pk = 2 sqrt(2) x RMS
        assert housing['pkpk_mg'] == pytest.approx(2 * housing['zero_pk_1x_mg'], rel=0.01)
        assert housing['rms_mg'] == pytest.approx(housing['zero_pk_1x_mg'] / math.sqrt(2), rel=0.01)
        friction = motors[label]['friction']
        assert len(friction['speeds_rpm']) == 3
        for torque, model in zip(friction['torques_nm'], friction['model_torque_nm']):
            # the meter's noise over 500 samples of a quick plateau: 5e-8 N m standard error; its systematic
            # error (within 1e-5 N m) as its seed fixes it
            assert torque == pytest.approx(torque_meter_reading(model), abs=2e-6), label
    # same unbalance, both below their first critical speed: the soft magnetic bearings amplify U W^2 by
    # 1 / (1 - m W^2 / 2k) = 1.022, the ball bearings by 1.000, so the MMB housing vibrates about 2 % more
    p = resolve_params('mmb_ch5')
    w = 2 * math.pi * p['speed_hz']
    expected = 100.0 * (1.0 - 1.0 / (1.0 - p['m'] * w ** 2 / (2 * p['k'])))
    assert comparison['lower_pct']['pkpk'] == pytest.approx(expected, abs=0.3)
    assert comparison['dissertation_lower_pct'] == 21.0
    # Palmgren on two 681 bearings gives less than the MMB pivot's (2/3) mu N a_c
    rated = comparison['friction_1850_nm']
    assert rated['MBB'] < rated['MMB'] < 1.93e-4
    rows = {r['quantity']: r for r in doc['reported_values']}
    lower = next(r for q, r in rows.items() if q.startswith('radial vibration of the MMB motor below'))
    assert lower['dissertation'] == 21.0 and lower['rig'] == pytest.approx(comparison['lower_pct']['pkpk'])
    assert 'figures/motors.png' in figures and 'MMB vs MBB' in html


def test_analyze_replays_a_recording_in_blocks_of_0_1_s(tmp_path):
    """A run in blocks of 0.1 s, longer than the replay's pacing window (0.05 s), replays into fresh analysis nodes
    to the live results with nothing lost (the replay used to wait forever for the first blocks)."""
    from mb_interfaces.msg import SampleBlock
    from rclpy.serialization import deserialize_message

    from mb_campaigns.replay_analysis import analyze_recording
    from mb_campaigns.runner import CampaignRunner, load_campaign
    from mb_recording.reader import read_recording
    campaign = load_campaign('impulse')
    campaign['runs'] = [dict(campaign['runs'][0], points=campaign['runs'][0]['points'][:1])]
    env = dict(os.environ, ROS_DOMAIN_ID=str(next_domain_id()))
    runner = CampaignRunner(campaign, tmp_path, 'wang2005', {}, quick=True, env=env, say=lambda text: None,
                            block_duration_s=0.1)
    (point,) = runner.run()
    assert point.result is not None and point.result['status'] == 0
    (recording,) = runner.sessions[0]['recordings']
    # the second block: the first is shorter by the DAQ filter's delay
    second = [m for m in read_recording(recording) if m.topic == '/sensors/accelerometer'][1]
    block = deserialize_message(second.data, SampleBlock)
    assert block.samples_per_channel / block.sample_rate_hz == pytest.approx(0.1)
    replayed = analyze_recording(Path(recording), say=lambda text: None, env=env)
    assert replayed['replay_equals_live'] == {'damping': True, 'runout': None, 'friction': None}
    assert replayed['dropped_samples'] == 0
    assert replayed['results']['damping']['zeta'] == point.result['zeta']


OWN_SECTIONS = {  # campaign -> (section id, figures of its own)
    'bias-magnet': ('bias-magnet', ('bias_magnet_runout.png', 'runout_1_orders.png', 'runout_2_orders.png')),
    'fan': ('fan', ('fan_axial_force.png', 'runout_orders.png')),
    'umf-4x4': ('umf-4x4', ('umf_orders.png', 'runout_orders.png')),
    'mmb': ('mmb', ('motors.png', 'mmb_runout.png')),
}


@pytest.mark.parametrize('name', sorted(OWN_SECTIONS))
def test_report_has_the_procedures_own_section_and_figures(name, campaign):
    doc = campaign(name)
    html, figures = check_common(doc, name)
    anchor, own = OWN_SECTIONS[name]
    assert f'<h2 id="{anchor}">' in html
    assert 'not one the report knows' not in html
    report_dir = Path(doc['report']).parent
    for fig in own:
        assert f'figures/{fig}' in figures, fig
        assert (report_dir / 'figures' / fig).stat().st_size > 1000, fig
    # the section lies between the reported values and the Campbell diagram, as every procedure's does
    assert html.index('Reported values') < html.index(f'id="{anchor}"') < html.index('Campbell diagram')


def test_bias_magnet_ratio_is_of_the_two_runs(campaign):
    doc = campaign('bias-magnet')
    with_magnet, without = doc['results']['runout']['points']
    ratio = doc['results']['bias_magnet']['ratio_pct']
    assert ratio == pytest.approx(100.0 * with_magnet['rro_um'] / without['rro_um'])
    row = next(r for r in doc['reported_values'] if r['dissertation'] == 89.0)
    assert row['rig'] == pytest.approx(ratio)
    # the base accelerometer per point, and its with / without ratio of the same two points
    base = doc['results']['bias_magnet']['base']
    assert base['ratio_pkpk_pct'] == pytest.approx(100.0 * with_magnet['base_vibration']['radial']['pkpk_mg']
                                                   / without['base_vibration']['radial']['pkpk_mg'])
    assert [p['net_axial_force_n'] for p in doc['results']['bias_magnet']['fig_4_5']] == [-2.981, -4.804, -6.803]


def test_fan_carries_the_base_vibration_of_its_point_and_of_the_four_motors(campaign):
    doc = campaign('fan')
    point = doc['results']['runout']['base_vibration']
    assert {'radial', 'axial'} <= set(point) and {'pkpk_mg', '1x_0pk_mg'} <= set(point['axial'])
    motors = doc['results']['fan']['motors']
    assert list(motors) == ['M1P', 'M1', 'M4P', 'M4']
    # the graph point is motor M4 (fan_ch6): its radial 1X is the M4 model run's, to the instrument's noise
    assert point['radial']['1x_0pk_mg'] == pytest.approx(motors['M4']['base_vibration']['radial']['1x_0pk_mg'],
                                                         rel=0.02)


def test_umf_model_alone_in_the_results_is_what_the_bench_measures(campaign):
    doc = campaign('umf-4x4')
    bench, model = doc['results']['runout']['harmonics_x_um'], doc['results']['umf_model']['harmonics_x_um']
    for order in ('2X', '3X'):
        assert bench[order] == pytest.approx(model[order], rel=0.10)


@pytest.mark.parametrize('name', ['impulse', 'runout', 'speed-sweep', 'friction'])
def test_analyze_in_text_mode_prints_what_its_json_holds(name, campaign):
    """`./rig analyze REC` without --json, on each kind of recording: exit 0 and a line per result."""
    doc = campaign(name)
    env = dict(os.environ, ROS_DOMAIN_ID=str(next_domain_id()))
    out = subprocess.run([str(ROOT / 'rig'), 'analyze', doc['recordings'][0], '--no-report'], capture_output=True,
                         text=True, env=env, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    assert 'replay equals live' in out.stdout  # (equality itself: test_analyze_replays_to_the_live_results)
    expected = {'impulse': 'damping estimate 1  zeta', 'runout': 'RRO', 'speed-sweep': 'RRO',
                'friction': 'friction line'}[name]
    assert expected in out.stdout, out.stdout


def test_view_topics_written_beside_the_recording_on_request(tmp_path):
    """`--view-topics`: each recording's instrument samples as the live view's /view/* channels, in a file of their
    own beside the recording, as many per second as the view rate keeps."""
    from mcap.reader import make_reader
    doc = rig_json('campaign', 'runout', '--quick', '--view-topics', '--out', str(tmp_path))
    (view,) = doc['view_recordings']
    with open(view, 'rb') as stream:
        summary = make_reader(stream).get_summary()
    counts = {summary.channels[c].topic: n for c, n in summary.statistics.channel_message_counts.items()}
    assert {'/view/laser_displacement', '/view/accelerometer', '/view/tachometer'} <= set(counts)
    span_s = doc['windows'][-1]['t_end_s']
    assert counts['/view/laser_displacement'] == pytest.approx(200.0 * span_s, rel=0.05)  # 200 Hz of 10 kHz


def recorded(recording):
    """What a recording holds of a run, whatever its blocks' sizes: each instrument's samples by channel, and the
    events and analysis results in order (stamp, type or status, description or summary value)."""
    import numpy as np
    from mb_interfaces.msg import RigEvent, RunoutHarmonics, SampleBlock
    from rclpy.serialization import deserialize_message

    from mb_recording.reader import read_recording
    blocks, events, results = {}, [], []
    for m in read_recording(recording):
        if m.topic.startswith('/sensors/'):
            blocks.setdefault(m.topic, []).append(deserialize_message(m.data, SampleBlock))
        elif m.topic == '/rig/events':
            e = deserialize_message(m.data, RigEvent)
            events.append((e.header.stamp.sec, e.header.stamp.nanosec, e.type, e.description))
        elif m.topic == '/analysis/runout':
            r = deserialize_message(m.data, RunoutHarmonics)
            results.append((r.header.stamp.sec, r.header.stamp.nanosec, r.status, r.rro_pkpk_m))
    samples_by_topic = {}
    for topic, msgs in blocks.items():
        msgs.sort(key=lambda b: b.first_index)
        samples_by_topic[topic] = (msgs[0].first_index, np.concatenate(
            [np.frombuffer(b.data, dtype=np.float64).reshape(-1, b.samples_per_channel) for b in msgs], axis=1))
    return samples_by_topic, events, results


def test_a_campaign_on_the_warm_graph_gives_what_a_graph_of_its_own_gives(campaign, tmp_path):
    """The demo runs its campaigns on one graph (each run starts on the processes of the run before): its runout,
    after the impulse campaign's two runs on another preset, is the runout campaign run on a graph of its own,
    number for number, and so is its recording: every instrument's samples, the events and the results."""
    import numpy as np
    warm = campaign('runout')  # from the demo, the third run on its graph
    cold = rig_json('campaign', 'runout', '--quick', '--out', str(tmp_path))
    assert warm['results'] == cold['results']
    assert warm['windows'] == cold['windows'] and warm['dropped_samples'] == cold['dropped_samples'] == 0
    warm_samples, warm_events, warm_results = recorded(warm['recording'])
    cold_samples, cold_events, cold_results = recorded(cold['recording'])
    assert sorted(warm_samples) == sorted(cold_samples) and len(warm_samples) == 6
    for topic, (first, data) in cold_samples.items():
        assert warm_samples[topic][0] == first == 0, topic
        np.testing.assert_array_equal(warm_samples[topic][1], data, err_msg=topic)
    assert warm_events == cold_events and warm_results == cold_results and len(cold_results) >= 1
