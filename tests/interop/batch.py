"""Drives `lander sim --landers 4` through its batch endpoint as an rclpy user would: one
ThrustCommands per round on /lander/batch/thrust, the answers on /lander/batch/states, while
a second subscriber echoes /lander_2/state. Then one message with a good element, a stale
one, one for a lander that does not exist and a lander index without a command.
Usage: batch.py ROUNDS"""
import sys
import time

import rclpy
from rclpy.node import Node
from lander_msgs.msg import LanderState, LanderStates, SimStatus, ThrustCommand, ThrustCommands

from util import heuristic, observation, report, resend_until, spin_until

N = 4
rounds = int(sys.argv[1])
rclpy.init()
node = Node("batch_driver")
current = {}  # lander -> newest state
messages = []  # (sizes of the messages of states, in order)
batch_states = {}  # (episode, step) -> state, lander 2's through the batch
echo = []
statuses = {}


def on_states(msg):
    messages.append(len(msg.states))
    for i, s in zip(msg.landers, msg.states):
        if i not in current or (s.episode, s.step) > (current[i].episode, current[i].step):
            current[i] = s
        if i == 2:
            batch_states[(s.episode, s.step)] = s


node.create_subscription(LanderStates, "/lander/batch/states", on_states, 100)
node.create_subscription(LanderState, "/lander_2/state", echo.append, 100)
for i in range(N):
    node.create_subscription(SimStatus, f"/lander_{i}/sim_status",
                             lambda m, i=i: statuses.__setitem__(i, m), 10)
commands = node.create_publisher(ThrustCommands, "/lander/batch/thrust", 10)
# Unanswered lock-step states are re-published every 200 ms: each lander's comes in.
spin_until(node, lambda: len(current) == N, 20.0, "a state of every lander through the batch")

answered_at_once = 0
for _ in range(rounds):
    sent = {i: (current[i].episode, current[i].step) for i in range(N)}
    msg = ThrustCommands(
        landers=list(range(N)),
        commands=[ThrustCommand(episode=current[i].episode, step=current[i].step,
                                action=heuristic(observation(current[i]))) for i in range(N)])
    before = len(messages)
    advanced = lambda: all((current[i].episode, current[i].step) > sent[i] for i in range(N))
    resend_until(node, lambda: commands.publish(msg), advanced, 10.0, "every lander's next state",
                 every=0.3)
    answered_at_once += messages[before:before + 1] == [N]

# One message: a good command for lander 0, a stale one for lander 1 (two steps back: one
# step back would be a repeat, answered again), one for lander 9 (there are 4), and lander
# 2's index with no command beside it.
s0, s1 = current[0], current[1]
unchanged = {i: (current[i].episode, current[i].step) for i in (1, 2, 3)}
bad = ThrustCommands(
    landers=[0, 1, 9, 2],
    commands=[ThrustCommand(episode=s0.episode, step=s0.step, action=0),
              ThrustCommand(episode=s1.episode, step=s1.step - 2, action=0),
              ThrustCommand(episode=s0.episode, step=s0.step, action=0)])
resend_until(node, lambda: commands.publish(bad), lambda: current[0].step > s0.step, 10.0,
             "lander 0's next state after the mixed message", every=0.3)
# Two status periods, so every lander's shows the refusals.
deadline = time.monotonic() + 1.2
while time.monotonic() < deadline:
    rclpy.spin_once(node, timeout_sec=0.05)

echo_matches = sum(1 for e in echo
                   if (e.episode, e.step) in batch_states
                   and observation(batch_states[(e.episode, e.step)]) == observation(e))
report({
    "rounds": rounds,
    "answered_at_once": answered_at_once,
    "steps": {i: current[i].step for i in range(N)},
    "others_unchanged": all((current[i].episode, current[i].step) == unchanged[i]
                            for i in (1, 2, 3)),
    "echo": len(echo),
    "echo_matches": echo_matches,
    "rejected_batch_element": [statuses[i].rejected_batch_element for i in range(N)],
    "rejected_stale": [statuses[i].rejected_stale for i in range(N)],
    "commands_applied": [statuses[i].commands_applied for i in range(N)],
})
rclpy.shutdown()
