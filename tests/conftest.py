"""Shared fixtures. ROS tests take the ``ros`` fixture: a private domain, torn down whatever happens."""
import os
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # bench/ for the tests that check it

os.environ.setdefault('ROS_AUTOMATIC_DISCOVERY_RANGE', 'LOCALHOST')
os.environ.setdefault('MPLBACKEND', 'Agg')


@pytest.fixture
def ros():
    from harness import RosHarness, next_domain_id
    harness = RosHarness(next_domain_id())
    try:
        yield harness
    finally:
        harness.close()
