"""Asks `lander expert`'s label service for labels with rclpy's default QoS, as a ROS user's
script would. argv: the observations as JSON (a list of 8-value lists)."""
import json
import sys

import rclpy
from lander_msgs.srv import Label

from util import call, report

observations = json.loads(sys.argv[1])
rclpy.init()
node = rclpy.create_node("label_client")
client = node.create_client(Label, "/lander/expert/label")
request = Label.Request()
request.lander = list(range(len(observations)))
request.episode = [7] * len(observations)
request.step = [i * 10 for i in range(len(observations))]
request.observations = [float(v) for obs in observations for v in obs]
# The expert reads requests best effort (a killed client must not stall it): ask again
# after a second without an answer.
response = call(node, client, request, retry_every=1.0)
report(
    {
        "lander": list(response.lander),
        "episode": list(response.episode),
        "step": list(response.step),
        "action": list(response.action),
        "throttle": [float(v) for v in response.throttle],
    }
)
node.destroy_node()
rclpy.shutdown()
