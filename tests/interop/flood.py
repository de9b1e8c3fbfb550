"""A flood of commands at one lander: ThrustCommands for an episode that does not exist,
as fast as rclpy publishes them (up to RATE a second) for SECONDS, then that lander's
sim_status. Usage: flood.py NAMESPACE SECONDS RATE"""
import sys
import time

import rclpy
from rclpy.node import Node
from lander_msgs.msg import SimStatus, ThrustCommand

from util import report, spin_until

namespace, seconds, rate = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
rclpy.init()
node = Node("flood")
pub = node.create_publisher(ThrustCommand, f"{namespace}/thrust", 10)
latest = {}
node.create_subscription(SimStatus, f"{namespace}/sim_status", lambda m: latest.update(s=m), 10)
spin_until(node, lambda: pub.get_subscription_count() > 0 and "s" in latest, 10.0, "the sim")
before = latest["s"].rejected_other_episode
cmd = ThrustCommand(episode=10**12, step=0, action=2)
start = time.monotonic()
sent = 0
while (now := time.monotonic()) - start < seconds:
    if sent < (now - start) * rate:
        pub.publish(cmd)
        sent += 1
elapsed = time.monotonic() - start
spin_until(node, lambda: latest["s"].rejected_other_episode > before, 5.0, "a status after the flood")
time.sleep(0.6)
rclpy.spin_once(node, timeout_sec=0.6)
report({"sent": sent, "rate": sent / elapsed, "refused": latest["s"].rejected_other_episode - before})
rclpy.shutdown()
