"""The rig's realtime message pattern on bare rclpy nodes that do no work: the floor of what ROS itself costs.

The baseline of ``ros_realtime_cpu_percent``. Per block of ``block_s`` (a steady timer, as rotor_sim sleeps
until each block is due):

- ``sim``: a truth-sized ``SampleBlock`` (every truth channel of ``mb_sim.state.TRUTH_CHANNELS`` at rotor_sim's
  20 kHz), a ``/clock`` and a ``RotorState``, on the rig's topics' QoS;
- ``instruments``: one process holding a node per instrument of ``mb_sensors.models.INSTRUMENTS``, each with
  ``use_sim_time`` (so each hears ``/clock``), one truth subscription handed to all of them; per truth block each
  node publishes a block of zeros shaped as its instrument's output (its channels at its rate) and a
  ``Progress``;
- ``sink``: takes every instrument block and the progress, as the bench's consumer does.

Nothing is computed, checked or logged: the CPU of ``sim`` + ``instruments`` is the per-message cost of the
rig's message pattern. Run one role: ``python -m bench.bare_ros ROLE BLOCK_S`` (on the caller's ROS domain).

One more role is no part of that pattern: ``analyses``, one process holding three nodes named as the analysis nodes,
each subscribed to the instrument topics its namesake reads by default (``mb_rig_common.topics.ANALYSIS_INPUTS``)
and reporting on ``/rig/progress`` as it does (``mb_rig_common.progress``), and doing nothing else: what a
lock-step replay into the analyses costs with no analysis in it (``replay_rtf``'s ``bare_consumers_rtf``).
``BLOCK_S`` (> 0) is not used there.
"""
from __future__ import annotations

import array
import sys

TRUTH_RATE_HZ = 20_000.0  # rotor_sim's default truth_rate_hz
ROLES = ('sim', 'instruments', 'sink', 'analyses')


def _topic(name: str) -> str:
    return f'/bare/{name}'


def main(argv: list[str]) -> int:
    role, block_s = argv[0], float(argv[1])
    if role not in ROLES or not block_s > 0:
        print(f'usage: python -m bench.bare_ros ROLE BLOCK_S, ROLE one of {ROLES}, BLOCK_S > 0 [s]', file=sys.stderr)
        return 2
    import rclpy
    from mb_interfaces.msg import Progress, RotorState, SampleBlock
    from rclpy.clock import Clock, ClockType
    from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rosgraph_msgs.msg import Clock as ClockMsg

    from mb_rig_common import topics
    from mb_rig_common.qos import BLOCK_QOS, CLOCK_QOS, PROGRESS_QOS, STATE_QOS
    from mb_sensors.models import INSTRUMENTS
    from mb_sim.state import TRUTH_CHANNELS

    rclpy.init(args=argv)
    executor = SingleThreadedExecutor()
    n = max(1, round(block_s * TRUTH_RATE_HZ))
    if role == 'sim':
        node = rclpy.create_node('bare_sim')
        truth = node.create_publisher(SampleBlock, _topic('truth'), BLOCK_QOS)
        clock = node.create_publisher(ClockMsg, topics.CLOCK, CLOCK_QOS)
        state = node.create_publisher(RotorState, _topic('state'), STATE_QOS)
        data = array.array('d', bytes(8 * len(TRUTH_CHANNELS) * n))
        names = [name for name, _ in TRUTH_CHANNELS]
        published = [0]

        def tick() -> None:
            msg = SampleBlock(first_index=published[0], samples_per_channel=n, sample_rate_hz=TRUTH_RATE_HZ,
                              channel_names=names, data=data)
            truth.publish(msg)
            published[0] += n
            clock.publish(ClockMsg(clock=msg.header.stamp))
            state.publish(RotorState())
        node.create_timer(block_s, tick, clock=Clock(clock_type=ClockType.STEADY_TIME))
        nodes = [node]
    elif role == 'instruments':
        nodes = [rclpy.create_node(f'bare_{name}', parameter_overrides=[Parameter('use_sim_time', value=True)])
                 for name in INSTRUMENTS]
        outputs = []
        for node, spec in zip(nodes, INSTRUMENTS.values()):
            m = max(1, round(n * spec.sample_rate_hz / TRUTH_RATE_HZ))
            outputs.append((node.create_publisher(SampleBlock, _topic(spec.name), BLOCK_QOS),
                            node.create_publisher(Progress, _topic('progress'), PROGRESS_QOS),
                            m, array.array('d', bytes(8 * len(spec.channels) * m)), node.get_fully_qualified_name()))

        def on_truth(msg) -> None:
            for block, progress, m, zeros, name in outputs:
                block.publish(SampleBlock(first_index=msg.first_index, samples_per_channel=m, data=zeros))
                progress.publish(Progress(node=name, header=msg.header))
        nodes[0].create_subscription(SampleBlock, _topic('truth'), on_truth, BLOCK_QOS)
    elif role == 'analyses':
        from mb_rig_common.progress import ProgressReporter
        from mb_rig_common.stamps import block_end_ns
        nodes = []
        for name, inputs in topics.ANALYSIS_INPUTS.items():
            node = rclpy.create_node(name, parameter_overrides=[Parameter('use_sim_time', value=True)])
            reporter, ends, taken = ProgressReporter(node), {}, [0]

            def on_block(msg, topic, reporter=reporter, ends=ends, taken=taken) -> None:
                ends[topic] = block_end_ns(msg)
                taken[0] += 1
                reporter.update(min(ends.values()), taken[0], 0)
            for instrument in inputs.values():
                topic = topics.sensor(instrument)
                reporter.watch(node.create_subscription(SampleBlock, topic, lambda m, t=topic, f=on_block: f(m, t),
                                                        BLOCK_QOS))
            nodes.append(node)
    else:
        node = rclpy.create_node('bare_sink')
        for name in INSTRUMENTS:
            node.create_subscription(SampleBlock, _topic(name), lambda msg: None, BLOCK_QOS)
        node.create_subscription(Progress, _topic('progress'), lambda msg: None, PROGRESS_QOS)
        nodes = [node]
    for node in nodes:
        executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main(sys.argv[1:]))
