"""mb_rig_common.spin: a stop signal ends a node process from its main thread, between executor turns, never in
the middle of a callback; a clean-up that hangs is cut short; a signal during start-up stops before spinning.

Each case runs a small node in a child process through the rig's own ``init`` / ``start_and_spin`` and signals it
once the child has said (on stdout) that it is where the case needs it.
"""
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest
from harness import ROOT, next_domain_id

CHILD = textwrap.dedent('''
    import sys, time
    import mb_rig_common.spin as spin
    from rclpy.node import Node
    from std_msgs.msg import String

    case = sys.argv[1]
    spin.EXIT_GRACE_S = float(sys.argv[2])

    class Busy(Node):
        """A timer callback that works for 1.5 s, then publishes: with the context shut down under it, that fails."""
        def __init__(self):
            super().__init__('busy')
            self.pub = self.create_publisher(String, 'busy', 1)
            self.timer = self.create_timer(0.01, self.work)

        def work(self):
            self.timer.cancel()
            print('in callback', flush=True)
            time.sleep(1.5)
            self.pub.publish(String(data='done'))
            print('published after the signal', flush=True)

    class HangsOnDestroy(Node):
        def __init__(self):
            super().__init__('hangs')
            print('spinning', flush=True)

        def destroy_node(self):
            time.sleep(600)

    class StuckInC(Node):
        """A callback stuck in a C call that a signal does not end (a mutex locked twice): the main thread never
        runs Python again, so only a watchdog that does not need it can end the process."""
        def __init__(self):
            super().__init__('stuck')
            self.timer = self.create_timer(0.01, self.lock_twice)

        def lock_twice(self):
            import ctypes
            libc = ctypes.CDLL(None)
            mutex = ctypes.create_string_buffer(64)  # zeroed: PTHREAD_MUTEX_INITIALIZER on Linux
            libc.pthread_mutex_lock(mutex)
            print('stuck', flush=True)
            libc.pthread_mutex_lock(mutex)  # (ctypes lets the GIL go meanwhile)

    def slow_start():
        print('starting', flush=True)
        time.sleep(1.5)
        return Node('first')

    def never():
        print('second node made', flush=True)
        return Node('second')

    spin.init(sys.argv)
    makers = {'busy': [Busy], 'hang': [HangsOnDestroy], 'stuck': [StuckInC], 'start': [slow_start, never]}[case]
    status = spin.start_and_spin(makers)
    print('clean exit', flush=True)
    sys.exit(status)
''')


def start(case: str, grace_s: float = 10.0) -> subprocess.Popen:
    env = dict(os.environ, ROS_DOMAIN_ID=str(next_domain_id()), PYTHONUNBUFFERED='1')
    return subprocess.Popen([sys.executable, '-c', CHILD, case, str(grace_s)], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT)


def ended(proc: subprocess.Popen, timeout: float = 60.0) -> tuple[str, str]:
    """The child's stdout and stderr once it has ended; killed (and the test failed) if it has not in time."""
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        out, err = proc.communicate()
        raise AssertionError(f'the child was still running {timeout} s after the signal: {err[-2000:]}') from None


def read_until(proc: subprocess.Popen, line: str) -> None:
    for got in proc.stdout:
        if got.strip() == line:
            return
    raise AssertionError(f'the child ended (exit {proc.wait()}) before {line!r}: {proc.stderr.read()[-2000:]}')


@pytest.mark.parametrize('signum', [signal.SIGTERM, signal.SIGINT])
def test_a_signal_during_a_callback_lets_it_finish_then_the_process_exits_0(signum):
    proc = start('busy')
    read_until(proc, 'in callback')
    proc.send_signal(signum)
    out, err = ended(proc)
    assert proc.returncode == 0, err[-2000:]
    assert out.splitlines() == ['published after the signal', 'clean exit'], err[-2000:]


@pytest.mark.parametrize('case, ready', [('hang', 'spinning'), ('stuck', 'stuck')])
def test_a_clean_up_that_hangs_or_a_callback_stuck_in_c_is_cut_short_after_the_grace(case, ready):
    proc = start(case, grace_s=1.0)
    read_until(proc, ready)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGTERM)
    out, err = ended(proc)
    took = time.monotonic() - t0
    assert proc.returncode == 128 + signal.SIGTERM, err[-2000:]
    assert 'not shut down 1 s after SIGTERM; exiting without clean-up' in err
    assert 'clean exit' not in out
    assert 1.0 <= took < 30.0  # the grace, then at once (the hang would last 600 s, the lock for ever)


def test_a_signal_during_start_up_stops_before_the_next_node_and_exits_0():
    proc = start('start')
    read_until(proc, 'starting')
    proc.send_signal(signal.SIGINT)
    out, err = ended(proc)
    assert proc.returncode == 0, err[-2000:]
    assert out.splitlines() == ['clean exit'], err[-2000:]
