"""A robot's tf tree and detections in its camera frame, for the tf peer test:
  * /tf_static (reliable, transient local, depth 1, like tf2's StaticTransformBroadcaster):
      base_link -> camera_link (0.2 m ahead, 0.4 m up, pitched 0.3 rad down),
      camera_link -> camera_optical (the optical convention: z forward, x right, y down)
  * /tf (reliable, volatile, depth 100, like tf2's TransformBroadcaster) at 50 Hz:
      map -> odom (fixed offset, as AMCL publishes it), odom -> base_link (driving a circle)
  * roomtour/detections/tf_camera: landmark A = map (2.0, 1.0, 0.1), seen in camera_optical
  * roomtour/detections/tf_base:   landmark B = map (-0.5, 0.8, 0.0), seen in base_link
  * roomtour/detections/tf_stale:  landmark A in camera_optical, stamped 60 s ago (past the
    tf window: the adapter must drop it)
Detections go out at 10 Hz, stamped 0.1 s in the past like a camera pipeline's, each computed
from the exact (analytic) poses at its stamp, so the adapter has to interpolate /tf to place it.
"""
import math

import numpy as np
import rclpy
from geometry_msgs.msg import Pose, PoseArray, TransformStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from tf2_msgs.msg import TFMessage

from common import ready, spin

LANDMARK_A = np.array([2.0, 1.0, 0.1])
LANDMARK_B = np.array([-0.5, 0.8, 0.0])
OMEGA = 0.5  # rad/s around the circle
LATENCY_S = 0.1


def rot_rpy(roll, pitch, yaw):
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch),
                              math.sin(pitch), math.cos(yaw), math.sin(yaw))
    return np.array([[cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
                     [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
                     [-sp, cp * sr, cp * cr]])


def iso(t, r):
    m = np.eye(4)
    m[:3, :3], m[:3, 3] = r, t
    return m


def quat(r):
    """(x, y, z, w) of a rotation matrix (Shepperd's method, w branch is enough here)."""
    w = math.sqrt(max(0.0, 1.0 + r[0, 0] + r[1, 1] + r[2, 2])) / 2.0
    if w > 1e-6:
        return ((r[2, 1] - r[1, 2]) / (4 * w), (r[0, 2] - r[2, 0]) / (4 * w),
                (r[1, 0] - r[0, 1]) / (4 * w), w)
    # 180 degree rotations: from the largest diagonal element.
    i = int(np.argmax(np.diag(r)))
    j, k = (i + 1) % 3, (i + 2) % 3
    v = [0.0, 0.0, 0.0]
    v[i] = math.sqrt(max(0.0, 1.0 + r[i, i] - r[j, j] - r[k, k])) / 2.0
    v[j] = (r[j, i] + r[i, j]) / (4 * v[i])
    v[k] = (r[k, i] + r[i, k]) / (4 * v[i])
    return (v[0], v[1], v[2], (r[k, j] - r[j, k]) / (4 * v[i]))


MAP_ODOM = iso([0.3, -0.2, 0.0], rot_rpy(0.0, 0.0, 0.1))
BASE_CAMERA = iso([0.2, 0.0, 0.4], rot_rpy(0.0, 0.3, 0.0))
CAMERA_OPTICAL = iso([0.0, 0.0, 0.0], rot_rpy(-math.pi / 2, 0.0, -math.pi / 2))


def odom_base(t):
    a = OMEGA * t
    return iso([1.0 + 0.5 * math.cos(a), 0.5 * math.sin(a), 0.0], rot_rpy(0.0, 0.0, a + math.pi / 2))


def stamped(parent, child, m, stamp):
    ts = TransformStamped()
    ts.header.frame_id, ts.header.stamp, ts.child_frame_id = parent, stamp, child
    ts.transform.translation.x, ts.transform.translation.y, ts.transform.translation.z = m[:3, 3]
    q = quat(m[:3, :3])
    (ts.transform.rotation.x, ts.transform.rotation.y, ts.transform.rotation.z,
     ts.transform.rotation.w) = q
    return ts


def seen(frame_from_map, landmark, frame, stamp):
    p = frame_from_map @ np.append(landmark, 1.0)
    msg = PoseArray()
    msg.header.frame_id, msg.header.stamp = frame, stamp
    pose = Pose()
    pose.position.x, pose.position.y, pose.position.z = (float(v) for v in p[:3])
    pose.orientation.w = 1.0
    msg.poses = [pose]
    return msg


def main():
    rclpy.init()
    node = Node("fake_tf")
    static_qos = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                            durability=DurabilityPolicy.TRANSIENT_LOCAL)
    tf_qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                        durability=DurabilityPolicy.VOLATILE)
    tf_static = node.create_publisher(TFMessage, "/tf_static", static_qos)
    tf = node.create_publisher(TFMessage, "/tf", tf_qos)
    det_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    on_camera = node.create_publisher(PoseArray, "roomtour/detections/tf_camera", det_qos)
    on_base = node.create_publisher(PoseArray, "roomtour/detections/tf_base", det_qos)
    stale = node.create_publisher(PoseArray, "roomtour/detections/tf_stale", det_qos)

    zero = Time().to_msg()
    tf_static.publish(TFMessage(transforms=[
        stamped("base_link", "camera_link", BASE_CAMERA, zero),
        stamped("camera_link", "camera_optical", CAMERA_OPTICAL, zero),
    ]))

    def tick_tf():
        now = node.get_clock().now()
        t = now.nanoseconds * 1e-9
        tf.publish(TFMessage(transforms=[
            stamped("map", "odom", MAP_ODOM, now.to_msg()),
            stamped("odom", "base_link", odom_base(t), now.to_msg()),
        ]))

    def tick_detections():
        at = node.get_clock().now() - rclpy.duration.Duration(seconds=LATENCY_S)
        t = at.nanoseconds * 1e-9
        map_base = MAP_ODOM @ odom_base(t)
        map_optical = map_base @ BASE_CAMERA @ CAMERA_OPTICAL
        on_camera.publish(seen(np.linalg.inv(map_optical), LANDMARK_A, "camera_optical", at.to_msg()))
        on_base.publish(seen(np.linalg.inv(map_base), LANDMARK_B, "base_link", at.to_msg()))
        old = at - rclpy.duration.Duration(seconds=60.0)
        stale.publish(seen(np.linalg.inv(map_optical), LANDMARK_A, "camera_optical", old.to_msg()))

    node.create_timer(0.02, tick_tf)
    node.create_timer(0.1, tick_detections)
    ready("tf_publisher")
    spin(node)


if __name__ == "__main__":
    main()
