"""For launch_scripts/soak.sh: after a soak run, what the graph says about it. Prints one
JSON line: every lander's sim_status counters and the learner's last stats (episodes
dropped). Usage: soak_probe.py LANDERS STATS_FILE (the learner's last LearnerStats, as
written by soak_probe.py --watch STATS_FILE while the run lasts)."""
import json
import sys

import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from lander_msgs.msg import LearnerStats, SimStatus

rclpy.init()
node = Node("soak_probe")
if sys.argv[1] == "--watch":
    # Keeps the newest learner stats in the file until the learner is gone.
    path = sys.argv[2]

    def keep(m):
        with open(path, "w") as f:
            json.dump({"phase": m.phase, "env_steps": m.env_steps, "episodes": m.episodes,
                       "episodes_dropped": m.episodes_dropped}, f)

    node.create_subscription(LearnerStats, "/lander/learner/stats", keep, 10)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass  # the soak script stops it (SIGTERM) once the learner is done
    sys.exit(0)
landers, stats_file = int(sys.argv[1]), sys.argv[2]
got = {}
for i in range(landers):
    node.create_subscription(SimStatus, f"/lander_{i}/sim_status", lambda m, i=i: got.__setitem__(i, m), 10)
while len(got) < landers:
    rclpy.spin_once(node, timeout_sec=0.1)
refused = {k: sum(getattr(m, f"rejected_{k}") for m in got.values())
           for k in ("stale", "future", "other_episode", "invalid_action", "malformed", "not_owner")}
print(json.dumps({
    "steps_total": sum(m.steps_total for m in got.values()),
    "commands_applied": sum(m.commands_applied for m in got.values()),
    "commands_repeated": sum(m.commands_repeated for m in got.values()),
    "refused": refused,
    "learner": json.load(open(stats_file)),
}))
