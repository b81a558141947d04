"""One rig per ROS domain: what is on a domain, a free one to run on, and the refusal to share one.

Two graphs of the rig on one domain hear each other's truth, events and progress and silently mix their
recordings, so a run checks its domain before it starts: a random domain is drawn from the ids ROS 2 allows on
this host and taken only when discovery finds nobody on it; a domain the user pinned is refused when the rig's
own nodes are already on it.
"""
from __future__ import annotations

import random
import time

# Fast DDS maps domain d to UDP ports 7400 + 250 d + offsets: on Linux the ids whose ports stay clear of the
# ephemeral range are 0-101 and 215-232 (ROS 2 "The ROS_DOMAIN_ID" guide). 0 is everybody's default: not drawn.
DRAWN_DOMAINS = tuple(range(1, 102)) + tuple(range(215, 233))
VALID_DOMAINS = range(0, 233)
# The node names of the rig's graph (a node of another program on the domain does not make it busy).
RIG_NODES = ('rotor_sim', 'accelerometer', 'laser_displacement', 'torque_meter', 'load_cell', 'tachometer',
             'hammer_force', 'damping_estimator', 'runout_analyzer', 'friction_analyzer', 'recorder', 'replay',
             'procedure_server')
DISCOVERY_S = 1.5


class DomainBusy(RuntimeError):
    """Another graph of the rig runs on the domain; the message names the domain and what was found there."""


def nodes_on_domain(domain: int, wait_s: float = DISCOVERY_S, until=None) -> list[str]:
    """The fully qualified names of the nodes discovery finds on ``domain`` within ``wait_s`` of wall time.

    The look is through a private context and a listening node, both removed afterwards; it ends early once
    ``until(names)`` is true (e.g. as soon as a node is found that makes the domain busy).
    """
    import rclpy
    from rclpy.context import Context
    context = Context()
    rclpy.init(context=context, domain_id=int(domain))
    try:
        node = rclpy.create_node(f'rig_domain_probe_{random.getrandbits(32):08x}', context=context,
                                 start_parameter_services=False, enable_rosout=False)
        try:
            deadline = time.monotonic() + wait_s
            found: set[str] = set()
            own = node.get_name()
            while time.monotonic() < deadline:
                found |= {ns.rstrip('/') + '/' + name for name, ns in node.get_node_names_and_namespaces()
                          if name != own}
                if until is not None and until(sorted(found)):
                    break
                time.sleep(0.05)
            return sorted(found)
        finally:
            node.destroy_node()
    finally:
        context.try_shutdown()


def rig_nodes(names) -> list[str]:
    """The names among ``names`` that are nodes of the rig's graph."""
    return [n for n in names if n.rsplit('/', 1)[-1] in RIG_NODES]


def check_domain(domain: int, wait_s: float = DISCOVERY_S) -> None:
    """Refuse ``domain`` (DomainBusy) when nodes of the rig already run on it."""
    if int(domain) not in VALID_DOMAINS:
        raise ValueError(f'ROS domain {domain}: a ROS domain id is from 0 to 232')
    busy = rig_nodes(nodes_on_domain(domain, wait_s, until=rig_nodes))
    if busy:
        raise DomainBusy(f'ROS domain {domain} already has a graph of the rig ({", ".join(busy[:8])}'
                         f'{", ..." if len(busy) > 8 else ""}): two runs on one domain mix their data; stop it, '
                         f'or choose another domain (--domain N, or leave ROS_DOMAIN_ID unset for a free one)')


def free_domain(avoid=(), attempts: int = 8, wait_s: float = DISCOVERY_S, rng=random) -> int:
    """A domain of :data:`DRAWN_DOMAINS` on which discovery finds no node at all (other than ``avoid``).

    Raises
    ------
    DomainBusy
        When ``attempts`` random domains were all in use.
    """
    candidates = [d for d in DRAWN_DOMAINS if d not in set(avoid)]
    tried = []
    for domain in rng.sample(candidates, min(attempts, len(candidates))):
        if not nodes_on_domain(domain, wait_s, until=bool):
            return domain
        tried.append(domain)
    raise DomainBusy(f'no free ROS domain among {tried}: each had nodes on it; pass --domain N')
