"""A sim node started with ROS's own arguments (`--ros-args -r __ns:=/moon -r __node:=sim2
-r state:=obs -p gravity:=-9.0 --params-file ...`), found by rclpy under its new names."""
import rclpy
from lander_msgs.msg import LanderState
from rclpy.node import Node
from rclpy.parameter_client import AsyncParameterClient

from util import report, spin_until

rclpy.init()
node = Node("remap_probe")
spin_until(
    node,
    lambda: ("sim2", "/moon") in node.get_node_names_and_namespaces()
    and "/moon/obs" in dict(node.get_topic_names_and_types()),
    10.0,
    "the remapped sim node and its state topic",
)
states = []
node.create_subscription(LanderState, "/moon/obs", states.append, 10)
spin_until(node, lambda: states, 10.0, "a state on /moon/obs")
params = AsyncParameterClient(node, "/moon/sim2")
if not params.wait_for_services(timeout_sec=10.0):
    raise SystemExit("parameter services of /moon/sim2 not available")
future = params.get_parameters(["gravity", "enable_wind", "seed"])
spin_until(node, future.done, 10.0, "the parameters")
gravity, wind, seed = future.result().values
report({
    "nodes": [list(n) for n in node.get_node_names_and_namespaces()],
    "topics": {n: t for n, t in node.get_topic_names_and_types()},
    "gravity": gravity.double_value,
    "enable_wind": wind.bool_value,
    "seed": seed.integer_value,
    "state_episode": states[0].episode,
})
node.destroy_node()
rclpy.shutdown()
