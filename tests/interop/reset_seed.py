"""(d) The reset service called from rclpy with a seed, then with a seed but use_seed left
false (what `ros2 service call ... "{seed: 3}"` sends): the sim warns on /rosout."""
import sys

import rclpy
from rclpy.node import Node
from lander_msgs.srv import Reset
from rcl_interfaces.msg import Log

from util import call, observation, report, spin_until

rclpy.init()
node = Node("reset_probe")
client = node.create_client(Reset, "/lander/reset")
logs = []
node.create_subscription(Log, "/rosout", logs.append, 100)
out = []
for seed in sys.argv[1].split(","):
    state = call(node, client, Reset.Request(use_seed=True, seed=int(seed))).state
    out.append({"seed": int(seed), "episode": state.episode, "step": state.step,
                "obs": observation(state), "position": list(state.position)})
call(node, client, Reset.Request(seed=3))
spin_until(node, lambda: any("seed 3 ignored" in m.msg for m in logs), 10.0, "the warning on /rosout")
warned = [m.msg for m in logs if m.level == Log.WARN and "seed 3 ignored" in m.msg]
report({"states": out, "unseeded_warning": warned[0]})
rclpy.shutdown()
