"""A fake Nav2 navigate_to_pose server (nav2_msgs/action/NavigateToPose, Jazzy layout).

What it does depends on the goal, so that one server covers every adapter test:
  * x >= 1000        -> goal rejected
  * frame_id != map  -> aborted, error_code 9002 (TF_ERROR)
  * x < 0            -> 2 feedbacks, then aborted with error_code 9100 (ERROR_NO_PATH) and
                        error_msg 'fake nav2: no path to (x, y)'
  * x == 99          -> feedback every 0.1 s until canceled (then CANCELED)
  * otherwise        -> 5 feedbacks 0.1 s apart while "driving" from (0, 0), then SUCCEEDED
Cancel requests are always accepted. Usage: fake_nav2.py [action_name]
"""
import math
import sys
import threading
import time

import rclpy
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from nav2_msgs.action import NavigateToPose

from common import ready, spin

ERROR_NO_PATH = 9100  # an error code outside Nav2's ranges, so the test sees ours
ERROR_TF = NavigateToPose.Result.TF_ERROR
HANG_X = 99.0
REJECT_X = 1000.0
STEPS = 5
PERIOD = 0.1


class FakeNav2(Node):
    def __init__(self, action_name):
        super().__init__("fake_bt_navigator")
        self._server = ActionServer(
            self, NavigateToPose, action_name,
            execute_callback=self.execute,
            goal_callback=self.on_goal,
            cancel_callback=lambda _goal: CancelResponse.ACCEPT,
            callback_group=ReentrantCallbackGroup())
        self._lock = threading.Lock()

    def log(self, text):
        print(text, flush=True)

    def on_goal(self, goal):
        p = goal.pose.pose.position
        if p.x >= REJECT_X:
            self.log(f"REJECT x={p.x}")
            return GoalResponse.REJECT
        self.log(f"ACCEPT x={p.x} y={p.y} frame={goal.pose.header.frame_id}")
        return GoalResponse.ACCEPT

    def feedback(self, x, y, yaw, remaining, started):
        fb = NavigateToPose.Feedback()
        fb.current_pose.header.frame_id = "map"
        fb.current_pose.header.stamp = self.get_clock().now().to_msg()
        fb.current_pose.pose.position.x = x
        fb.current_pose.pose.position.y = y
        fb.current_pose.pose.orientation.z = math.sin(yaw / 2)
        fb.current_pose.pose.orientation.w = math.cos(yaw / 2)
        elapsed = time.monotonic() - started
        fb.navigation_time.sec = int(elapsed)
        fb.navigation_time.nanosec = int((elapsed % 1) * 1e9)
        eta = remaining / 0.5  # "driving" at 0.5 m/s
        fb.estimated_time_remaining.sec = int(eta)
        fb.estimated_time_remaining.nanosec = int((eta % 1) * 1e9)
        fb.number_of_recoveries = 0
        fb.distance_remaining = float(remaining)
        return fb

    def execute(self, handle):
        goal = handle.request.pose
        p, q = goal.pose.position, goal.pose.orientation
        yaw = math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))
        result = NavigateToPose.Result()
        started = time.monotonic()
        if goal.header.frame_id != "map":
            result.error_code = ERROR_TF
            result.error_msg = f"fake nav2: goal frame {goal.header.frame_id!r} is not 'map'"
            handle.abort()
            return result
        steps = STEPS if p.x != HANG_X else None
        if p.x < 0:
            steps = 2
        dist = math.hypot(p.x, p.y)
        i = 0
        while steps is None or i < steps:
            if handle.is_cancel_requested:
                self.log("CANCELED")
                handle.canceled()
                return result
            frac = (i + 1) / (steps or 10**9)
            handle.publish_feedback(self.feedback(p.x * frac, p.y * frac, yaw, dist * (1 - frac), started))
            time.sleep(PERIOD)
            i += 1
        if p.x < 0:
            result.error_code = ERROR_NO_PATH
            result.error_msg = f"fake nav2: no path to ({p.x:.2f}, {p.y:.2f})"
            self.log("ABORT")
            handle.abort()
            return result
        self.log("SUCCEED")
        handle.succeed()
        return result


def main():
    action_name = sys.argv[1] if len(sys.argv) > 1 else "navigate_to_pose"
    rclpy.init()
    node = FakeNav2(action_name)
    ready(f"fake_nav2 {action_name}")
    spin(node, MultiThreadedExecutor(num_threads=8))


if __name__ == "__main__":
    main()
