"""The sim node with N landers and the learner, started by `ros2 launch`:

    ros2 launch launch_scripts/lander.launch.py landers:=16 continuous:=false \
        enable_wind:=false seed:=0 total_steps:=800000

Both run the `lander` binary that `launch_scripts/setup.sh` and `cargo build --release` build
in this checkout, as launch_ros Nodes: launch_ros passes the node names, namespaces and
parameters through `--ros-args`, which `lander` maps onto its flags (README, "ROS
arguments"). The learner trains, then serves its best greedy policy until stopped.

Secured (SROS2): each node runs in its enclave (`sim_enclave`, `learner_enclave`), which
counts when the environment of `ros2 launch` turns security on:

    ROS_SECURITY_ENABLE=true ROS_SECURITY_STRATEGY=Enforce ROS_SECURITY_KEYSTORE=$PWD/ks \
        ros2 launch launch_scripts/lander.launch.py

Over Zenoh (RMW_IMPLEMENTATION=rmw_zenoh_cpp in the environment of `ros2 launch`) it starts a
`lander router` first, the part `ros2 run rmw_zenoh_cpp rmw_zenohd` plays for rmw_zenoh's
nodes (one already running on port 7447 serves as well: the second one exits).
"""
import os

from launch import LaunchDescription
from launch.actions import DeclareLaunchArgument, ExecuteProcess
from launch.substitutions import LaunchConfiguration
from launch_ros.actions import Node

LANDER = os.path.realpath(
    os.path.join(os.path.dirname(os.path.abspath(__file__)), os.pardir, "target", "release", "lander")
)

ARGUMENTS = [
    ("landers", "16", "landers in the sim process, all driven by the learner"),
    ("continuous", "false", "two continuous throttles instead of four discrete actions"),
    ("enable_wind", "false", "wind and turbulence, as Gymnasium's enable_wind"),
    ("seed", "0", "seed of the first episode and of the learner's weights"),
    ("total_steps", "800000", "environment steps the learner learns from"),
    ("sim_enclave", "/lander/sim", "the sim's SROS2 enclave (with ROS_SECURITY_ENABLE=true)"),
    ("learner_enclave", "/lander/learner", "the learner's SROS2 enclave (with ROS_SECURITY_ENABLE=true)"),
]


def generate_launch_description():
    arg = LaunchConfiguration
    router = []
    if os.environ.get("RMW_IMPLEMENTATION") == "rmw_zenoh_cpp":
        router.append(ExecuteProcess(cmd=[LANDER, "router"], output="screen"))
    sim = Node(
        executable=LANDER,
        name="sim",
        namespace="lander",
        arguments=["sim", "--landers", arg("landers")],
        parameters=[{"continuous": arg("continuous"), "enable_wind": arg("enable_wind"), "seed": arg("seed")}],
        ros_arguments=["--enclave", arg("sim_enclave")],
        output="screen",
    )
    learner = Node(
        executable=LANDER,
        name="learner",
        namespace="lander",
        arguments=["learn", "--landers", arg("landers")],
        parameters=[{"continuous": arg("continuous"), "seed": arg("seed"), "total_steps": arg("total_steps")}],
        ros_arguments=["--enclave", arg("learner_enclave")],
        output="screen",
    )
    declared = [DeclareLaunchArgument(name, default_value=value, description=text) for name, value, text in ARGUMENTS]
    return LaunchDescription(declared + router + [sim, learner])
