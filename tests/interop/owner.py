"""Real-time ownership: two rclpy nodes command one lander at every state, A with the main
engine, B with no-op. While A commands, the lander takes A's commands and refuses B's; once
A has been silent for the command timeout (0.5 s), B's are taken."""
import time

import rclpy
from rclpy.node import Node
from lander_msgs.msg import LanderState, SimStatus, ThrustCommand
from lander_msgs.srv import Reset

from util import call, report, spin_until

rclpy.init()
a, b = Node("commander_a"), Node("commander_b")
pub_a = a.create_publisher(ThrustCommand, "/lander/thrust", 10)
pub_b = b.create_publisher(ThrustCommand, "/lander/thrust", 10)
latest = {}
a.create_subscription(SimStatus, "/lander/sim_status", lambda m: latest.update(status=m), 10)
states = []
a_active = {"on": True}


def on_state(m):
    states.append((time.monotonic(), m))
    if a_active["on"]:
        pub_a.publish(ThrustCommand(episode=m.episode, step=m.step, action=2))
    # B joins once A has commanded the episode (the first commander owns it).
    if m.step >= 5:
        pub_b.publish(ThrustCommand(episode=m.episode, step=m.step, action=0))


a.create_subscription(LanderState, "/lander/state", on_state, 10)
spin_until(a, lambda: pub_a.get_subscription_count() > 0 and pub_b.get_subscription_count() > 0,
           10.0, "the sim to subscribe")
start_episode = call(a, a.create_client(Reset, "/lander/reset"), Reset.Request(use_seed=True, seed=1)).state.episode


def spin_for(seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        rclpy.spin_once(a, timeout_sec=0.005)


spin_for(1.0)
a_stopped = time.monotonic()
a_active["on"] = False
spin_for(1.5)
of_episode = [(t, m) for t, m in states if m.episode == start_episode and m.step > 0]
phase_a = [m.main_engine for t, m in of_episode if t < a_stopped and m.step > 8]
# B takes over once A has been silent for the command timeout; allow 0.2 s more.
phase_b = [m.main_engine for t, m in of_episode if t > a_stopped + 0.7]
spin_until(a, lambda: "status" in latest and latest["status"].rejected_not_owner > 0, 5.0,
           "a status counting B's refused commands")
report({"phase_a": phase_a, "phase_b": phase_b, "not_owner": latest["status"].rejected_not_owner,
        "publishers": latest["status"].command_publishers})
rclpy.shutdown()
