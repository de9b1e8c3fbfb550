"""A faulty expert for DAgger: serves /lander/expert/label (best effort, as the lander's own
label endpoints are) and answers every fourth state it is asked about (counted across
requests: the learner asks about one pipeline group's landers at a time) with a key that was
not asked (its step + 1000), the others with action 0. Runs until killed."""
import rclpy
from lander_msgs.srv import Label
from rclpy.qos import QoSProfile, ReliabilityPolicy


asked = 0


def answer(request, response):
    global asked
    n = len(request.step)
    response.lander = list(request.lander)
    response.episode = list(request.episode)
    response.step = [s + 1000 if (asked + i) % 4 == 0 else s for i, s in enumerate(request.step)]
    asked += n
    response.action = [0] * n
    response.throttle = [0.0] * (2 * n)
    return response


rclpy.init()
node = rclpy.create_node("expert", namespace="/lander")
qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
node.create_service(Label, "/lander/expert/label", answer, qos_profile=qos)
print("ready", flush=True)
rclpy.spin(node)
