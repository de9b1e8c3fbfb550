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
spin_until(node, lambda: len(got) >= 1, 60.0, "the first learner stats")
# What `ros2 node list` shows while the learner runs (it may be done by the last message).
# A node's name comes in its own discovery message, which can trail its first data.
node_list = lambda: sorted(f"{ns.rstrip('/')}/{name}" for name, ns in node.get_node_names_and_namespaces())
spin_until(node, lambda: any("learner" in n for n in node_list()), 30.0, "a learner node")
nodes = node_list()
spin_until(node, lambda: len(got) >= want, 60.0, f"{want} learner stats")
finite = lambda x: x if x == x else None  # NaN (no evaluation) as null
report({"stats": [{"phase": m.phase, "env_steps": m.env_steps, "loss": m.loss,
                   "mean_return": m.mean_return, "landed_fraction": m.landed_fraction,
                   "kl": m.kl, "epochs": m.epochs, "max_weight": m.max_weight,
                   "entropy": m.entropy, "entropy_coef": m.entropy_coef,
                   "eval_episodes": m.eval_episodes,
                   "eval_mean_return": finite(m.eval_mean_return),
                   "eval_landed_low": finite(m.eval_landed_low),
                   "eval_landed_high": finite(m.eval_landed_high),
                   "best_eval_mean_return": finite(m.best_eval_mean_return),
                   "landed_at_steps": m.landed_at_steps} for m in got],
        "nodes": nodes})
rclpy.shutdown()
