"""(e) Bad commands from rclpy: refused, counted, and the sim keeps stepping."""
import math

import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from rcl_interfaces.msg import Log
from lander_msgs.msg import LanderState, SimStatus, ThrustCommand
from lander_msgs.srv import Reset

from util import call, report, resend_until, spin_until

rclpy.init()
node = Node("bad_inputs")
other = Node("second_commander")
commands = node.create_publisher(ThrustCommand, "/lander/thrust", 10)
intruder = other.create_publisher(ThrustCommand, "/lander/thrust", 10)
reset = node.create_client(Reset, "/lander/reset")
latest = {}
node.create_subscription(LanderState, "/lander/state", lambda m: latest.update(state=m), 10)
node.create_subscription(SimStatus, "/lander/sim_status", lambda m: latest.update(status=m), 10)
logs = []
node.create_subscription(Log, "/rosout", logs.append, 100)
spin_until(node, lambda: commands.get_subscription_count() > 0, 10.0, "the sim to subscribe")
spin_until(node, lambda: intruder.get_subscription_count() > 0, 10.0, "the sim to see the second publisher")

state = call(node, reset, Reset.Request(use_seed=True, seed=1)).state
e = state.episode


def send(step, action=0, throttle=(0.0, 0.0), episode=None, pub=commands):
    pub.publish(ThrustCommand(episode=e if episode is None else episode, step=step,
                              action=action, throttle=list(throttle)))


send(5)              # future
send(0, episode=e + 100)  # other episode
send(0, action=7)    # out of range
send(0, action=-1)   # out of range
# Valid: step 0 -> 1.
resend_until(node, lambda: send(0, action=2),
             lambda: "state" in latest and latest["state"].episode == e and latest["state"].step == 1,
             10.0, "step 1 after the valid command")
# Valid, from a second publisher: step 1 -> 2.
resend_until(node, lambda: send(1, action=0, pub=intruder), lambda: latest["state"].step == 2,
             10.0, "step 2 after the second publisher's command")
send(0)              # stale now (older than the command applied last)

# The same through a continuous lander: NaN and infinite throttles.
params = AsyncParameterClient(node, "/lander/sim")
params.wait_for_services(timeout_sec=10.0)
f = params.set_parameters([Parameter("continuous", value=True)])
spin_until(node, f.done, 10.0, "set continuous")
state = call(node, reset, Reset.Request(use_seed=True, seed=2)).state
e = state.episode
send(0, throttle=(math.nan, 0.0))
send(0, throttle=(0.0, math.inf))
send(0, throttle=(-math.inf, math.nan))
resend_until(node, lambda: send(0, throttle=(1.0, 0.0)),  # valid
             lambda: latest["state"].episode == e and latest["state"].step == 1, 10.0,
             "a continuous step after the NaN throttles")
spin_until(node, lambda: "status" in latest and latest["status"].rejected_invalid_action >= 5
           and latest["status"].commands_applied >= 3
           and latest["status"].rejected_stale - latest["status"].commands_repeated >= 1,
           10.0, "the status to count everything")
spin_until(node, lambda: any("refused" in m.msg for m in logs), 10.0, "a refusal on /rosout")
s = latest["status"]
report({
    "rosout_warns": sorted({m.name for m in logs if m.level == Log.WARN and "refused" in m.msg}),
    "applied": s.commands_applied,
    # Resent commands (their answer lost) count as stale too; the test sent one stale one.
    "stale": s.rejected_stale - s.commands_repeated,
    "future": s.rejected_future,
    "other_episode": s.rejected_other_episode,
    "invalid_action": s.rejected_invalid_action,
    "publishers": s.command_publishers,
    "last_main_engine": latest["state"].main_engine,
})
rclpy.shutdown()
