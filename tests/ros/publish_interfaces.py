"""Publish one filled instance of every mb_interfaces type, each on its own topic, until stopped."""
import sys
from pathlib import Path

import rclpy
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))
from interface_samples import fill, message_types  # noqa: E402


def main():
    rclpy.init()
    node = rclpy.create_node('interface_publisher')
    qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    keep = []
    for name, cls in message_types():
        pub = node.create_publisher(cls, f'/interfaces/{name}', qos)
        pub.publish(fill(cls()))
        keep.append(pub)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == '__main__':
    main()
