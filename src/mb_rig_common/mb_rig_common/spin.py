"""The end of every node executable of the rig: spin its nodes until Ctrl-C or shutdown, then clean up."""
from __future__ import annotations

import sys
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor


def spin_nodes(nodes, executor=None) -> int:
    """Spin ``nodes`` in one executor until SIGINT or shutdown; destroy them and shut rclpy down.

    Returns the exit status, 0. By default a single-threaded executor (the nodes' work is Python under one lock:
    more threads would not help); a node whose callback blocks for long (an action's execute) passes a
    multi-threaded one.
    """
    try:
        share_sim_time(nodes)
        executor = executor or SingleThreadedExecutor()
        for node in nodes:
            executor.add_node(node)
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # SIGINT shuts the context down from the signal handler; a message being taken at that moment fails in
        # rclpy ("Unable to convert call argument", an invalid handle): that is the shutdown, not an error. rclpy
        # shuts the contexts down from a thread of its own, so the failure can come just before rclpy.ok() says so
        if not _shut_down_within(SHUTDOWN_WAIT_S):
            raise
    finally:
        shut_down(nodes)
    return 0


#: Longest wait, after an error in spinning, for rclpy to say the context is down (a SIGINT under way) [s].
SHUTDOWN_WAIT_S = 1.0


def _shut_down_within(timeout_s: float) -> bool:
    """Whether rclpy's default context is, or within ``timeout_s`` goes, down."""
    deadline = time.monotonic() + timeout_s
    while rclpy.ok():
        if time.monotonic() >= deadline:
            return False
        time.sleep(0.01)
    return True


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
    """Make the nodes (``makers``: callables, in order), then spin them with :func:`spin_nodes`.

    A node that refuses its parameters (an exception of the ``refused`` types) prints ``prefix: error`` on stderr
    and the process exits 2; Ctrl-C during start-up exits 0; either way the nodes made so far are destroyed.
    ``started(nodes)`` runs once every node is made (e.g. to share one subscription among them).
    """
    nodes = []
    try:
        for make in makers:
            nodes.append(make())
    except refused as error:
        print(f"{prefix}: {error}", file=sys.stderr)
        shut_down(nodes)
        return 2
    except KeyboardInterrupt:  # Ctrl-C while starting up
        shut_down(nodes)
        return 0
    if started is not None:
        started(nodes)
    return spin_nodes(nodes, executor)
