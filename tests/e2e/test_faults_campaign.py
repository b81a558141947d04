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
    assert len(faults) == 11 and all(f['status'] == 'ok' for f in faults.values())
    for f in faults.values():
        assert set(f) >= {'name', 'caught', 'latency_s'}
        assert (f['latency_s'] is None) == (not f['caught'])
    # the mechanical faults by the vibration figures, within two windows of 0.5 s of their onset
    for name in ('unbalance step', 'unbalance growth', 'pivot wear'):
        assert faults[name]['caught'] and 0 < faults[name]['latency_s'] <= 1.0, faults[name]
        assert faults[name]['expect'] == 'vibration'
    # a 30 % loss of bearing stiffness changes the bearing force's 1X by about as much at 60.5 Hz (above the
    # 23.5 Hz critical speed the orbit is nearly the mass eccentricity), but the base also carries the pivot's
    # friction force, which does not change: the model's base 1X goes from 9.19 to 8.11 mG 0-pk (-12 %; -30 % with
    # mu = 0, mb_campaigns.base_vibration.measure), under the monitor's 25 %, and the fault goes unseen (a miss of
    # the monitor, said in the results)
    assert faults['bearing stiffness loss']['expect'] == 'vibration'
    assert faults['bearing stiffness loss']['status'] == 'ok'
    assert '1X' in faults['unbalance step']['checks_fired']
    # the instrument faults by the sensor-health check of their own kind
    for name, check in (('accelerometer dropout', 'gap'), ('accelerometer stuck', 'stuck'),
                        ('accelerometer saturation', 'saturation'), ('accelerometer bias drift', 'bias'),
                        ('accelerometer spikes', 'spikes'), ('mains pick-up', 'mains')):
        assert faults[name]['caught'] and check in faults[name]['checks_fired'], faults[name]
    # a gain change reads as a change of the machine (the 1X vector), not as a sensor fault
    assert not faults['accelerometer gain change']['caught']
    assert faults['accelerometer gain change']['checks_fired'] == ['1X']
    assert results['false_alarms'] == 0
