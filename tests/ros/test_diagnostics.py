"""mb_rig_common.diagnostics: a node's status on /diagnostics at its period, with its level, name and details."""
from diagnostic_msgs.msg import DiagnosticArray
from rcl_interfaces.msg import Log

from mb_rig_common.diagnostics import ERROR, OK, WARN, Health, Status


def test_health_publishes_each_status_and_logs_a_change_to_warn_or_error(ros):
    script = iter([Status.ok('fine', rate_hz=10000.0), Status.warn('gap', dropped=500),
                   Status.error('touchdown', plane='upper'), Status.ok('fine again')])
    current = {'status': next(script)}

    def status():
        return current['status']
    arrays = ros.subscribe(DiagnosticArray, '/diagnostics')
    logs = ros.subscribe(Log, '/rosout')
    health = Health(ros.node, 'test subject', status, period_s=0.05)
    seen = []
    for expected in (OK, WARN, ERROR, OK):
        ros.spin_until(lambda: any(a.status[0].level == bytes([expected]) for a in arrays[len(seen):]), 10,
                       f'a status of level {expected}')
        seen = list(arrays)
        current['status'] = next(script, current['status'])
    levels = [a.status[0].level[0] for a in arrays]
    # the reports follow the script, each level in order, none skipped
    assert [lvl for i, lvl in enumerate(levels) if i == 0 or lvl != levels[i - 1]] == [OK, WARN, ERROR, OK]
    first = arrays[0].status[0]
    assert first.name == f'{ros.node.get_name()}: test subject' and first.hardware_id == ros.node.get_name()
    assert {kv.key: kv.value for kv in first.values} == {'rate_hz': '10000'}
    ros.spin_until(lambda: any('ERROR: touchdown' in m.msg for m in logs), 10, 'the ERROR in the log')
    assert sum('WARN: gap' in m.msg for m in logs) == 1  # once per change, not once per report
    assert health.reports >= len(arrays)  # every report published was counted


def test_worst_of_two_statuses_keeps_the_details_of_both():
    combined = Status.ok('rate', rate_hz=1.0).worst(Status.warn('clipped', clipped=3))
    assert (combined.level, combined.message, combined.values) == (WARN, 'clipped', {'rate_hz': 1.0, 'clipped': 3})


def test_two_problems_of_one_level_are_both_said():
    both = Status.warn('gap', dropped=5).worst(Status.warn('clipped', clipped=3))
    assert (both.level, both.message) == (WARN, 'gap; clipped')
    assert Status.ok('a').worst(Status.ok('b')).message == 'a'
