"""The rig's QoS profiles, one per kind of stream (each chosen on purpose; see the comments)."""
from __future__ import annotations

import os
from pathlib import Path

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

# Sample blocks (/rig/truth, /sensors/*), on both ends: reliable, and transient-local with a history deeper than
# any pacing window, so that a consumer whose reader the publisher matches only after the first blocks were sent
# (discovery is not symmetric) still receives them: lock-step never waits on a block that was lost.
BLOCK_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=200,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
# /rig/progress: reliable, volatile (a late joiner needs only the next report).
PROGRESS_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=100)
# /rig/events: late joiners (a recorder, a runner) still get the run's events.
EVENT_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=100,
                       durability=DurabilityPolicy.TRANSIENT_LOCAL)
# /rig/state: a low-rate status stream.
STATE_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10)
# /clock, as ROS expects of it: best effort, depth 1.
CLOCK_QOS = QoSProfile(reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST, depth=1)
# /analysis/*: a result published once per record; a late reader still gets the last ones.
RESULT_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10,
                        durability=DurabilityPolicy.TRANSIENT_LOCAL)
# /diagnostics: as diagnostic_updater publishes it (reliable, volatile, a short history).
DIAGNOSTICS_QOS = QoSProfile(reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST, depth=10)

# The event_callbacks of the rig's own publishers and subscriptions: none. By default rclpy gives every endpoint two
# QoS event handlers (incompatible QoS, incompatible type: a log line when a peer asks for what the endpoint does not
# offer), each a waitable that a single-threaded executor walks through on every wake-up: the 84 of the six
# instruments' process made one executor iteration 340 us instead of 180 us. The rig's endpoints use the profiles
# above; a peer that asks for an incompatible QoS still says so in its own log.
QUIET_PUBLISHER = PublisherEventCallbacks(use_default_callbacks=False)
QUIET_SUBSCRIPTION = SubscriptionEventCallbacks(use_default_callbacks=False)

# What the ROS QoS cannot say: Fast DDS writer timing per topic (the file's comments say why). Every process of the
# rig is started with it (mb_campaigns.graph.launch, ./rig); a profiles file of the user's own comes first.
DDS_PROFILES_FILE = Path(__file__).with_name("fastdds_profiles.xml")
DDS_PROFILES_VARIABLE = "FASTRTPS_DEFAULT_PROFILES_FILE"


def with_dds_profiles(env: dict | None = None) -> dict:
    """``env`` (default: this process's environment) with the rig's Fast DDS profiles unless it names its own."""
    env = dict(os.environ if env is None else env)
    env.setdefault(DDS_PROFILES_VARIABLE, str(DDS_PROFILES_FILE))
    return env
