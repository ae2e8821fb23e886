"""Writes every std_msgs/String received on `roomtour/status` as one line to the file given."""
import sys

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from std_msgs.msg import String

from common import ready, spin


def main():
    out = open(sys.argv[1], "a", buffering=1)
    rclpy.init()
    node = Node("status_listener")
    qos = QoSProfile(depth=10, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(String, "roomtour/status", lambda m: out.write(m.data + "\n"), qos)
    ready("status_listener")
    spin(node)


if __name__ == "__main__":
    main()
