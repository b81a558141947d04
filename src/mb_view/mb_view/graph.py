"""What the view and the topic tools share on the ROS graph: the domain, topic names, topics with publishers."""
from __future__ import annotations

import time

import rclpy
from rclpy.exceptions import InvalidTopicNameException
from rclpy.validate_full_topic_name import validate_full_topic_name


def init(args: list[str] | None, domain: int | None, **kwargs) -> None:
    """``rclpy.init`` on ``domain`` (``ROS_DOMAIN_ID`` when None), with ``args`` as its command line."""
    if domain is None:
        rclpy.init(args=args, **kwargs)
    else:
        rclpy.init(args=args, domain_id=domain, **kwargs)


def full_topic_name(name: str) -> str:
    """The absolute topic name of ``name`` (``rig/state`` -> ``/rig/state``).

    Raises
    ------
    ValueError
        When it is not a valid ROS topic name, with the reason.
    """
    full = name if name.startswith('/') else '/' + name
    try:
        validate_full_topic_name(full)
    except InvalidTopicNameException as error:
        raise ValueError(f"'{name}' is not a valid topic name: {error}") from None
    return full


def published_topics(node) -> dict[str, tuple[str, list]]:
    """Topics that have publishers and carry one type, hidden ones left out: topic -> (type, publishers)."""
    found = {}
    for topic, types in node.get_topic_names_and_types():
        if len(types) != 1 or any(part.startswith('_') for part in topic.split('/')):
            continue
        publishers = node.get_publishers_info_by_topic(topic)
        if publishers:
            found[topic] = (types[0], publishers)
    return found


def spin_until(executor, predicate, timeout: float) -> bool:
    """Spin ``executor`` until ``predicate()`` is true or ``timeout`` seconds pass; returns the predicate's value."""
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            return False
        executor.spin_once(timeout_sec=0.05)
    return True
