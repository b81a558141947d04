"""The campaigns as a ROS 2 action: a goal on /run_procedure runs a campaign with feedback per point and returns
its results.json; a goal naming an unknown campaign or parameter, a path outside the server's folder, a campaign
file or a cost beyond the server's bounds is aborted with a message naming it; a goal can be cancelled; one goal
runs at a time."""
import json
import time
from pathlib import Path

import pytest
from mb_interfaces.action import RunProcedure
from rclpy.action import ActionClient

from mb_sim.steady import simulate


def send(ros, client, goal, feedback, timeout):
    """Send ``goal``, collect its feedback; the result message once it has ended (fails on timeout)."""
    sent = client.send_goal_async(goal, feedback_callback=lambda msg: feedback.append(msg.feedback))
    ros.spin_until(sent.done, 120, 'the goal to be accepted or rejected')
    handle = sent.result()
    assert handle.accepted
    done = handle.get_result_async()
    ros.spin_until(done.done, timeout, f'the result of {goal.campaign}')
    return done.result()


def wait_until_answered(ros, client, attempt_s: float = 5.0, timeout: float = 120.0) -> None:
    """Until the server answers this client: a probe goal (no campaign: aborted at once, nothing run), sent again
    while its answer does not come.

    The client sees the server before the server has seen the client's reply reader; the answer to a goal sent in
    between is lost ("failed to send response (timeout): client will not receive response" in the server's log)
    and the goal's future never completes.
    """
    ros.spin_until(client.server_is_ready, 60, 'the /run_procedure action server')
    deadline = time.monotonic() + timeout
    while True:
        sent = client.send_goal_async(RunProcedure.Goal(campaign=''))
        attempt_end = time.monotonic() + attempt_s
        while not sent.done() and time.monotonic() < attempt_end:
            ros.executor.spin_once(timeout_sec=0.05)
        if sent.done():
            break
        assert time.monotonic() < deadline, f'the /run_procedure server answered no probe goal in {timeout} s'
    if sent.result().accepted:  # its end, so that the server is free for the test's goal
        ros.spin_until(sent.result().get_result_async().done, 60, 'the probe goal to end')


@pytest.fixture
def server(ros, tmp_path):
    proc = ros.start('mb_campaigns', 'procedures', params={'quick': True, 'out_dir': str(tmp_path / 'runs')})
    client = ActionClient(ros.node, RunProcedure, '/run_procedure')
    client.process = proc  # for its log
    wait_until_answered(ros, client)
    yield client
    client.destroy()
    assert ros.stop(proc) == 0


def test_a_goal_runs_the_campaign_with_feedback_and_returns_its_results(ros, server, tmp_path):
    feedback = []
    goal = RunProcedure.Goal(campaign='runout', preset='wang2005', overrides=['U=2e-6'], out_dir='')
    reply = send(ros, server, goal, feedback, timeout=300)
    assert reply.status == 4  # GoalStatus.STATUS_SUCCEEDED
    result = reply.result
    assert result.success, result.message
    doc = json.loads(result.results_json)
    assert doc['campaign'] == 'runout' and doc['params']['U'] == 2e-6 and doc['dropped_samples'] == 0
    # the run folder is under the server's out_dir, with its recording and report
    assert Path(result.report).is_file() and Path(result.report).is_relative_to(tmp_path / 'runs')
    assert Path(result.recording).exists()
    # the campaign's RRO through the bench, as the model alone gives it (as the e2e runout test, 1 %)
    alone = simulate(doc['params'], duration_s=1.0, start='steady').rro_m * 1e6
    assert doc['results']['runout']['rro_um'] == pytest.approx(alone, rel=0.01)
    ros.spin_until(lambda: feedback, 10, 'the feedback (a topic: it may come after the result)')
    assert [(f.step_index, f.steps_total) for f in feedback] == [(1, 1)]
    assert feedback[0].step == 'preset speed' and feedback[0].progress == 0.0
    # the next goal runs on the graph of this one (a warm graph), with the results of a graph of its own
    goal = RunProcedure.Goal(campaign='runout', preset='wang2005', overrides=['U=1e-6'], out_dir='')
    second = send(ros, server, goal, [], timeout=300).result
    assert second.success, second.message
    doc = json.loads(second.results_json)
    alone = simulate(doc['params'], duration_s=1.0, start='steady').rro_m * 1e6
    assert doc['results']['runout']['rro_um'] == pytest.approx(alone, rel=0.01) and doc['dropped_samples'] == 0
    assert 'graph up (warm' in ros.log_of(server.process)


