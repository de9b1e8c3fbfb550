"""What `ros2 topic echo /lander/learner/stats` shows: wait for learner statistics.
Usage: echo_stats.py COUNT [READY_FILE]; READY_FILE is created once the subscription exists,
so that a test can start the learner only then (a cold rclpy import can take seconds)."""
import pathlib
import sys

import rclpy
from rclpy.node import Node
from lander_msgs.msg import LearnerStats

from util import report, spin_until

want = int(sys.argv[1])
rclpy.init()
node = Node("echo_stats")
got = []
node.create_subscription(LearnerStats, "/lander/learner/stats", got.append, 10)
if len(sys.argv) > 2:
    pathlib.Path(sys.argv[2]).touch()
spin_until(node, lambda: len(got) >= want, 60.0, f"{want} learner stats")
# What `ros2 node list` shows while the learner runs.
nodes = sorted(f"{ns.rstrip('/')}/{name}" for name, ns in node.get_node_names_and_namespaces())
report({"stats": [{"phase": m.phase, "env_steps": m.env_steps, "loss": m.loss,
                   "mean_return": m.mean_return} for m in got],
        "nodes": nodes})
rclpy.shutdown()
