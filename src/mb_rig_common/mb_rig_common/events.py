"""``mb_interfaces/RigEvent`` details: the key/value strings an event carries beside its figure (no rclpy)."""
from __future__ import annotations


def event_detail(event, key: str) -> str | None:
    """Value of one of the event's key/value details, or None."""
    for k, v in zip(event.keys, event.values):
        if k == key:
            return v
    return None
