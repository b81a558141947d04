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
        self.timer = self._Timer()
        return self.timer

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


def test_the_interval_follows_the_mode_of_the_run_started(monkeypatch):
    """A block every 62.5 ms of wall time: each reported in fast mode, one in four in realtime (0.25 s apart)."""
    from mb_interfaces.msg import RigEvent

    import mb_rig_common.progress as progress
    now = [1000.0]
    monkeypatch.setattr(progress.time, 'monotonic', lambda: now[0])
    node = _Node()
    reporter = ProgressReporter(node)

    def run(blocks):
        node.published.clear()
        for k in range(1, blocks + 1):
            now[0] += 0.0625  # exact in binary, as are the sums
            reporter.update(k, k, 0)
        return [m.blocks_processed for m in node.published]

    def event(kind, mode):
        return RigEvent(type=kind, keys=['mode'], values=[mode])
    assert run(20) == list(range(1, 21))
    reporter.follow(event(RigEvent.RUN_STARTED, 'realtime'))
    assert run(20) == [4, 8, 12, 16, 20]
    # a report held back is sent by the timer one gap between blocks after the interval: the next block's, if it comes
    assert node.timer.timer_period_ns == 250_000_000
    reporter.follow(event(RigEvent.PARAMETER_CHANGED, 'fast'))  # not a run's start: no change
    assert run(8) == [4, 8]
    reporter.follow(event(RigEvent.RUN_STARTED, 'fast'))
    assert run(10) == list(range(1, 11))
