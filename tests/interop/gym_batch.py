"""The SB3-free core of lander_gym.sb3 (lander_gym.batch.BatchLanders) over the batch endpoint
of `lander sim --landers 3`: seeded resets, SB3's same-step autoreset with
`terminal_observation` and `TimeLimit.truncated`, frames; and a bad action refused."""
import time

import numpy as np

from lander_gym.batch import BatchLanders
from util import report

started = time.monotonic()
landers = BatchLanders(3, "/lander")
made_seconds = time.monotonic() - started
obs = landers.reset([10, 11, 12])
steps = [{"obs": obs.tolist()}]
ended = np.zeros(3, dtype=int)
# No-ops: every lander falls and crashes within ~100 steps; fly until each has ended twice.
while ended.min() < 2:
    obs, rewards, dones, infos = landers.step(np.zeros(3, dtype=np.int64))
    ended += dones
    steps.append({
        "obs": obs.tolist(), "rewards": rewards.tolist(), "dones": dones.tolist(),
        "terminal": [i["terminal_observation"].tolist() if "terminal_observation" in i else None for i in infos],
        "truncated": [i.get("TimeLimit.truncated") for i in infos],
    })
frames = landers.render()
try:
    landers.step([0, 7, 0])
    bad_action = None
except ValueError as e:
    bad_action = str(e)
landers.close()
report({"steps": steps, "made_seconds": made_seconds, "bad_action": bad_action,
        "frames": [[list(f.shape), str(f.dtype)] for f in frames]})
