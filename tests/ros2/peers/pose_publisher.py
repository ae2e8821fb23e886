"""Publishes the robot pose once on `amcl_pose`, transient local, like Nav2's AMCL:
(1.5, -0.5) with yaw 0.3 in the map frame."""
import math

import rclpy
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from geometry_msgs.msg import PoseWithCovarianceStamped

from common import ready, spin


def main():
    rclpy.init()
    node = Node("fake_amcl")
    qos = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                     reliability=ReliabilityPolicy.RELIABLE)
    pub = node.create_publisher(PoseWithCovarianceStamped, "amcl_pose", qos)
    msg = PoseWithCovarianceStamped()
    msg.header.frame_id = "map"
    msg.header.stamp.sec, msg.header.stamp.nanosec = 1234, 500_000_000
    msg.pose.pose.position.x, msg.pose.pose.position.y = 1.5, -0.5
    msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(0.15), math.cos(0.15)
    msg.pose.covariance[0] = msg.pose.covariance[7] = 0.01
    msg.pose.covariance[35] = 0.02
    pub.publish(msg)
    ready("pose_publisher")
    spin(node)


if __name__ == "__main__":
    main()
