"""roomtour_interfaces' ChangeTool and Clean servers for the rclpy test peers: the fake tool
changer and cleaner of fake_tools.py and of the fake Nav2 robot (nav2_robot.py), which decide
what a goal does through the callbacks they pass in."""
import time

from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from roomtour_interfaces.action import ChangeTool, Clean

PERIOD = 0.1


def serve(node, change_tool_name, clean_name, change, clean, accept=lambda _kind, _goal: True):
    """Creates the two servers on `node`. `change(tool)` and `clean(goal)` return a list of
    steps — each a feedback message, or None to publish nothing for a period — and then the
    final (status, result): status 'succeed' or 'abort'. `accept(kind, goal)` decides whether
    a goal is accepted. A cancel request ends the goal as canceled at the next step."""

    def execute(plan):
        def run(handle):
            steps, (status, result) = plan(handle.request)
            for fb in steps:
                if handle.is_cancel_requested:
                    print("CANCELED", flush=True)
                    handle.canceled()
                    return result
                if fb is not None:
                    handle.publish_feedback(fb)
                time.sleep(PERIOD)
            print(status.upper(), flush=True)
            handle.succeed() if status == "succeed" else handle.abort()
            return result
        return run

    def on_goal(kind):
        def decide(goal):
            ok = accept(kind, goal)
            print(f"{'ACCEPT' if ok else 'REJECT'} {kind}", flush=True)
            return GoalResponse.ACCEPT if ok else GoalResponse.REJECT
        return decide

    group = ReentrantCallbackGroup()
    return [
        ActionServer(node, ChangeTool, change_tool_name, execute_callback=execute(lambda g: change(g.tool)),
                     goal_callback=on_goal("change_tool"),
                     cancel_callback=lambda _g: CancelResponse.ACCEPT, callback_group=group),
        ActionServer(node, Clean, clean_name, execute_callback=execute(clean),
                     goal_callback=on_goal("clean"),
                     cancel_callback=lambda _g: CancelResponse.ACCEPT, callback_group=group),
    ]


def change_result(success, message=""):
    r = ChangeTool.Result()
    r.success, r.message = success, message
    return r


def clean_result(success, area=0.0, message=""):
    r = Clean.Result()
    r.success, r.cleaned_area, r.message = success, float(area), message
    return r


def phase(text):
    fb = ChangeTool.Feedback()
    fb.phase = text
    return fb


def progress(fraction):
    fb = Clean.Feedback()
    fb.progress = float(fraction)
    return fb
