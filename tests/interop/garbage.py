"""Bad bytes on the thrust topic while a controller flies a seeded episode in lock-step: after
each of its commands, a second node publishes random bytes (with and without a CDR header),
a truncated serialized command, and a std_msgs/String under the same topic name."""
import random

import rclpy
from rclpy.node import Node
from rclpy.serialization import serialize_message
from std_msgs.msg import String
from lander_msgs.msg import SimStatus, ThrustCommand
from lander_msgs.srv import Reset

from util import LockStepDriver, call, report, spin_until

rclpy.init()
node = Node("controller")
vandal = Node("vandal")
raw = vandal.create_publisher(ThrustCommand, "/lander/thrust", 10)
# Fast DDS allows one type per topic name in a participant: the String comes from another.
other = rclpy.Context()
rclpy.init(context=other)
strings = Node("stringer", context=other).create_publisher(String, "/lander/thrust", 10)
reset = node.create_client(Reset, "/lander/reset")
latest = {}
node.create_subscription(SimStatus, "/lander/sim_status", lambda m: latest.update(status=m), 10)
sent = {"random": 0, "cdr_random": 0, "truncated": 0, "string": 0, "refused_by_rclpy": 0}
rng = random.Random(7)


def publish_raw(kind, data):
    try:
        raw.publish(data)
        sent[kind] += 1
    except RuntimeError:  # rclpy._rclpy_pybind11.RCLError
        # Fast DDS refuses some payloads itself (what it cannot frame); not sent.
        sent["refused_by_rclpy"] += 1


def vandalise(cmd):
    publish_raw("random", bytes(rng.randrange(256) for _ in range(rng.randrange(1, 40))))
    publish_raw("cdr_random", b"\x00\x01\x00\x00" + bytes(rng.randrange(256) for _ in range(rng.randrange(0, 12))))
    whole = serialize_message(cmd)
    publish_raw("truncated", whole[: rng.randrange(4, len(whole) - 1)])
    strings.publish(String(data="not a command"))
    sent["string"] += 1


driver = LockStepDriver(node, on_command=vandalise)
spin_until(node, lambda: driver.commands.get_subscription_count() > 0 and raw.get_subscription_count() > 0,
           10.0, "the sim to subscribe")
state = call(node, reset, Reset.Request(use_seed=True, seed=1)).state


def spin_both():
    rclpy.spin_once(vandal, timeout_sec=0)
    return driver.last is not None


driver.start(state)
spin_until(node, spin_both, 60.0, "the end of the episode")
spin_until(node, lambda: "status" in latest and latest["status"].episode > state.episode, 10.0,
           "a status after the episode")
s = latest["status"]
last = driver.last
report({"steps": last.step, "outcome": last.outcome, "sent": sent, "malformed": s.rejected_malformed,
        "applied": s.commands_applied, "other_episode": s.rejected_other_episode,
        "invalid_action": s.rejected_invalid_action, "stale": s.rejected_stale,
        "repeated": s.commands_repeated,
        "future": s.rejected_future})
rclpy.shutdown()
