"""A fake Nav2 robot for `roomtour run --nav ros2` tests, in one rclpy process:
  * `map`: the map of a map_server YAML (+ PGM P5 image), once, transient local, like map_server;
  * `amcl_pose`: the robot's pose, transient local, republished whenever it moves;
  * `navigate_to_pose` (nav2_msgs/action/NavigateToPose): drives the pose to the goal in 3 steps
    0.1 s apart with feedback, then SUCCEEDED;
  * `roomtour/detections/dirt`: the dirt spots within 2.5 m of the robot, PoseArray in `map`,
    every 0.2 s; with --tools also `roomtour/detections/wagon`: the tool wagon's marker, the same
    way;
  * with --tools, `change_tool` and `clean` (roomtour_interfaces/action/ChangeTool, Clean): the
    changer mounts a known tool when the robot is within 1.2 m of the wagon; the cleaner, with
    the vacuum mounted and the robot within 1.0 m of the target, removes the spots within the
    goal's radius (0.3 m when 0) of it, so they are not detected any more.
Usage: nav2_robot.py MAP.yaml [--abort-every N] [--abort-beyond-x X] [--die-after N] [--tools]
                      [--ros-args -r __ns:=/NS]
  --abort-every N:     every Nth goal is aborted after one step (error_code 9100, 'no path');
  --abort-beyond-x X:  so is every goal with x > X (a part of the map Nav2 cannot reach);
  --die-after N:       the process exits at once (no clean shutdown) on the Nth goal;
  --step-s S:          seconds per driving step (0.1; 3 steps per goal);
  --clean-s S:         seconds a Clean goal takes (0.2), with progress every 0.1 s;
  --obstacle X0 Y0 X1 Y1: a box Nav2's global costmap (`global_costmap/costmap`, transient local,
                       one full costmap the size of the map, empty at start) marks lethal from the
                       first goal on, mid-mission; it is cleared through
                       `global_costmap/costmap_updates` when the first goal with x > --clear-beyond-x
                       arrives, after asking roomtour's `roomtour/check_points` and
                       `roomtour/get_inflated_map` about it (CHECK / GETMAP lines);
  --clear-beyond-x X:  see --obstacle (never cleared without it);
  --lasting-obstacle X0 Y0 X1 Y1: a box marked lethal with --obstacle's, never cleared.
Prints one line per goal (GOAL n x y, SUCCEED/ABORT/DIE; TOOL name, CLEAN x y removed) for the
test to count; with --obstacle, OBSTACLE / CLEARED when the costmap changes, and IN_OBSTACLE after
GOAL for a goal inside the box while it is there.
"""
import argparse
import math
import os
import threading
import time

import yaml
import rclpy
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from geometry_msgs.msg import Point, Pose, PoseArray, PoseWithCovarianceStamped
from nav_msgs.msg import OccupancyGrid
from nav_msgs.srv import GetMap
from nav2_msgs.action import NavigateToPose
from map_msgs.msg import OccupancyGridUpdate
from roomtour_interfaces.srv import CheckPoints

from common import ready, spin
from tools_server import PERIOD as TOOLS_PERIOD, change_result, clean_result, phase, progress, serve

DIRT = [(1.0, 1.0), (4.0, 3.5), (7.0, 1.0)]
START = (0.5, 2.0, 0.0)
STEPS = 3
PERIOD = 0.1
SEE_M = 2.5
WAGON = (0.4, 0.6)
TOOLS = ("vacuum", "mop")
WAGON_REACH_M = 1.2
CLEAN_REACH_M = 1.0
CLEAN_RADIUS_M = 0.3
ERROR_NO_PATH = 9100


def read_pgm(path):
    """(width, height, pixels) of a binary PGM (P5, maxval 255)."""
    data = open(path, "rb").read()
    fields, pos = [], 0
    while len(fields) < 4:
        while data[pos:pos + 1].isspace():
            pos += 1
        if data[pos:pos + 1] == b"#":
            pos = data.index(b"\n", pos) + 1
            continue
        end = pos
        while not data[end:end + 1].isspace():
            end += 1
        fields.append(data[pos:end])
        pos = end
    assert fields[0] == b"P5" and fields[3] == b"255", "expected a P5 PGM with maxval 255"
    w, h = int(fields[1]), int(fields[2])
    return w, h, data[pos + 1:pos + 1 + w * h]


