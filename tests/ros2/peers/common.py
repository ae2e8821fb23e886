"""Shared bits of the rclpy test peers: start-up, the READY line run.sh waits for, clean exit."""
import sys

import rclpy
from rclpy.executors import ExternalShutdownException


def ready(name):
    """Tells run.sh this peer's endpoints exist."""
    print(f"READY {name}", flush=True)


def spin(node, executor=None):
    """Spins until SIGTERM/SIGINT; exits quietly either way."""
    try:
        if executor is None:
            rclpy.spin(node)
        else:
            executor.add_node(node)
            executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        sys.stdout.flush()
