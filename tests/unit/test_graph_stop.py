"""mb_campaigns.graph.stop_all: every process it is given has ended when it returns, also one that ignores SIGINT
and does not lead a process group of its own (one started without ``launch``, as the benches start theirs)."""
import subprocess
import sys
import time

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
