"""The ``foxglove_view`` node: the running rig over the Foxglove WebSocket protocol (``foxglove-sdk``).

Every topic of the graph is served with its ``ros2msg`` schema and its CDR bytes as rclpy hands them over (raw
subscriptions, new topics as they appear). Beside them:

- ``/view/<instrument>`` (JSON): each instrument's samples unpacked into one record per sample, decimated to
  ``view_rate_hz``, stamped with the sample's simulated time; the fields are the channel names, the units are in
  the schema's descriptions (:mod:`mb_view.samples`);
- ``/view/rotor`` (``visualization_msgs/msg/MarkerArray``): the rotor body tilted as ``/rig/state`` says, the two
  bearing planes, the orbit trail of the laser target (:mod:`mb_view.markers`).

Log times are simulated time: a message's header stamp where it has one, else the last ``/clock``; the server
broadcasts ``/clock`` as its time. Run: ``./rig view`` or ``./rig run mb_view foxglove_view --ros-args -p port:=N``.
"""
from __future__ import annotations

import argparse
import sys

import foxglove
from foxglove import Channel, Schema
from foxglove.websocket import Capability
from mb_interfaces.msg import RotorState
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.serialization import deserialize_message, serialize_message

from mb_recording.cdr import leading_stamp_ns, read_sample_block
from mb_recording.recorder import RELIABLE_DEPTH, header_first
from mb_recording.ros_support import SAMPLE_BLOCK_TYPE, matching_qos, message_class
from mb_recording.schema import InterfaceNotFoundError, message_definition
from mb_recording.view_records import view_records, view_schema, view_stride
from mb_rig_common.ros_params import declare_plain
from mb_rig_common.spin import init, start_and_spin
from mb_rig_common.topics import CLOCK, SENSOR_PREFIX, STATE, sensor

from . import graph
from .markers import RotorGeometry, RotorMarkers

VIEW_PREFIX = '/view/'
ROTOR_MARKERS = VIEW_PREFIX + 'rotor'
MARKER_TYPE = 'visualization_msgs/msg/MarkerArray'
LASER = sensor('laser_displacement')


def ros2msg_channel(topic: str, type_name: str, definition: str) -> Channel:
    """A Foxglove channel of CDR messages with the ``ros2msg`` schema rosbag2 would record."""
    return Channel(topic, schema=Schema(name=type_name, encoding='ros2msg', data=definition.encode()),
                   message_encoding='cdr')


