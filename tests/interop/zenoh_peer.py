"""A peer of `lander sim` over rmw_zenoh's protocol written with eclipse-zenoh and rclpy's CDR
serializer alone, none of the project's code. As an rmw_zenoh node does, it builds every key
expression from the interface's type hash as rosidl installed it (share/<package>/.../*.json),
not from what the sim announces: it subscribes to /lander/state, calls the reset service, steps the
lander with a command on /lander/thrust, reads, describes and sets a parameter through Zenoh queries, and prints what it decoded, with
the hashes the sim's liveliness tokens name.

Run with a router at tcp/localhost:7447 and `lander sim` (one lander) beside it."""
import json
import os
import struct
import sys
import time

import zenoh
from lander_msgs.msg import LanderState, ThrustCommand
from lander_msgs.srv import Reset
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters
from rclpy.serialization import deserialize_message, serialize_message

DOMAIN = int(os.environ.get("ROS_DOMAIN_ID", "0"))
GID = bytes(range(16))


def fail(why):
    print(f"zenoh_peer: {why}", file=sys.stderr)
    sys.exit(1)


def tokens(session):
    """The graph's entities: rmw_zenoh's liveliness keys, split at '/'."""
    found = []
    for reply in session.liveliness().get(f"@ros2_lv/{DOMAIN}/**", timeout=5.0):
        if reply.ok is not None:
            found.append(str(reply.ok.key_expr).split("/"))
    return found


def rosidl_hash(ros_type):
    """The RIHS01 hash rosidl generated for `package/msg|srv/Name`, as installed."""
    path = os.path.join(sys.prefix, "share", *ros_type.split("/")) + ".json"
    with open(path) as f:
        hashes = json.load(f)["type_hashes"]
    return next(h["hash_string"] for h in hashes if h["type_name"] == ros_type)


def key(name, ros_type):
    """rmw_zenoh's key expression of a topic or service: domain/name/DDS type/hash."""
    package, kind, leaf = ros_type.split("/")
    return f"{DOMAIN}{name}/{package}::{kind}::dds_::{leaf}_/{rosidl_hash(ros_type)}"


def entity(session, kind, name, deadline):
    """(type, hash, node) the token of the entity of `kind` (MP publisher, SS service server)
    named `name` announces; node is the fully qualified name of the node token (NN) of the
    same session and node id, as `ros2 node info` pairs them."""
    mangled = name.replace("/", "%")
    while time.time() < deadline:
        found = tokens(session)
        # @ros2_lv/domain/zid/nid/eid/NN/enclave/ns/node
        nodes = {(p[2], p[3]): p[7].replace("%", "/").rstrip("/") + "/" + p[8]
                 for p in found if len(p) == 9 and p[5] == "NN"}
        for parts in found:
            # @ros2_lv/domain/zid/nid/eid/kind/enclave/ns/node/name/type/hash/qos
            if len(parts) >= 12 and parts[5] == kind and parts[9] == mangled:
                return parts[10], parts[11], nodes.get((parts[2], parts[3]))
        time.sleep(0.2)
    fail(f"no {kind} entity {name} in the graph")


def attachment(seq):
    # rmw_zenoh's: sequence number, source timestamp (i64 LE), then the 16-byte gid with
    # its length (zenoh-ext's serialization of a byte array).
    return struct.pack("<qqB16s", seq, time.time_ns(), 16, GID)


def call(session, key, request, response_type, seq, deadline):
    while time.time() < deadline:
        for reply in session.get(key, payload=serialize_message(request),
                                 attachment=attachment(seq), timeout=2.0):
            if reply.ok is not None:
                return deserialize_message(reply.ok.payload.to_bytes(), response_type)
        time.sleep(0.2)
    fail(f"no answer on {key}")


def open_session(config, deadline):
    """The session, once the router listens: it starts beside this script, and a client's
    open fails at once while nothing answers on the port."""
    while True:
        try:
            return zenoh.open(config)
        except zenoh.ZError as error:
            if time.time() > deadline:
                fail(f"no router: {error}")
            time.sleep(0.2)


def observation(state):
    return [float(getattr(state, f)) for f in
            ("x", "y", "vx", "vy", "angle", "angular_velocity", "leg0_contact", "leg1_contact")]


