"""One rig per ROS domain: a graph on a domain is found, a pinned busy domain refused, a random one drawn free."""
import random

import pytest

from mb_rig_common import domains


def test_a_domain_with_the_rig_on_it_is_refused_naming_what_runs_there(ros, monkeypatch):
    ros.start('mb_sim', 'rotor_sim', params={'running': False})
    ros.spin_until(lambda: 'rotor_sim' in ros.node.get_node_names(), 60, 'rotor_sim on the graph')
    wait = 5.0  # discovery under load: generous (a false 'free' is what the check exists to avoid)
    found = domains.nodes_on_domain(ros.domain_id, wait, until=lambda names: {'/rotor_sim', ros.name} <= set(names))
    assert '/rotor_sim' in found and ros.name in found
    assert domains.rig_nodes(found) == ['/rotor_sim']  # the harness is not a node of the rig
    with pytest.raises(domains.DomainBusy, match=rf'ROS domain {ros.domain_id} already has a graph of the rig '
                                                 r'\(/rotor_sim\)'):
        domains.check_domain(ros.domain_id, wait)
    # the only candidate is busy: no domain is handed out
    monkeypatch.setattr(domains, 'DRAWN_DOMAINS', (ros.domain_id,))
    with pytest.raises(domains.DomainBusy, match=f'no free ROS domain among \\[{ros.domain_id}\\]'):
        domains.free_domain(attempts=3, wait_s=wait)


def test_a_drawn_domain_is_in_the_allowed_ranges_and_has_nobody_on_it():
    domain = domains.free_domain(rng=random.Random(7), wait_s=0.5)
    assert domain in domains.DRAWN_DOMAINS and domain != 0
    assert 1 <= domain <= 101 or 215 <= domain <= 232
    assert domains.nodes_on_domain(domain, wait_s=0.5) == []
    domains.check_domain(domain, wait_s=0.5)  # nothing of the rig there: no refusal
    with pytest.raises(ValueError, match='from 0 to 232'):
        domains.check_domain(233)