def load_map(yaml_path):
    """The map as nav_msgs/OccupancyGrid, thresholded like Nav2's map_server (trinary)."""
    meta = yaml.safe_load(open(yaml_path))
    w, h, px = read_pgm(os.path.join(os.path.dirname(yaml_path), meta["image"]))
    msg = OccupancyGrid()
    msg.header.frame_id = "map"
    msg.info.resolution = float(meta["resolution"])
    msg.info.width, msg.info.height = w, h
    msg.info.origin.position.x, msg.info.origin.position.y = map(float, meta["origin"][:2])
    msg.info.origin.orientation.w = 1.0
    data = []
    for y in range(h):           # ROS row 0 is the bottom row of the image
        row = px[(h - 1 - y) * w:(h - y) * w]
        for p in row:
            occ = (255 - p) / 255.0
            data.append(100 if occ > meta["occupied_thresh"] else (0 if occ < meta["free_thresh"] else -1))
    msg.data = data
    return msg


def yaw_of(q):
    return math.atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z))


class Robot(Node):
    def __init__(self, args):
        super().__init__("fake_nav2_robot")
        self.args = args
        latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL,
                             reliability=ReliabilityPolicy.RELIABLE)
        self.map_pub = self.create_publisher(OccupancyGrid, "map", latched)
        m = load_map(args.map)
        m.header.stamp = self.get_clock().now().to_msg()
        self.map_pub.publish(m)
        self.pose_pub = self.create_publisher(PoseWithCovarianceStamped, "amcl_pose", latched)
        self.dirt_pub = self.create_publisher(PoseArray, "roomtour/detections/dirt",
                                              QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        self.lock = threading.Lock()
        self.pose = tuple(args.start) if args.start else START
        self.goals = 0
        self.dirt = list(DIRT)
        self.mounted = None
        self.publish_pose()
        self.create_timer(0.2, self.detect)
        self.obstacle_on = self.lethal_since_goal1 = False
        if args.obstacle:
            self.costmap = load_map(args.map)
            self.costmap.data = [0] * len(self.costmap.data)
            self.costmap_pub = self.create_publisher(OccupancyGrid, "global_costmap/costmap", latched)
            self.update_pub = self.create_publisher(OccupancyGridUpdate, "global_costmap/costmap_updates",
                                                    latched)
            self.costmap_pub.publish(self.costmap)
            group = ReentrantCallbackGroup()
            self.check_client = self.create_client(CheckPoints, "roomtour/check_points", callback_group=group)
            self.map_client = self.create_client(GetMap, "roomtour/get_inflated_map", callback_group=group)
        if args.tools:
            self.wagon_pub = self.create_publisher(PoseArray, "roomtour/detections/wagon",
                                                   QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
            self._tools = serve(self, "change_tool", "clean", self.change_tool, self.clean)
        self._server = ActionServer(
            self, NavigateToPose, "navigate_to_pose",
            execute_callback=self.execute,
            goal_callback=lambda _g: GoalResponse.ACCEPT,
            cancel_callback=lambda _g: CancelResponse.ACCEPT,
            callback_group=ReentrantCallbackGroup())

    def publish_pose(self):
        x, y, yaw = self.pose
        msg = PoseWithCovarianceStamped()
        msg.header.frame_id = "map"
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.pose.pose.position.x, msg.pose.pose.position.y = x, y
        msg.pose.pose.orientation.z, msg.pose.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
        self.pose_pub.publish(msg)

    def seen(self, spots):
        """The spots within sight, as a PoseArray in `map`."""
        x, y, _ = self.pose
        msg = PoseArray()
        msg.header.frame_id = "map"
        msg.header.stamp = self.get_clock().now().to_msg()
        for dx, dy in spots:
            if math.hypot(dx - x, dy - y) <= SEE_M:
                p = Pose()
                p.position.x, p.position.y = dx, dy
                p.orientation.w = 1.0
                msg.poses.append(p)
        return msg

    def detect(self):
        with self.lock:
            dirt = self.seen(self.dirt)
        if dirt.poses:
            self.dirt_pub.publish(dirt)
        if self.args.tools:
            wagon = self.seen([WAGON])
            if wagon.poses:
                self.wagon_pub.publish(wagon)

    def change_tool(self, tool):
        x, y, _ = self.pose
        away = math.hypot(WAGON[0] - x, WAGON[1] - y)
        print(f"TOOL {tool} {away:.2f} m from the wagon", flush=True)
        if tool not in TOOLS:
            return [phase("looking")], ("abort", change_result(False, f"no {tool!r} on the wagon"))
        if away > WAGON_REACH_M:
            return [], ("abort", change_result(False, f"the wagon is {away:.2f} m away"))
        self.mounted = tool
        return [phase("detaching"), phase("attaching")], ("succeed", change_result(True))

    def clean(self, goal):
        t = goal.target.pose.position
        r = goal.radius or CLEAN_RADIUS_M
        x, y, _ = self.pose
        away = math.hypot(t.x - x, t.y - y)
        if self.mounted != "vacuum" or away > CLEAN_REACH_M or goal.target.header.frame_id != "map":
            why = f"mounted {self.mounted}, {away:.2f} m away, frame {goal.target.header.frame_id!r}"
            print(f"CLEAN {t.x:.2f} {t.y:.2f} refused: {why}", flush=True)
            return [], ("abort", clean_result(False, message=f"fake cleaner: cannot clean: {why}"))
        with self.lock:
            kept = [d for d in self.dirt if math.hypot(d[0] - t.x, d[1] - t.y) > r]
            removed = len(self.dirt) - len(kept)
            self.dirt = kept
        print(f"CLEAN {t.x:.2f} {t.y:.2f} removed {removed}", flush=True)
        n = max(1, round(self.args.clean_s / TOOLS_PERIOD))
        return [progress(i / n) for i in range(1, n + 1)], ("succeed", clean_result(True, math.pi * r * r))

    def box_cells(self, box):
        """(x, y) ROS cells of the costmap inside `box` (X0, Y0, X1, Y1)."""
        info = self.costmap.info
        x0, y0, x1, y1 = box
        res, ox, oy = info.resolution, info.origin.position.x, info.origin.position.y
        for y in range(info.height):
            for x in range(info.width):
                cx, cy = ox + (x + 0.5) * res, oy + (y + 0.5) * res
                if x0 <= cx <= x1 and y0 <= cy <= y1:
                    yield x, y

    def in_obstacle(self, x, y):
        """Whether (x, y) lies in a box the costmap marks now."""
        boxes = [self.args.lasting_obstacle] if self.args.lasting_obstacle else []
        if self.obstacle_on:
            boxes.append(self.args.obstacle)
        return self.lethal_since_goal1 and any(
            x0 <= x <= x1 and y0 <= y <= y1 for x0, y0, x1, y1 in boxes)

    def call(self, client, request):
        """The service's answer (or None after 5 s), from inside a callback."""
        if not client.wait_for_service(timeout_sec=5.0):
            return None
        done = threading.Event()
        future = client.call_async(request)
        future.add_done_callback(lambda _f: done.set())
        return future.result() if done.wait(5.0) else None

    def ask_roomtour(self):
        """Asks roomtour about points around the box and about its whole map."""
        x0, y0, x1, y1 = self.args.obstacle
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        # The box centre, 0.15 m and 0.6 m above its top edge (robot radius 0.25 + half a cell
        # block 0.3 m), a free spot far away (the start) and a wall.
        probes = [(cx, cy), (cx, y1 + 0.15), (cx, y1 + 0.6), START[:2], (-0.95, 2.0)]
        for frame in ("map", "nowhere"):
            req = CheckPoints.Request()
            req.header.frame_id = frame
            req.points = [Point(x=float(x), y=float(y), z=0.0) for x, y in probes]
            ans = self.call(self.check_client, req)
            if ans is None:
                print(f"CHECK {frame} no answer", flush=True)
            else:
                free = "".join("1" if f else "0" for f in ans.free)
                print(f"CHECK {frame} free={free} error={ans.error!r}", flush=True)
        ans = self.call(self.map_client, GetMap.Request())
        if ans is None:
            print("GETMAP no answer", flush=True)
            return
        m = ans.map
        def at(x, y):
            c = int((x - m.info.origin.position.x) / m.info.resolution)
            r = int((y - m.info.origin.position.y) / m.info.resolution)
            return m.data[c + r * m.info.width]
        values = " ".join(str(at(x, y)) for x, y in probes)
        print(f"GETMAP {m.info.width}x{m.info.height} frame={m.header.frame_id} at_probes={values}", flush=True)

    def costmap_step(self, gx):
        """Places the obstacle on the first goal, clears it on the first goal beyond x."""
        if not self.args.obstacle:
            return
        if self.goals == 1:
            boxes = [self.args.obstacle] + ([self.args.lasting_obstacle] if self.args.lasting_obstacle else [])
            for box in boxes:
                for x, y in self.box_cells(box):
                    self.costmap.data[x + y * self.costmap.info.width] = 100
            self.costmap.header.stamp = self.get_clock().now().to_msg()
            self.costmap_pub.publish(self.costmap)
            self.obstacle_on = self.lethal_since_goal1 = True
            print("OBSTACLE", flush=True)
        elif self.obstacle_on and self.args.clear_beyond_x is not None and gx > self.args.clear_beyond_x:
            self.ask_roomtour()
            cells = list(self.box_cells(self.args.obstacle))
            xs, ys = [c[0] for c in cells], [c[1] for c in cells]
            up = OccupancyGridUpdate()
            up.header.frame_id = "map"
            up.header.stamp = self.get_clock().now().to_msg()
            up.x, up.y = min(xs), min(ys)
            up.width, up.height = max(xs) - min(xs) + 1, max(ys) - min(ys) + 1
            up.data = [0] * (up.width * up.height)
            self.update_pub.publish(up)
            self.obstacle_on = False
            print("CLEARED", flush=True)

    def execute(self, handle):
        goal = handle.request.pose.pose
        gx, gy, gyaw = goal.position.x, goal.position.y, yaw_of(goal.orientation)
        with self.lock:
            self.goals += 1
            n = self.goals
        inside = " IN_OBSTACLE" if self.in_obstacle(gx, gy) else ""
        print(f"GOAL {n} {gx:.2f} {gy:.2f}{inside}", flush=True)
        self.costmap_step(gx)
        if self.args.die_after and n >= self.args.die_after:
            print("DIE", flush=True)
            os._exit(3)
        abort = (self.args.abort_every and n % self.args.abort_every == 0) or \
            (self.args.abort_beyond_x is not None and gx > self.args.abort_beyond_x)
        result = NavigateToPose.Result()
        x0, y0, _ = self.pose
        started = time.monotonic()
        steps = 1 if abort else STEPS
        for i in range(steps):
            if handle.is_cancel_requested:
                handle.canceled()
                print("CANCELED", flush=True)
                return result
            f = (i + 1) / STEPS
            self.pose = (x0 + (gx - x0) * f, y0 + (gy - y0) * f, gyaw)
            self.publish_pose()
            fb = NavigateToPose.Feedback()
            fb.current_pose.header.frame_id = "map"
            fb.current_pose.header.stamp = self.get_clock().now().to_msg()
            fb.current_pose.pose.position.x, fb.current_pose.pose.position.y = self.pose[:2]
            fb.current_pose.pose.orientation.z = math.sin(gyaw / 2)
            fb.current_pose.pose.orientation.w = math.cos(gyaw / 2)
            el = time.monotonic() - started
            fb.navigation_time.sec, fb.navigation_time.nanosec = int(el), int((el % 1) * 1e9)
            fb.distance_remaining = float(math.hypot(gx - self.pose[0], gy - self.pose[1]))
            handle.publish_feedback(fb)
            time.sleep(self.args.step_s)
        if abort:
            result.error_code = ERROR_NO_PATH
            result.error_msg = f"fake nav2: no path to ({gx:.2f}, {gy:.2f})"
            print("ABORT", flush=True)
            handle.abort()
            return result
        print("SUCCEED", flush=True)
        handle.succeed()
        return result


def main():
    rclpy.init()  # reads --ros-args (e.g. -r __ns:=/tour) from sys.argv
    argv = rclpy.utilities.remove_ros_args()[1:]
    p = argparse.ArgumentParser()
    p.add_argument("map")
    p.add_argument("--abort-every", type=int, default=0)
    p.add_argument("--abort-beyond-x", type=float, default=None)
    p.add_argument("--die-after", type=int, default=0)
    p.add_argument("--step-s", type=float, default=PERIOD)
    p.add_argument("--tools", action="store_true")
    p.add_argument("--clean-s", type=float, default=0.2)
    p.add_argument("--obstacle", type=float, nargs=4, default=None, metavar=("X0", "Y0", "X1", "Y1"))
    p.add_argument("--clear-beyond-x", type=float, default=None)
    p.add_argument("--start", type=float, nargs=3, default=None, metavar=("X", "Y", "YAW"))
    p.add_argument("--lasting-obstacle", type=float, nargs=4, default=None, metavar=("X0", "Y0", "X1", "Y1"))
    args = p.parse_args(argv)
    node = Robot(args)
    ready(f"nav2_robot {node.get_namespace()}")
    spin(node, MultiThreadedExecutor(num_threads=4))


if __name__ == "__main__":
    main()
