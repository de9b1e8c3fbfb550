"""(d) The reset service called from rclpy with a seed."""
import sys

import rclpy
from rclpy.node import Node
from lander_msgs.srv import Reset

from util import call, observation, report

rclpy.init()
node = Node("reset_probe")
client = node.create_client(Reset, "/lander/reset")
out = []
for seed in sys.argv[1].split(","):
    state = call(node, client, Reset.Request(use_seed=True, seed=int(seed))).state
    out.append({"seed": int(seed), "episode": state.episode, "step": state.step,
                "obs": observation(state), "position": list(state.position)})
report(out)
rclpy.shutdown()
