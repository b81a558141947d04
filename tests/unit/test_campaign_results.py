"""A campaign point takes the analysis result that arrives after every consumer reported the data processed (a
result is a message on another topic than the progress: it may come later), and gives up after a timeout."""
from types import SimpleNamespace

import pytest

from mb_campaigns.runner import RigSession


def result_at(t):
    sec = int(t)
    return SimpleNamespace(header=SimpleNamespace(stamp=SimpleNamespace(sec=sec, nanosec=int((t - sec) * 1e9))),
                           status=0)


class LateDelivery:
    """An executor whose ``spin_once`` delivers ``messages`` into ``inbox`` one spin each, after ``delay`` spins."""

    def __init__(self, inbox, messages, delay):
        self.inbox, self.messages, self.delay, self.spins = inbox, list(messages), delay, 0

    def spin_once(self, timeout_sec):
        self.spins += 1
        if self.spins > self.delay and self.messages:
            self.inbox.append(self.messages.pop(0))


def session(tmp_path, messages, delay):
    s = RigSession(tmp_path, 'test', {}, {}, {}, {})
    s.results = {'damping': [result_at(0.5)], 'runout': [], 'friction': []}  # one from an earlier point
    s.t = 3.0
    s.progress = {}
    s.executor = LateDelivery(s.results['damping'], messages, delay)
    return s


def test_a_result_arriving_after_the_progress_is_waited_for(tmp_path):
    s = session(tmp_path, [result_at(2.9)], delay=5)
    found = s.wait_for_results('damping', 1.0, timeout=5.0)
    assert [m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 for m in found] == [pytest.approx(2.9)]
    assert s.executor.spins == 6  # it spun until the message came, not a fixed number of times


def test_no_result_within_the_timeout_gives_none(tmp_path):
    s = session(tmp_path, [], delay=0)
    assert s.wait_for_results('damping', 1.0, timeout=0.2) == []
    # a result stamped before the point (the earlier point's) is not this point's
    assert s.results['damping'] and s.wait_for_results('damping', 1.0, timeout=0.0) == []


def test_results_the_point_does_not_accept_are_not_taken(tmp_path):
    failed = result_at(2.0)
    failed.status = 3
    s = session(tmp_path, [failed, result_at(2.5)], delay=0)
    found = s.wait_for_results('damping', 1.0, accept=lambda m: m.status == 0, timeout=5.0)
    assert len(found) == 1 and found[0].header.stamp.nanosec == 500_000_000


@pytest.mark.parametrize('campaign, stopped_first', [('faults', True), ('runout', False)])
def test_a_procedure_with_nodes_of_its_own_stops_the_warm_graph_first(tmp_path, campaign, stopped_first):
    """The faults procedure starts its own graph (instruments on the base, the vibration monitor) in the caller's
    domain: a warm graph still up there (e.g. the action server's, after a runout goal) is stopped before it starts,
    so two simulations never share a domain; a campaign of the default graph runs on the warm one."""
    from mb_campaigns.runner import CampaignRunner, load_campaign

    events = []

    class Graph:
        session = object()

        def close(self):
            events.append('closed')

    runner = CampaignRunner(load_campaign(campaign), tmp_path, 'wang2005', {}, quick=True, graph=Graph())
    runner._run_all = lambda: events.append('runs') or []
    runner.run()
    assert events == (['closed', 'runs'] if stopped_first else ['runs'])
