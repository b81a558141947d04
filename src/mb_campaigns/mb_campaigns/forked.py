"""Work in a forked child: the campaign reports while the next campaign runs, and every other figure of a report.

A fork has every module and all the data already loaded, so the child starts at once; it must only compute and
write files (no ROS), and it leaves through ``os._exit``, without the parent's clean-up. Only where ``os.fork``
exists and this process runs no other Python thread (:func:`available`): a thread holding a lock at the fork (an
executor's, in the action server) would leave the child waiting for it for ever.
"""
from __future__ import annotations

import os
import signal
import sys
import threading
import traceback


def available() -> bool:
    """Whether work may go to a forked child here: ``os.fork`` exists and no other Python thread runs."""
    return hasattr(os, 'fork') and threading.active_count() == 1


def start(work, keep_interrupts: bool = True, nice: int = 0) -> int:
    """Run ``work()`` in a forked child; its pid (for :func:`wait`).

    The child exits 0 when ``work`` returns, 1 when it raises (its traceback on stderr). With ``keep_interrupts``
    False it ignores SIGINT and SIGHUP (a Ctrl-C is the parent's to handle; the child finishes) and ends on SIGTERM.
    ``nice``: added to the child's niceness (a lower priority than its parent's for work that may wait).
    """
    sys.stdout.flush()
    sys.stderr.flush()
    pid = os.fork()
    if pid:
        return pid
    status = 1
    try:
        if nice:
            os.nice(nice)
        if not keep_interrupts:
            for signum in (signal.SIGINT, signal.SIGHUP):
                signal.signal(signum, signal.SIG_IGN)
            signal.signal(signal.SIGTERM, signal.SIG_DFL)
        work()
        status = 0
    except BaseException:  # noqa: BLE001 - said on stderr; the parent reads the exit status
        traceback.print_exc()
    finally:
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)


def wait(pid: int) -> int:
    """Until the child ``pid`` has ended; its exit status (128 + N when signal N ended it, as a shell says)."""
    _, status = os.waitpid(pid, 0)
    code = os.waitstatus_to_exitcode(status)
    return 128 - code if code < 0 else code
