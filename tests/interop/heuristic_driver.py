"""(b) A Python rclpy node flying Gymnasium's heuristic against the sim in lock-step."""
import sys
import time

import rclpy
from rclpy.node import Node
from lander_msgs.msg import LanderState, ThrustCommand
from lander_msgs.srv import Reset

from util import call, heuristic, observation, report, spin_until

seeds = [int(s) for s in sys.argv[1].split(",")]
rclpy.init()
node = Node("heuristic_driver")
commands = node.create_publisher(ThrustCommand, "/lander/thrust", 10)
reset = node.create_client(Reset, "/lander/reset")
episode = {"id": None, "answered": -1, "last": None, "command": None}


def answer(m):
    if m.episode != episode["id"] or m.step < episode["answered"]:
        return
    if m.step == episode["answered"]:
        # The sim re-published the state this driver answered (after 200 ms without an
        # answer): the command was lost. Resend it; the sim answers a repeated command again
        # and does not apply it twice. Not sooner: a copy of a state arriving within a round
        # trip (the reset's own, or the sim's answer to a repeat) is no loss, and resending
        # on it would make the two answer each other for ever.
        if time.monotonic() - episode["sent_at"] > 0.1:
            commands.publish(episode["command"])
            episode["sent_at"] = time.monotonic()
        return
    if m.terminated or m.truncated:
        episode["last"] = m
        return
    cmd = ThrustCommand(episode=m.episode, step=m.step, action=heuristic(observation(m)))
    commands.publish(cmd)
    episode.update(answered=m.step, command=cmd, sent_at=time.monotonic())


node.create_subscription(LanderState, "/lander/state", answer, 10)
spin_until(node, lambda: commands.get_subscription_count() > 0, 10.0, "the sim to subscribe")
outcomes = []
for seed in seeds:
    state = call(node, reset, Reset.Request(use_seed=True, seed=seed)).state
    episode.update(id=state.episode, answered=-1, last=None, command=None)
    answer(state)
    spin_until(node, lambda: episode["last"] is not None, 60.0, f"the end of seed {seed}")
    last = episode["last"]
    outcomes.append({"seed": seed, "steps": last.step, "outcome": last.outcome, "reward": last.reward})
report(outcomes)
rclpy.shutdown()