class FoxgloveView(Node):
    """Serve the rig's topics, the unpacked instrument samples and the rotor markers; see the module docstring.

    Parameters (ROS)
    ----------------
    host : string
        Address the WebSocket server binds to (default ``127.0.0.1``: this machine only).
    port : int
        Its port (default 8765; 0 picks a free one, logged at start-up).
    view_rate_hz : double
        Samples per second per instrument on ``/view/<instrument>`` [Hz].
    discovery_period : double
        Wall time between looks for new topics [s].
    exaggeration : double
        Magnification of the rotor's displacements and tilts in ``/view/rotor``.
    trail_points : int
        Laser samples in the orbit trail.
    rotor_radius_m, upper_bearing_m, lower_bearing_m, laser_height_m : double
        The drawn geometry (:class:`mb_view.markers.RotorGeometry`; defaults of the ``wang2005`` preset) [m].
    """

    def __init__(self, **kwargs):
        super().__init__('foxglove_view', **kwargs)
        g = RotorGeometry()
        declare_plain(self, [
            ('host', '127.0.0.1', 'address the WebSocket server binds to'),
            ('port', 8765, 'port of the WebSocket server (0: a free one)'),
            ('view_rate_hz', 200.0, 'samples per second per instrument on /view/<instrument> [Hz]'),
            ('discovery_period', 0.5, 'wall time between looks for new topics [s]'),
            ('exaggeration', g.exaggeration, 'magnification of the rotor displacements and tilts in /view/rotor'),
            ('trail_points', g.trail_points, 'laser samples in the orbit trail'),
            ('rotor_radius_m', g.radius_m, 'radius of the drawn rotor body [m]'),
            ('upper_bearing_m', g.upper_bearing_m, 'centre of mass to the upper bearing plane [m]'),
            ('lower_bearing_m', g.lower_bearing_m, 'centre of mass to the lower bearing plane [m]'),
            ('laser_height_m', g.laser_height_m, 'height of the laser target above the centre of mass [m]'),
        ])
        value = self.get_parameter
        port = int(value('port').value)
        if not 0 <= port <= 65535:
            raise ValueError(f'port={port} is not a TCP port (0 to 65535)')
        self.view_rate_hz = float(value('view_rate_hz').value)
        if not self.view_rate_hz > 0:
            raise ValueError(f'view_rate_hz={self.view_rate_hz} must be a positive rate in Hz')
        self.markers = RotorMarkers(RotorGeometry(
            radius_m=float(value('rotor_radius_m').value), upper_bearing_m=float(value('upper_bearing_m').value),
            lower_bearing_m=float(value('lower_bearing_m').value),
            laser_height_m=float(value('laser_height_m').value), exaggeration=float(value('exaggeration').value),
            trail_points=int(value('trail_points').value)))
        host = value('host').value
        try:
            self.server = foxglove.start_server(name='mb-rig', host=host, port=port, capabilities=[Capability.Time])
        except RuntimeError as error:
            raise OSError(f'cannot serve on {host}:{port}: {error}') from error
        self.channels: dict[str, Channel] = {}
        self.header_topics: set[str] = set()
        self.views: dict[str, tuple[Channel, int]] = {}
        self.subscriptions_by_topic: dict[str, object] = {}
        self.marker_channel = ros2msg_channel(ROTOR_MARKERS, MARKER_TYPE, message_definition(MARKER_TYPE))
        self.clock_ns: int | None = None
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.discovery_timer = self.create_timer(float(value('discovery_period').value), self.discover, clock=wall)
        self.discover()
        self.url = f'ws://{host}:{self.server.port}'
        self.get_logger().info(f'Foxglove WebSocket server on {self.url}')

    def discover(self) -> None:
        """Subscribe raw to every published topic not served yet, and advertise it."""
        for topic, (type_name, publishers) in graph.published_topics(self).items():
            if topic in self.subscriptions_by_topic:
                continue
            try:
                msg_class = message_class(type_name)
                definition = message_definition(type_name)
            except (ImportError, InterfaceNotFoundError, ValueError) as error:
                self.subscriptions_by_topic[topic] = None
                self.get_logger().warning(f'not serving {topic} ({type_name}): {error}')
                continue
            self.channels[topic] = ros2msg_channel(topic, type_name, definition)
            if header_first(definition):
                self.header_topics.add(topic)
            unpack = type_name == SAMPLE_BLOCK_TYPE and topic.startswith(SENSOR_PREFIX)
            self.subscriptions_by_topic[topic] = self.create_subscription(
                msg_class, topic, lambda data, topic=topic, unpack=unpack: self.on_message(topic, data, unpack),
                matching_qos(publishers, RELIABLE_DEPTH), raw=True)
            self.get_logger().info(f'serving {topic} ({type_name})')

    def on_message(self, topic: str, data: bytes, unpack: bool) -> None:
        """Forward one raw message; unpack instrument blocks, follow the clock, draw the rotor on each state."""
        if topic == CLOCK:
            self.clock_ns = leading_stamp_ns(data)
            if self.clock_ns is not None:
                self.server.broadcast_time(self.clock_ns)
        log_ns = leading_stamp_ns(data) if topic in self.header_topics else self.clock_ns
        self.channels[topic].log(data, log_time=log_ns)
        if unpack:
            self.unpack(topic, data)
        elif topic == STATE:
            state = deserialize_message(data, RotorState)
            self.marker_channel.log(serialize_message(self.markers.array(state)), log_time=log_ns)

    def unpack(self, topic: str, data: bytes) -> None:
        """Log an instrument block as one record per kept sample on ``/view/<instrument>``."""
        block = read_sample_block(data)
        instrument = topic[len(SENSOR_PREFIX):]
        if instrument not in self.views:
            schema = view_schema(instrument, block.channel_names, block.units)
            self.views[instrument] = (Channel(VIEW_PREFIX + instrument, schema=schema),
                                      view_stride(block.sample_rate_hz, self.view_rate_hz))
        channel, stride = self.views[instrument]
        for t_ns, record in view_records(block, stride):
            channel.log(record, log_time=t_ns)
            if topic == LASER:
                self.markers.add_laser(record['x'], record['y'])

    def destroy_node(self):
        """Stop the WebSocket server with the node."""
        self.server.stop()
        return super().destroy_node()


def main(args: list[str] | None = None, domain: int | None = None) -> int:
    """Run the view until Ctrl-C (exit 0); 2 when a parameter is refused or the address cannot be bound."""
    init(sys.argv if args is None else args, domain)
    return start_and_spin([FoxgloveView], refused=(ValueError, OSError), prefix='foxglove_view')


def view_command(argv: list[str]) -> int:
    """``./rig view``: the Foxglove WebSocket server over the running rig, until Ctrl-C."""
    parser = argparse.ArgumentParser(prog='rig view', description=view_command.__doc__)
    parser.add_argument('--port', type=int, default=8765, help='port of the WebSocket server (default 8765)')
    parser.add_argument('--host', default='127.0.0.1', help='address to bind to (default 127.0.0.1)')
    parser.add_argument('--domain', type=int, help='ROS domain id (default: ROS_DOMAIN_ID)')
    parser.add_argument('--view-rate', type=float, default=200.0, help='samples per second per instrument [Hz]')
    args = parser.parse_args(argv)
    return main(['rig view', '--ros-args', '-p', f'port:={args.port}', '-p', f'host:={args.host}',
                 '-p', f'view_rate_hz:={args.view_rate}'], args.domain)


if __name__ == '__main__':
    sys.exit(main())
