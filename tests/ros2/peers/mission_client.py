"""An rclpy client of `roomtour serve`: sends one RunMission goal (roomtour_interfaces) and prints
what comes back, one line each, for the test to read:
  READY mission_client        the action server was found;
  ACCEPTED / REJECTED         the goal response;
  FEEDBACK {"t": s, "status": "..."}   each feedback (t: monotonic seconds);
  CANCEL accepted|refused     after a `cancel` line on stdin, the server's answer;
  RESULT {"status": n, "outcome": ..., "outcome_reason": ..., "report": ...}   the result
                              (status: action_msgs/GoalStatus, 4 succeeded, 5 canceled, 6 aborted).
Usage: mission_client.py MISSION [--map M] [--parameters P] [--resume] [--action NAME]
                         [--ros-args -r __ns:=/NS]
MISSION is a file name of serve's missions folder, or @FILE to send FILE's text.
"""
import argparse
import json
import sys
import threading
import time

import rclpy
from rclpy.action import ActionClient
from rclpy.node import Node
from roomtour_interfaces.action import RunMission

from common import ready

WAIT_FOR_SERVER_S = 30.0


def say(line):
    print(line, flush=True)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("mission")
    p.add_argument("--map", default="")
    p.add_argument("--parameters", default="")
    p.add_argument("--resume", action="store_true")
    p.add_argument("--action", default="roomtour/run_mission")
    args = p.parse_args(rclpy.utilities.remove_ros_args(sys.argv)[1:])
    mission = args.mission
    if mission.startswith("@"):
        mission = open(mission[1:]).read()

    rclpy.init()
    node = Node("mission_client")
    client = ActionClient(node, RunMission, args.action)
    if not client.wait_for_server(timeout_sec=WAIT_FOR_SERVER_S):
        say(f"NO SERVER {args.action}")
        sys.exit(1)
    ready("mission_client")

    goal = RunMission.Goal(mission=mission, map=args.map, parameters=args.parameters,
                           resume=args.resume)
    sent = client.send_goal_async(
        goal,
        feedback_callback=lambda fb: say("FEEDBACK " + json.dumps(
            {"t": time.monotonic(), "status": fb.feedback.status})))
    rclpy.spin_until_future_complete(node, sent)
    handle = sent.result()
    if not handle.accepted:
        say("REJECTED")
        return
    say("ACCEPTED")

    def cancel_on_request():
        for line in sys.stdin:
            if line.strip() == "cancel":
                handle.cancel_goal_async().add_done_callback(
                    lambda f: say("CANCEL " + (
                        "accepted" if f.result().goals_canceling else "refused")))
                return

    threading.Thread(target=cancel_on_request, daemon=True).start()
    result = handle.get_result_async()
    rclpy.spin_until_future_complete(node, result)
    r = result.result()
    say("RESULT " + json.dumps({"status": r.status, "outcome": r.result.outcome,
                                "outcome_reason": r.result.outcome_reason,
                                "report": r.result.report}))


if __name__ == "__main__":
    main()