def test_a_goal_with_an_unknown_campaign_or_parameter_is_aborted_with_its_name(ros, server, tmp_path):
    reply = send(ros, server, RunProcedure.Goal(campaign='no-such-campaign'), [], timeout=60)
    assert reply.status == 6  # GoalStatus.STATUS_ABORTED
    assert not reply.result.success and 'no-such-campaign' in reply.result.message
    reply = send(ros, server, RunProcedure.Goal(campaign='runout', overrides=['m=-1']), [], timeout=60)
    assert reply.status == 6 and "parameter 'm'" in reply.result.message and '-1' in reply.result.message
    assert not (tmp_path / 'runs').exists() or not any((tmp_path / 'runs').iterdir())  # nothing was run


def test_a_goal_is_untrusted_paths_files_and_costs_are_refused(ros, server, tmp_path):
    outside = tmp_path / 'elsewhere'
    secret = tmp_path / 'secret.yaml'
    secret.write_text('name: SECRET-CONTENT\nruns: []\n')
    goals = [(RunProcedure.Goal(campaign='runout', out_dir=str(outside)), 'not an absolute path'),
             (RunProcedure.Goal(campaign='runout', out_dir='../../elsewhere'), "climbs out with '..'"),
             (RunProcedure.Goal(campaign=str(secret)), "one of the server's campaigns"),
             (RunProcedure.Goal(campaign='runout', overrides=['dt=1e-8']), 'RK4 steps; a goal may ask for')]
    for goal, said in goals:
        reply = send(ros, server, goal, [], timeout=60)
        assert reply.status == 6 and said in reply.result.message, reply.result.message
        assert 'SECRET-CONTENT' not in reply.result.message
    assert not outside.exists() and not (tmp_path.parent / 'elsewhere').exists()
    assert not (tmp_path / 'runs').exists() or not any((tmp_path / 'runs').iterdir())  # nothing was run


def test_a_running_goal_can_be_cancelled_and_a_second_one_waits_its_turn(ros, server, tmp_path):
    feedback = []
    sent = server.send_goal_async(RunProcedure.Goal(campaign='speed-sweep'),
                                  feedback_callback=lambda msg: feedback.append(msg.feedback))
    ros.spin_until(sent.done, 120, 'the goal to be accepted')
    handle = sent.result()
    assert handle.accepted
    ros.spin_until(lambda: feedback, 120, 'the first point to start')
    second = server.send_goal_async(RunProcedure.Goal(campaign='runout'))
    ros.spin_until(second.done, 120, 'the second goal to be answered')
    assert not second.result().accepted  # one goal at a time
    cancel = handle.cancel_goal_async()
    ros.spin_until(cancel.done, 60, 'the cancel to be answered')
    done = handle.get_result_async()
    ros.spin_until(done.done, 120, 'the cancelled goal to end')
    reply = done.result()
    assert reply.status == 5, reply.result.message  # GoalStatus.STATUS_CANCELED
    assert 'cancelled' in reply.result.message
    doc = json.loads(reply.result.results_json)
    assert doc['complete'] is False and doc['interrupted'] == 'cancelled' and doc['points_done'] < 3
    assert Path(doc['recording']).is_file()


def test_a_stop_signal_to_the_server_during_a_goal_stops_its_graph_and_the_server(ros, server, tmp_path):
    """SIGTERM (as a launcher sends) while a goal runs: the goal ends aborted with its points so far, its graph's
    processes end with it, the recording is closed, and the server exits 0 well within its grace."""
    import signal
    import subprocess

    from mb_recording.reader import read_recording
    proc = server.process
    feedback = []
    sent = server.send_goal_async(RunProcedure.Goal(campaign='speed-sweep'),
                                  feedback_callback=lambda msg: feedback.append(msg.feedback))
    ros.spin_until(sent.done, 120, 'the goal to be accepted')
    assert sent.result().accepted
    ros.spin_until(lambda: feedback, 120, 'the first point to start')
    done = sent.result().get_result_async()
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    ros.spin_until(done.done, 60, 'the goal to end')
    reply = done.result()
    assert reply.status == 6, reply.result.message  # GoalStatus.STATUS_ABORTED
    assert 'the server is stopping' in reply.result.message
    doc = json.loads(reply.result.results_json)
    assert doc['complete'] is False and doc['interrupted'] == 'the server is stopping'
    assert read_recording(Path(doc['recording']).parent).damage.intact
    assert proc.wait(timeout=60) == 0, ros.log_of(proc)[-3000:]
    assert time.monotonic() - t0 < 10.0  # its own clean-up, not the watchdog's cut
    left = subprocess.run(['pgrep', '-af', str(tmp_path / 'runs')], capture_output=True, text=True).stdout
    assert [line for line in left.splitlines() if 'pgrep' not in line] == []
