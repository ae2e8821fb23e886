"""Publishes detections as geometry_msgs/PoseArray, one topic per label, every 0.2 s:
  * roomtour/detections/dirt:   2 poses in frame `camera`, reliable (rclcpp's default QoS)
  * roomtour/detections/marker: 1 pose in frame `map`, best effort (sensor-data QoS)
"""
import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from geometry_msgs.msg import Pose, PoseArray

from common import ready, spin


def pose(x, y, z):
    p = Pose()
    p.position.x, p.position.y, p.position.z = x, y, z
    p.orientation.w = 1.0
    return p


def main():
    rclpy.init()
    node = Node("fake_detector")
    dirt = node.create_publisher(PoseArray, "roomtour/detections/dirt",
                                 QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    marker = node.create_publisher(PoseArray, "roomtour/detections/marker", qos_profile_sensor_data)

    def tick():
        now = node.get_clock().now().to_msg()
        d = PoseArray()
        d.header.frame_id, d.header.stamp = "camera", now
        d.poses = [pose(1.0, 0.0, -0.5), pose(1.5, 0.5, -0.5)]
        dirt.publish(d)
        m = PoseArray()
        m.header.frame_id, m.header.stamp = "map", now
        m.poses = [pose(3.0, 4.0, 1.2)]
        marker.publish(m)

    node.create_timer(0.2, tick)
    ready("detection_publisher")
    spin(node)


if __name__ == "__main__":
    main()
