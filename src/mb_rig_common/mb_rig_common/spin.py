"""The start and end of every node executable of the rig, all from the main thread.

rclpy comes up with the rig's own handling of SIGINT and SIGTERM; the nodes spin until one of them comes, then
are destroyed, and rclpy is shut down.

rclpy's own handlers shut the context down from a thread of their own while the executor may be inside a
callback, taking or publishing a message: a take then failed with an invalid handle (a node exited 1 on Ctrl-C),
and a node under traffic once went on running 30 s after its SIGTERM (its parent's death). Here a signal only
sets a flag that the spin reads between executor turns, so the context goes down only once no callback runs; and
should the clean-up itself hang, a watchdog ends the process :data:`EXIT_GRACE_S` after the signal, so that
every way a run ends still stops every process it started.
"""
from __future__ import annotations

import os
import signal
import sys
import threading
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

#: The signals that stop a node process cleanly.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)
#: Longest wait for the next executor turn, so a stop is seen within this time when no message arrives [s].
TURN_S = 0.1
#: Longest a node process may take, from its first stop signal, to end its callback, destroy its nodes and shut
#: rclpy down; past it, it exits at once with 128 + the signal's number [s]. The runner waits as long before
#: SIGKILL (``mb_campaigns.graph.stop_all``).
EXIT_GRACE_S = 10.0
#: Longest the spin goes on after a stop signal for a node that says it is ``finishing()`` work of its own (an
#: action goal stopping its graph and sending its result) [s], within the grace.
FINISH_WAIT_S = 0.8 * EXIT_GRACE_S

_stop = threading.Event()


def init(args: list[str] | None = None, domain: int | None = None) -> None:
    """``rclpy.init`` (on ``domain``, ``ROS_DOMAIN_ID`` when None) with the rig's stop signals instead of rclpy's.

    From here on SIGINT and SIGTERM ask :func:`spin_nodes` to stop at its next turn (during start-up:
    :func:`start_and_spin` stops before it spins).
    """
    kwargs = {} if domain is None else {'domain_id': domain}
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO, **kwargs)
    for signum in STOP_SIGNALS:
        signal.signal(signum, _on_stop_signal)
    _start_watchdog()


def stop_requested() -> bool:
    """Whether a stop signal has come."""
    return _stop.is_set()


def _on_stop_signal(signum, frame) -> None:
    _stop.set()


def _start_watchdog() -> None:
    """A thread that ends the process :data:`EXIT_GRACE_S` after the first stop signal, unless it has ended.

    It learns of the signal from Python's own C-level handler, which writes the signal's number to a pipe
    (``signal.set_wakeup_fd``) the moment the signal comes: also when the main thread is stuck in a C call that
    does not return (a deadlock in the middle layer), where the Python-level handler would never run.
    """
    read_fd, write_fd = os.pipe()
    os.set_blocking(write_fd, False)
    signal.set_wakeup_fd(write_fd, warn_on_full_buffer=False)
    threading.Thread(target=_exit_if_not_ended, args=(read_fd,), name='exit-watchdog', daemon=True).start()


def _exit_if_not_ended(read_fd: int) -> None:
    signum = 0
    while signum not in STOP_SIGNALS:  # (the pipe carries every signal Python handles)
        signum = os.read(read_fd, 1)[0]
    grace_s = EXIT_GRACE_S
    time.sleep(grace_s)
    print(f'{os.path.basename(sys.argv[0])}: not shut down {grace_s:g} s after {signal.Signals(signum).name}; '
          f'exiting without clean-up', file=sys.stderr, flush=True)
    os._exit(128 + signum)


def spin_nodes(nodes, executor=None) -> int:
    """Spin ``nodes`` in one executor until a stop signal or shutdown; destroy them and shut rclpy down.

    After a stop signal the spin goes on while a node's ``finishing()`` (if it has one) is true, at most
    :data:`FINISH_WAIT_S`.

    Returns the exit status, 0. By default a single-threaded executor (the nodes' work is Python under one lock:
    more threads would not help); a node whose callback blocks for long (an action's execute) passes a
    multi-threaded one.
    """
    try:
        share_sim_time(nodes)
        executor = executor or SingleThreadedExecutor()
        for node in nodes:
            executor.add_node(node)
        while not _stop.is_set() and rclpy.ok():
            executor.spin_once(timeout_sec=TURN_S)
        deadline = time.monotonic() + FINISH_WAIT_S
        while any(_finishing(node) for node in nodes) and time.monotonic() < deadline and rclpy.ok():
            executor.spin_once(timeout_sec=TURN_S)
    except ExternalShutdownException:
        pass
    finally:
        shut_down(nodes)
    return 0


def _finishing(node) -> bool:
    """Whether ``node`` says, through a ``finishing()`` method of its own, that it still needs the executor."""
    finishing = getattr(node, 'finishing', None)
    return bool(finishing and finishing())


def share_sim_time(nodes) -> bool:
    """Drive the clocks of a process's nodes that use sim time from one ``/clock`` subscription, the first node's.

    Each node with ``use_sim_time`` subscribes to ``/clock`` on its own and takes every message in an executor
    turn of its own: the six instruments of one process, at the simulation's 20 clocks per second of real time,
    spent some 3 % of a core on those turns. Here the first node's time source drives every node's clock and the
    others drop their subscriptions. Their ``use_sim_time`` still reads true, and setting it false still makes
    that node's clock the system clock; setting the first node's false makes it so for all. True if shared (two or
    more nodes, all with ``use_sim_time`` true).
    """
    sources = [node._time_source for node in nodes]  # rclpy.node.Node keeps its TimeSource under this name
    if len(nodes) < 2 or not all(source.ros_time_is_active for source in sources):
        return False
    for node, source in zip(nodes[1:], sources[1:]):
        source.detach_node()  # destroys its /clock subscription; its clock stays on ROS time
        sources[0].attach_clock(node.get_clock())
    return True


def shut_down(nodes) -> None:
    """Destroy the nodes made so far and shut rclpy down (also when start-up failed half way)."""
    for node in nodes:
        node.destroy_node()
    rclpy.try_shutdown()


def start_and_spin(makers, refused=(), prefix: str = "", executor=None, started=None) -> int:
    """Make the nodes (``makers``: callables, in order), then spin them with :func:`spin_nodes` (after :func:`init`).

    A node that refuses its parameters (an exception of the ``refused`` types) prints ``prefix: error`` on stderr
    and the process exits 2; a stop signal during start-up exits 0 once the node being made is done; either way
    the nodes made so far are destroyed. ``started(nodes)`` runs once every node is made (e.g. to share one
    subscription among them).
    """
    nodes = []
    try:
        for make in makers:
            if _stop.is_set():
                break
            nodes.append(make())
    except refused as error:
        print(f"{prefix}: {error}", file=sys.stderr)
        shut_down(nodes)
        return 2
    if _stop.is_set():
        shut_down(nodes)
        return 0
    if started is not None:
        started(nodes)
    return spin_nodes(nodes, executor)
