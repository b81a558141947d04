"""mb_campaigns.graph.stop_all: every process it is given has ended when it returns, also one that ignores SIGINT
and does not lead a process group of its own (one started without ``launch``, as the benches start theirs)."""
import subprocess
import sys
import time

import pytest

from mb_campaigns.graph import stop_all

IGNORES_SIGINT = ('import signal, sys, time; signal.signal(signal.SIGINT, signal.SIG_IGN); print("up", flush=True); '
                  'time.sleep(600)')


def test_a_process_deaf_to_sigint_in_no_group_of_its_own_is_killed():
    deaf = subprocess.Popen([sys.executable, '-c', IGNORES_SIGINT], stdout=subprocess.PIPE, text=True)
    polite = subprocess.Popen([sys.executable, '-c', 'import time; print("up", flush=True); time.sleep(600)'],
                              stdout=subprocess.PIPE, text=True)
    try:
        assert deaf.stdout.readline() == 'up\n' and polite.stdout.readline() == 'up\n'  # their handlers are set
        started = time.monotonic()
        codes = stop_all([deaf, polite], timeout=1.0)
        assert codes[0] == -9 and codes[1] != 0  # SIGKILL after the timeout; the other ended on its SIGINT
        assert time.monotonic() - started < 10.0
    finally:
        for proc in (deaf, polite):
            if proc.poll() is None:
                proc.kill()
                proc.wait()


class _Context:
    def __init__(self):
        self.up = True

    def ok(self):
        return self.up


def _session(failing_stop):
    """A GraphDriver with one running process and a before_stop that fails as ``failing_stop`` says."""
    from mb_campaigns.runner import GraphDriver
    session = GraphDriver.__new__(GraphDriver)  # no graph started: only what __exit__ uses
    session.node, session.context = object(), _Context()
    session.processes = [('sleeper', subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(600)']))]

    def before_stop():
        if failing_stop == 'context shut down meanwhile':
            session.context.up = False
        raise RuntimeError('failed to check service availability: rcl node\'s context is invalid')
    session.before_stop = before_stop
    return session


def test_a_context_shut_down_by_sigint_while_stopping_still_stops_every_process():
    session = _session('context shut down meanwhile')
    session.__exit__(None, None, None)  # no error: the signal's shut-down, not a failure of the run
    assert session.processes[0][1].poll() is not None


def test_a_failure_to_stop_with_the_context_up_is_raised_and_every_process_stopped():
    session = _session('context up')
    with pytest.raises(RuntimeError, match='context is invalid'):
        session.__exit__(None, None, None)
    assert session.processes[0][1].poll() is not None