def main():
    config = zenoh.Config()
    config.insert_json5("mode", '"client"')
    config.insert_json5("connect/endpoints", '["tcp/localhost:7447"]')
    deadline = time.time() + 30
    session = open_session(config, deadline)

    # The graph must hold the sim before a sample can be awaited.
    state_type, announced, publisher_node = entity(session, "MP", "/lander/state", deadline)
    state_key = key("/lander/state", "lander_msgs/msg/LanderState")
    subscriber = session.declare_subscriber(state_key)
    # Lock-step: the sim sends its unanswered state again every 200 ms.
    sample = None
    while sample is None and time.time() < deadline:
        sample = subscriber.try_recv()
        time.sleep(0.05)
    if sample is None:
        fail(f"nothing on {state_key}")
    state = deserialize_message(sample.payload.to_bytes(), LanderState)
    meta = sample.attachment.to_bytes() if sample.attachment is not None else b""

    reset_key = key("/lander/reset", "lander_msgs/srv/Reset")
    _, reset_announced, server_node = entity(session, "SS", "/lander/reset", deadline)
    answer = call(session, reset_key, Reset.Request(use_seed=True, seed=7), Reset.Response, 1,
                  deadline)

    # A command put where an rmw_zenoh publisher puts it steps the lander reset above.
    _, thrust_announced, _ = entity(session, "MS", "/lander/thrust", deadline)
    thrust_key = key("/lander/thrust", "lander_msgs/msg/ThrustCommand")
    command = ThrustCommand(episode=answer.state.episode, step=answer.state.step, action=2)
    # Bytes that are no command first: the sim counts them and flies on.
    session.put(thrust_key, b"\x00\x01\x00\x00\x07", attachment=attachment(0))
    session.put(thrust_key, b"garbage")
    stepped = None
    while stepped is None and time.time() < deadline:
        session.put(thrust_key, serialize_message(command), attachment=attachment(1))
        for _ in range(20):
            sample = subscriber.try_recv()
            if sample is not None:
                s = deserialize_message(sample.payload.to_bytes(), LanderState)
                if s.episode == command.episode and s.step == command.step + 1:
                    stepped = s
                    break
            time.sleep(0.05)
    if stepped is None:
        fail(f"no step after a command on {thrust_key}")

    params = call(session, key("/lander/sim/get_parameters", "rcl_interfaces/srv/GetParameters"),
                  GetParameters.Request(names=["gravity"]), GetParameters.Response, 2, deadline)
    described = call(session, key("/lander/sim/describe_parameters",
                                  "rcl_interfaces/srv/DescribeParameters"),
                     DescribeParameters.Request(names=["gravity"]),
                     DescribeParameters.Response, 3, deadline).descriptors[0]
    too_weak = Parameter(name="gravity", value=ParameterValue(
        type=ParameterType.PARAMETER_DOUBLE, double_value=5.0))
    refused = call(session, key("/lander/sim/set_parameters", "rcl_interfaces/srv/SetParameters"),
                   SetParameters.Request(parameters=[too_weak]), SetParameters.Response, 4,
                   deadline).results[0]

    print("RESULT " + json.dumps({
        "state_key": state_key,
        "state_type": state_type,
        "state_hash": {"announced": announced,
                       "rosidl": rosidl_hash("lander_msgs/msg/LanderState")},
        "reset_hash": {"announced": reset_announced,
                       "rosidl": rosidl_hash("lander_msgs/srv/Reset")},
        "thrust_hash": {"announced": thrust_announced,
                        "rosidl": rosidl_hash("lander_msgs/msg/ThrustCommand")},
        "stepped": {"episode": stepped.episode, "step": stepped.step,
                    "main_engine": stepped.main_engine},
        "nodes": {"state_publisher": publisher_node, "reset_server": server_node},
        "state": {"episode": state.episode, "step": state.step,
                  "observation": observation(state)},
        "attachment_len": len(meta),
        "reset_state": {"episode": answer.state.episode, "step": answer.state.step,
                        "observation": observation(answer.state)},
        "gravity": params.values[0].double_value,
        "gravity_description": described.description,
        "gravity_range": [[r.from_value, r.to_value] for r in described.floating_point_range],
        "set_out_of_range": {"successful": refused.successful, "reason": refused.reason},
    }))
    session.close()


if __name__ == "__main__":
    main()
