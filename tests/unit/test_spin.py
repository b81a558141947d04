"""spin_nodes: an error while SIGINT shuts rclpy down (from rclpy's own thread) is the shut-down, not a failure."""
import time

import pytest

import mb_rig_common.spin as spin


class _FailingExecutor:
    def add_node(self, node):
        pass

    def spin(self):
        raise RuntimeError("Unable to convert call argument '0' to Python object")


def test_an_error_just_before_rclpy_goes_down_ends_the_spin_cleanly(monkeypatch):
    down_at = time.monotonic() + 0.2  # the context goes down a moment after the take failed
    monkeypatch.setattr(spin.rclpy, 'ok', lambda: time.monotonic() < down_at)
    monkeypatch.setattr(spin.rclpy, 'try_shutdown', lambda: None)
    assert spin.spin_nodes([], _FailingExecutor()) == 0


def test_an_error_with_rclpy_up_is_raised(monkeypatch):
    monkeypatch.setattr(spin.rclpy, 'ok', lambda: True)
    monkeypatch.setattr(spin.rclpy, 'try_shutdown', lambda: None)
    monkeypatch.setattr(spin, 'SHUTDOWN_WAIT_S', 0.05)
    with pytest.raises(RuntimeError, match='Unable to convert'):
        spin.spin_nodes([], _FailingExecutor())
