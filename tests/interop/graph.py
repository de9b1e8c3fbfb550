"""(c) The graph as rclpy tools see it, `ros2 param list/get/set/describe`, and the seed
parameter seeding the next reset."""
import rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.parameter_client import AsyncParameterClient
from lander_msgs.srv import Reset

from util import call, observation, report, spin_until

rclpy.init()
node = Node("graph_probe")
spin_until(
    node,
    lambda: ("sim", "/lander") in node.get_node_names_and_namespaces()
    and any(n == "/lander/reset" for n, _ in node.get_service_names_and_types()),
    10.0,
    "the sim node and its services",
)
params = AsyncParameterClient(node, "/lander/sim")
if not params.wait_for_services(timeout_sec=10.0):
    raise SystemExit("parameter services not available")


def wait(future):
    spin_until(node, future.done, 10.0, "a parameter service answer")
    return future.result()


names = sorted(wait(params.list_parameters()).result.names)
values = wait(params.get_parameters(["gravity", "mode", "continuous", "seed"])).values
set_ok = wait(params.set_parameters([Parameter("gravity", value=-5.0)])).results[0]
set_bad = wait(params.set_parameters([Parameter("gravity", value=3.0)])).results[0]
set_bad_mode = wait(params.set_parameters([Parameter("mode", value="warp")])).results[0]
after = wait(params.get_parameters(["gravity"])).values[0].double_value
# What `ros2 param describe /lander/sim gravity seed mode` prints.
described = {
    d.name: {
        "type": d.type,
        "description": d.description,
        "additional_constraints": d.additional_constraints,
        "floating_point_range": [[r.from_value, r.to_value] for r in d.floating_point_range],
        "integer_range": [[r.from_value, r.to_value, r.step] for r in d.integer_range],
    }
    for d in wait(params.describe_parameters(["gravity", "seed", "mode", "continuous"])).descriptors
}
# `ros2 param set /lander/sim seed 5`, then a reset without a seed (Gymnasium's reset()).
set_seed = wait(params.set_parameters([Parameter("seed", value=5)])).results[0]
seeded = call(node, node.create_client(Reset, "/lander/reset"), Reset.Request(use_seed=False)).state
report({
    "nodes": [list(n) for n in node.get_node_names_and_namespaces()],
    "topics": {n: t for n, t in node.get_topic_names_and_types()},
    "services": {n: t for n, t in node.get_service_names_and_types()},
    "parameters": names,
    "gravity": values[0].double_value,
    "mode": values[1].string_value,
    "continuous": values[2].bool_value,
    "seed": values[3].integer_value,
    "set_ok": set_ok.successful,
    "set_bad": set_bad.successful,
    "set_bad_reason": set_bad.reason,
    "set_bad_mode": set_bad_mode.successful,
    "gravity_after": after,
    "described": described,
    "set_seed": set_seed.successful,
    "seeded_obs": observation(seeded),
})
rclpy.shutdown()
