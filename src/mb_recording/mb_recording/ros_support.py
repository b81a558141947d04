"""What the recorder and replay nodes share on the ROS side: type classes and QoS conversion."""

from __future__ import annotations

import importlib

from rclpy.duration import Duration
from rclpy.qos import DurabilityPolicy, HistoryPolicy, LivelinessPolicy, QoSProfile, ReliabilityPolicy

from .schema import DURATION_INFINITE_NS, QosProfile, split_type_name

SAMPLE_BLOCK_TYPE = "mb_interfaces/msg/SampleBlock"


def message_class(type_name: str):
    """The Python class of a message type named ``pkg/msg/Type`` (no rosidl_runtime_py here: importlib).

    Raises
    ------
    ImportError
        When the type's package is not installed or has no such message.
    """
    package, folder, name = split_type_name(type_name)
    module = importlib.import_module(f"{package}.{folder}")
    try:
        return getattr(module, name)
    except AttributeError as error:
        raise ImportError(f"{package}.{folder} has no message {name}") from error


def to_bag_qos(profile: QoSProfile) -> QosProfile:
    """An rclpy QoS profile in rosbag2's recorded terms."""
    def ns(duration) -> int:
        value = duration.nanoseconds if isinstance(duration, Duration) else int(duration)
        return DURATION_INFINITE_NS if value >= DURATION_INFINITE_NS else value
    return QosProfile(
        history=profile.history.name.lower(), depth=int(profile.depth),
        reliability=profile.reliability.name.lower(), durability=profile.durability.name.lower(),
        deadline_ns=ns(profile.deadline), lifespan_ns=ns(profile.lifespan),
        liveliness=profile.liveliness.name.lower(),
        liveliness_lease_duration_ns=ns(profile.liveliness_lease_duration),
        avoid_ros_namespace_conventions=bool(profile.avoid_ros_namespace_conventions))


def matching_qos(publishers, reliable_depth: int) -> QoSProfile:
    """A subscription profile every current publisher matches, as rosbag2 adapts it.

    Parameters
    ----------
    publishers : list of rclpy.topic_endpoint_info.TopicEndpointInfo
        The publishers of the topic (``Node.get_publishers_info_by_topic``).
    reliable_depth : int
        History depth when every publisher is reliable (room for bursts between executor turns); 10 otherwise.

    Returns
    -------
    QoSProfile
        Reliable when every publisher is, transient-local when every publisher is, keep-last.
    """
    offered = [p.qos_profile for p in publishers]
    reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    transient = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=reliable_depth if reliable else 10,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient else DurabilityPolicy.VOLATILE)


def from_bag_qos(profile: QosProfile, depth: int) -> QoSProfile:
    """An rclpy profile offering what a recorded publisher offered (reliability and durability).

    Keep-last ``depth``; deadline and liveliness stay at their defaults, which match any subscriber.
    """
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.BEST_EFFORT if profile.reliability == "best_effort"
        else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if profile.durability == "transient_local"
        else DurabilityPolicy.VOLATILE,
        liveliness=LivelinessPolicy.AUTOMATIC)
