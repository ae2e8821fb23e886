"""A fake tool changer and cleaner (roomtour_interfaces/action/ChangeTool and Clean) for the
adapter's peer tests, on PREFIX/change_tool and PREFIX/clean. What a goal does depends on it:
  ChangeTool, by tool name:
    * "broken"  -> 2 phases, then aborted: 'fake changer: broken does not latch'
    * "jammed"  -> 2 phases, then succeeded with success false: 'fake changer: jammed'
    * "refused" -> goal rejected
    * "silent"  -> accepted, then no feedback and no result for 60 s (a hung server)
    * otherwise -> phases detaching, attaching, then succeeded
  Clean, by target x:
    * x < 0     -> aborted: 'fake cleaner: cannot reach (x, y)'
    * x == 99   -> progress every 0.1 s until canceled
    * otherwise -> 3 progress steps, then succeeded with cleaned_area pi * r^2 (r = the goal's
                   radius, 0.3 m when 0)
  --die-on-goal: the process exits at once (no clean shutdown) 0.5 s into any goal.
Usage: fake_tools.py PREFIX [--die-on-goal]
"""
import itertools
import math
import os
import sys

import rclpy
from rclpy.executors import MultiThreadedExecutor
from rclpy.node import Node

from common import ready, spin
from tools_server import PERIOD, change_result, clean_result, phase, progress, serve

DEFAULT_RADIUS = 0.3
SILENT_S = 60.0
HANG_X = 99.0


def main():
    prefix = sys.argv[1]
    die = "--die-on-goal" in sys.argv[2:]
    rclpy.init()
    node = Node("fake_tools")

    def steps(plan):
        """The plan's steps; with --die-on-goal, the process dies at the 5th (or at the end)."""
        if not die:
            return plan
        def dying():
            for i, step in enumerate(plan):
                if i == 5:
                    break
                yield step
            print("DIE", flush=True)
            os._exit(3)
        return dying()

    def change(tool):
        phases = [phase("detaching"), phase("attaching")]
        if tool == "broken":
            return steps(phases), ("abort", change_result(False, f"fake changer: {tool} does not latch"))
        if tool == "jammed":
            return steps(phases), ("succeed", change_result(False, "fake changer: jammed"))
        if tool == "silent":
            return [None] * int(SILENT_S / PERIOD), ("succeed", change_result(True))
        return steps(phases * (5 if die else 1)), ("succeed", change_result(True))

    def clean(goal):
        p = goal.target.pose.position
        if p.x < 0:
            return steps([progress(0.0)]), \
                ("abort", clean_result(False, message=f"fake cleaner: cannot reach ({p.x:.2f}, {p.y:.2f})"))
        if p.x == HANG_X:
            return steps(itertools.repeat(progress(0.5))), ("succeed", clean_result(True))
        r = goal.radius or DEFAULT_RADIUS
        return steps([progress(i / 3) for i in range(1, 4)]), ("succeed", clean_result(True, math.pi * r * r))

    servers = serve(node, f"{prefix}/change_tool", f"{prefix}/clean", change, clean,
                    accept=lambda kind, g: not (kind == "change_tool" and g.tool == "refused"))
    ready(f"fake_tools {prefix}")
    spin(node, MultiThreadedExecutor(num_threads=4))
    del servers  # kept alive while spinning


if __name__ == "__main__":
    main()
