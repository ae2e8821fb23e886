"""Round trip of roomtour/check_points from an rclpy client: RUNS calls of POINTS random points
on the bench map (100 m square) served by `bench_inflated_map --serve`; prints one Markdown
table row. Run by scripts/bench-inflated-map.sh inside a loopback-only network namespace.
Usage: bench_check_points_client.py RUNS POINTS"""
import random
import sys
import time

import rclpy
from geometry_msgs.msg import Point
from roomtour_interfaces.srv import CheckPoints

EXTENT_M = 100.0


def main():
    runs, points = int(sys.argv[1]), int(sys.argv[2])
    rclpy.init()
    node = rclpy.create_node("bench_check_points")
    client = node.create_client(CheckPoints, "/bench/roomtour/check_points")
    if not client.wait_for_service(timeout_sec=30.0):
        sys.exit("no /bench/roomtour/check_points after 30 s")
    rng = random.Random(18)
    req = CheckPoints.Request()
    req.header.frame_id = "map"
    req.points = [Point(x=rng.uniform(0, EXTENT_M), y=rng.uniform(0, EXTENT_M), z=0.0)
                  for _ in range(points)]
    times = []
    for i in range(runs + 3):  # 3 warm-up calls (discovery, first allocation)
        start = time.perf_counter()
        future = client.call_async(req)
        rclpy.spin_until_future_complete(node, future, timeout_sec=10.0)
        took = (time.perf_counter() - start) * 1e3
        ans = future.result()
        if ans is None or ans.error or len(ans.free) != points:
            sys.exit(f"bad answer: {ans}")
        if i >= 3:
            times.append(took)
    times.sort()
    print(f"| `roomtour/check_points` service round trip from rclpy, {points} points | {runs} | "
          f"{times[0]:.3f} | {times[len(times) // 2]:.3f} | {times[-1]:.3f} | {times[-1] / 20.0:.3f} |")
    node.destroy_node()
    rclpy.shutdown()


if __name__ == "__main__":
    main()
