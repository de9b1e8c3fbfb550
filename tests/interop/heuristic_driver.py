"""(b) A Python rclpy node flying Gymnasium's heuristic against the sim in lock-step."""
import sys

import rclpy
from rclpy.node import Node
from lander_msgs.srv import Reset

from util import LockStepDriver, call, report, spin_until

seeds = [int(s) for s in sys.argv[1].split(",")]
rclpy.init()
node = Node("heuristic_driver")
driver = LockStepDriver(node)
reset = node.create_client(Reset, "/lander/reset")
spin_until(node, lambda: driver.commands.get_subscription_count() > 0, 10.0, "the sim to subscribe")
outcomes = []
for seed in seeds:
    driver.start(call(node, reset, Reset.Request(use_seed=True, seed=seed)).state)
    spin_until(node, lambda: driver.last is not None, 60.0, f"the end of seed {seed}")
    last = driver.last
    outcomes.append({"seed": seed, "steps": last.step, "outcome": last.outcome, "reward": last.reward})
report(outcomes)
rclpy.shutdown()
