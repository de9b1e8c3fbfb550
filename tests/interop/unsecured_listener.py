"""An unsecured participant (PyPI's rclpy: Fast DDS without security) on a secured graph:
listens to every lander's state and commands lander 0 until STOP_FILE exists, then reports
what it heard and whom it reached. Usage: unsecured_listener.py READY_FILE STOP_FILE."""
import os
import sys

import rclpy
from rclpy.node import Node
from rclpy.qos import qos_profile_sensor_data
from lander_msgs.msg import LanderState, ThrustCommand

from util import report

ready, stop = sys.argv[1], sys.argv[2]
rclpy.init()
node = Node("eavesdropper")
heard = []
for i in range(2):
    node.create_subscription(LanderState, f"/lander_{i}/state", heard.append, qos_profile_sensor_data)
vandal = node.create_publisher(ThrustCommand, "/lander_0/thrust", qos_profile_sensor_data)
open(ready, "w").close()
reached, step = 0, 0
while not os.path.exists(stop):
    rclpy.spin_once(node, timeout_sec=0.01)
    vandal.publish(ThrustCommand(episode=1, step=step, action=2))
    step += 1
    reached = max(reached, vandal.get_subscription_count())
report({"states": len(heard), "command_readers": reached,
        "state_writers": max(node.count_publishers(f"/lander_{i}/state") for i in range(2))})
rclpy.shutdown()
