"""mb_campaigns.api.ReportWriter: ``./rig demo`` writes each campaign's report in a forked child while the next
campaign runs (two at once at most, at a lower priority, the runs index once all are written); a report that fails
is an error of the run, naming its folder, not a silent gap."""
import os
import time

import pytest

from mb_campaigns import api, forked
from mb_campaigns.runner import CampaignFailure


@pytest.fixture
def fork_allowed(monkeypatch):
    """The fork as in ``./rig demo``'s process, which runs no other thread. The suite's process may hold a thread
    an earlier test left, and ``forked.available`` then refuses (its own test below); these children only write a
    file."""
    monkeypatch.setattr(forked, 'available', lambda: True)


def fake_report(gate=None):
    """A stand-in for write_report: report.html in the run folder (with the child's niceness), once ``gate`` exists
    (when given); or, asked for the index, index.html listing the reports there are."""
    def write(run_dir, out, say, index=True):
        deadline = time.monotonic() + 60.0
        while gate is not None and not gate.exists():
            if time.monotonic() > deadline:
                raise TimeoutError('the test never opened the gate')
            time.sleep(0.01)
        (run_dir / 'report.html').write_text(f'report of {run_dir.name}, nice {os.nice(0)}')
    return write


@pytest.fixture
def index_calls(monkeypatch):
    """The reports each rebuild of the runs index found written."""
    calls = []
    monkeypatch.setattr(api, '_rebuild_index', lambda out, say: calls.append(sorted(
        p.parent.name for p in out.glob('*/report.html'))))
    return calls


def test_background_reports_are_written_two_at_once_while_the_caller_goes_on(tmp_path, monkeypatch, fork_allowed,
                                                                               index_calls):
    gate = tmp_path / 'gate'
    monkeypatch.setattr(api, 'write_report', fake_report(gate))
    runs = [tmp_path / name for name in 'abc']
    for run in runs:
        run.mkdir()
    writer = api.ReportWriter(say=lambda text: None)
    writer.submit(runs[0], tmp_path)
    writer.submit(runs[1], tmp_path)
    # both submits returned while the reports still wait for the gate: neither is written in this process
    assert len(writer.pending) == 2 and not any((run / 'report.html').exists() for run in runs)
    gate.touch()
    writer.submit(runs[2], tmp_path)  # a third waits for the first to be done
    assert (runs[0] / 'report.html').exists() and len(writer.pending) == 2
    assert index_calls == []  # the index waits for every report
    writer.wait()
    assert [(run / 'report.html').read_text() for run in runs] == [
        f'report of {run.name}, nice {os.nice(0) + api.ReportWriter.REPORT_NICE}' for run in runs]
    assert writer.pending == [] and index_calls == [['a', 'b', 'c']]


def test_a_failed_background_report_is_raised_with_its_run_folder(tmp_path, monkeypatch, capfd, fork_allowed,
                                                                  index_calls):
    def broken(run_dir, out, say, index=True):
        raise ValueError('no figure today')
    monkeypatch.setattr(api, 'write_report', broken)
    writer = api.ReportWriter(say=lambda text: None)
    writer.submit(tmp_path, tmp_path)
    with pytest.raises(CampaignFailure, match=f'the report of {tmp_path} was not written'):
        writer.wait()
    assert 'ValueError: no figure today' in capfd.readouterr().err  # the child's traceback
    assert index_calls == [[]]  # the index of the runs there are, all the same


def test_without_background_the_report_is_written_before_submit_returns(tmp_path, monkeypatch):
    monkeypatch.setattr(api, 'write_report', fake_report())
    writer = api.ReportWriter(say=lambda text: None, background=False)
    writer.submit(tmp_path, tmp_path)
    assert writer.pending == [] and (tmp_path / 'report.html').exists()


def test_a_forked_child_ignores_ctrl_c_when_told_and_its_status_says_how_it_ended():
    import os
    import signal

    from mb_campaigns import forked

    def interrupted():
        os.kill(os.getpid(), signal.SIGINT)  # as a Ctrl-C reaches the whole process group

    # Python's own Ctrl-C handling, whatever this run inherited: a shell's background job starts with SIGINT
    # ignored, and a child that keeps its parent's interrupts then ignores it too
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        assert forked.wait(forked.start(interrupted, keep_interrupts=False)) == 0  # the report goes on
        assert forked.wait(forked.start(interrupted)) == 1  # KeyboardInterrupt: an error of the work
        assert forked.wait(forked.start(lambda: os.kill(os.getpid(), signal.SIGTERM),
                                        keep_interrupts=False)) == 143
    finally:
        signal.signal(signal.SIGINT, previous)


def test_beside_another_thread_the_report_is_written_before_submit_returns(tmp_path, monkeypatch):
    import threading
    monkeypatch.setattr(api, 'write_report', fake_report())
    release = threading.Event()  # with forked.available as it is: a thread runs, so no fork
    thread = threading.Thread(target=release.wait, args=(60.0,))
    thread.start()
    try:
        writer = api.ReportWriter(say=lambda text: None)
        writer.submit(tmp_path, tmp_path)
        assert writer.pending == [] and (tmp_path / 'report.html').exists()
    finally:
        release.set()
        thread.join()
