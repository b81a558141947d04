"""`./rig campaign faults --quick`: every fault injected on the healthy rig, what the vibration monitor caught, its
latency and the false alarms, as a user runs it."""
import json
import os
import subprocess

from harness import ROOT, next_domain_id


def test_faults_campaign_quick(tmp_path):
    env = dict(os.environ, ROS_DOMAIN_ID=str(next_domain_id()))
    out = subprocess.run([str(ROOT / 'rig'), 'campaign', 'faults', '--quick', '--out', str(tmp_path), '--json'],
                         capture_output=True, text=True, env=env, timeout=300)
    assert out.returncode == 0, out.stderr[-3000:]
    results = json.loads(out.stdout)['results']
    faults = {f['name']: f for f in results['faults']}
    assert len(faults) == 14 and all(f['status'] == 'ok' for f in faults.values())
    for f in faults.values():
        assert set(f) >= {'name', 'caught', 'latency_s', 'caught_by'}
        assert (f['latency_s'] is None) == (not f['caught'])
    # the mechanical faults by the vibration figures, within two windows of 0.5 s of their onset
    for name in ('unbalance step', 'unbalance growth', 'pivot wear', 'bearing stiffness loss',
                 'stiffness loss in one plane', 'rub at the touchdown ring', 'stator loosening'):
        assert faults[name]['caught'] and 0 < faults[name]['latency_s'] <= 1.0, faults[name]
        assert faults[name]['expect'] == 'vibration'
    # a 30 % loss of bearing stiffness takes the bearing force's 1X down by a third at 60.5 Hz (above the 23.5 Hz
    # critical speed it goes as 1 / (r^2 - 1)), the pivot friction's part of the base force stays: a change vector
    # of about 18 % of the base's 1X, outside the 1X acceptance region (10 % of the baseline amplitude here)
    assert faults['bearing stiffness loss']['caught_by'] == ['1X']
    # the loosened mount brings its resonance from 79.6 to 66.6 Hz, towards the running speed: the base 1X rises
    assert faults['stator loosening']['caught_by'] == ['1X']
    # a bearing plane 30 % softer along Y turns the Y 1X by about 4 degrees against X: the orbit check (vibration);
    # the balance moves too (x1.06), but a gain change would not turn the phase
    assert faults['stiffness loss in one plane']['caught_by'] == ['orbit']
    # the ring closed to 14 um: both planes rub, the contact forces reach the base through the bearings
    assert '1X' in faults['rub at the touchdown ring']['caught_by']
    assert '1X' in faults['unbalance step']['checks_fired']
    # the instrument faults by the sensor-health check of their own kind
    for name, check in (('accelerometer dropout', 'gap'), ('accelerometer stuck', 'stuck'),
                        ('accelerometer saturation', 'saturation'), ('accelerometer bias drift', 'bias'),
                        ('accelerometer spikes', 'spikes'), ('mains pick-up', 'mains'),
                        ('accelerometer gain change', 'balance')):
        assert faults[name]['caught'] and check in faults[name]['caught_by'], faults[name]
        assert faults[name]['expect'] == 'sensor'
    # a gain change of the X channel alone: the X/Y balance of the 1X (a sensor check) moves by it; the 1X vector of
    # X fires too, as it must (one accelerometer: its own X reading did change)
    assert 'balance' in faults['accelerometer gain change']['checks_fired']
    assert 'orbit' not in faults['accelerometer gain change']['checks_fired']  # a gain leaves the X-Y phase
    assert results['false_alarms'] == 0
    # the report's trend figure of the monitor over the campaign
    assert list(tmp_path.glob('*/figures/faults_monitor_trend.png'))
    report = next(tmp_path.glob('*/report.html')).read_text()
    assert 'The replay of the recording raises the' in report and 'What the monitor misses' in report
