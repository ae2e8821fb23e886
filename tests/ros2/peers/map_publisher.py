"""Publishes one 5 x 4 map on `map` once, transient local, like Nav2's map_server.

Cell (x, y) (ROS order: data[x + y * width], y = 0 is the bottom row) is 100 (occupied) on the
diagonal x == y, -1 (unknown) in column x == 4, and 0 (free) elsewhere, so a reader can tell
whether it flipped the rows. Resolution 0.25 m, origin (-1.0, -2.0, yaw 0).
"""
import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from nav_msgs.msg import OccupancyGrid

from common import ready, spin

W, H = 5, 4


def main():
    rclpy.init()
    node = Node("fake_map_server")
    qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(OccupancyGrid, "map", qos)
    msg = OccupancyGrid()
    msg.header.frame_id = "map"
    msg.header.stamp = node.get_clock().now().to_msg()
    msg.info.resolution = 0.25
    msg.info.width, msg.info.height = W, H
    msg.info.origin.position.x, msg.info.origin.position.y = -1.0, -2.0
    msg.info.origin.orientation.w = 1.0
    msg.data = [100 if x == y else (-1 if x == 4 else 0) for y in range(H) for x in range(W)]
    pub.publish(msg)  # once: late subscribers get it from the transient-local history
    ready("map_publisher")
    spin(node)


if __name__ == "__main__":
    main()
