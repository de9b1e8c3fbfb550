"""The summed sim_status counters of landers NS_0 .. NS_{N-1}. Usage: sim_counters.py NS N"""
import sys

import rclpy
from rclpy.node import Node
from lander_msgs.msg import SimStatus

from util import report, spin_until

namespace, n = sys.argv[1], int(sys.argv[2])
rclpy.init()
node = Node("sim_counters")
got = {}
for i in range(n):
    node.create_subscription(SimStatus, f"{namespace}_{i}/sim_status", lambda m, i=i: got.__setitem__(i, m), 10)
spin_until(node, lambda: len(got) == n, 20.0, f"the sim_status of {n} landers")
fields = ("commands_applied", "commands_repeated", "rejected_stale", "rejected_future",
          "rejected_other_episode", "rejected_invalid_action", "rejected_malformed", "rejected_not_owner")
report({f: sum(getattr(m, f) for m in got.values()) for f in fields})
rclpy.shutdown()
