"""(a) What `ros2 topic echo /lander/state` does: collect states of the first episode."""
import sys

import rclpy
from rclpy.node import Node
from lander_msgs.msg import LanderState

from util import observation, report, spin_until

count = int(sys.argv[1])
rclpy.init()
node = Node("echo_states")
states = []
node.create_subscription(
    LanderState, "/lander/state", lambda m: states.append(m) if m.episode == 1 else None, 10
)
spin_until(node, lambda: len(states) >= count, 20.0, f"{count} states")
report([
    {
        "episode": m.episode,
        "step": m.step,
        "obs": observation(m),
        "position": list(m.position),
        "reward": m.reward,
        "stamp_ns": m.stamp.sec * 10**9 + m.stamp.nanosec,
    }
    for m in states[:count]
])
rclpy.shutdown()
