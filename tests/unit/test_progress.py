"""ProgressReporter's throttle: at most one report per interval, and one at least every ``max_held_blocks``."""
import pytest

from mb_rig_common.progress import ProgressReporter


class _Node:
    """What a reporter uses of a node: a publisher that keeps what it is given, a timer that never fires."""

    class _Timer:
        timer_period_ns = 0

        def reset(self):
            pass

        def cancel(self):
            pass

    def __init__(self):
        self.published = []
        node = self

        class _Publisher:
            def publish(self, msg):
                node.published.append(msg)
        self._publisher = _Publisher()

    def create_publisher(self, *args, **kwargs):
        return self._publisher

    def create_timer(self, *args, **kwargs):
        return self._Timer()

    def get_fully_qualified_name(self):
        return '/consumer'


@pytest.mark.parametrize('max_held, reported', [(0, [1]), (5, [1, 6, 11]), (1, list(range(1, 13)))])
def test_reports_within_one_interval_go_out_by_count_only_when_asked(max_held, reported):
    node = _Node()
    reporter = ProgressReporter(node, min_interval_s=3600.0, max_held_blocks=max_held)  # the interval never ends
    for blocks in range(1, 13):
        reporter.update(blocks * 1_000_000, blocks, 0)
    assert [m.blocks_processed for m in node.published] == reported
    assert [m.header.stamp.nanosec for m in node.published] == [b * 1_000_000 for b in reported]
