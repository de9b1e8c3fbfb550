"""(j) RViz's view: the sim's MarkerArray on /lander/markers for a seeded episode flown with
the main engine in lock-step, beside the states; reports the body outline of each marker
array whose stamp matches a state, and that state's pose."""
import rclpy
from lander_msgs.msg import LanderState, ThrustCommand
from lander_msgs.srv import Reset
from rclpy.node import Node
from rclpy.qos import QoSProfile
from visualization_msgs.msg import MarkerArray

from util import call, report, resend_until, spin_until

rclpy.init()
node = Node("marker_probe")
states, arrays = {}, []
node.create_subscription(LanderState, "/lander/state", lambda s: states.setdefault((s.stamp.sec, s.stamp.nanosec), s), 100)
node.create_subscription(MarkerArray, "/lander/markers", arrays.append, 100)
commands = node.create_publisher(ThrustCommand, "/lander/thrust", QoSProfile(depth=10))
spin_until(node, lambda: node.count_publishers("/lander/markers") > 0 and commands.get_subscription_count() > 0, 10.0, "the sim's markers and thrust")
first = call(node, node.create_client(Reset, "/lander/reset"), Reset.Request(use_seed=True, seed=7)).state
current = first
for _ in range(30):
    # Main engine, answering each state; markers come at most 30 times a second.
    command = ThrustCommand(episode=current.episode, step=current.step, action=2)
    want = current.step + 1
    resend_until(node, lambda: commands.publish(command),
                 lambda: any(s.episode == first.episode and s.step == want for s in states.values()), 10.0, f"step {want}")
    current = next(s for s in states.values() if s.episode == first.episode and s.step == want)
    rclpy.spin_once(node, timeout_sec=0.04)
spin_until(node, lambda: arrays, 10.0, "a marker array")
matched = []
for a in arrays:
    by_id = {m.id: m for m in a.markers}
    stamp = (a.markers[0].header.stamp.sec, a.markers[0].header.stamp.nanosec)
    s = states.get(stamp)
    if s is None or s.episode != first.episode:
        continue
    matched.append({
        "step": s.step,
        "position": list(s.position),
        "angle": s.angle_rad,
        "main_engine": s.main_engine,
        "frame": a.markers[0].header.frame_id,
        "ns": a.markers[0].ns,
        "outline": [[p.x, p.y] for p in by_id[4].points],
        "flame_action": by_id[7].action,
        "types": {str(m.id): m.type for m in a.markers},
    })
report({"matched": matched, "arrays": len(arrays)})
node.destroy_node()
rclpy.shutdown()
