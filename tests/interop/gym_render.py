"""render_mode="rgb_array" over the topics: the frame of every state of one seeded episode
(flown by Gymnasium's heuristic), of the first state of the next (unseeded) episode, and the
vector env's frames after a seeded reset; and the picture on the camera topic. The frames go raw (uint8, 400 x 600 x 3 each, in
that order) to the file argv[1], for the Rust side to compare with the core's pictures."""
import sys
import time

import gymnasium as gym
import numpy as np

import lander_gym  # noqa: F401  (registers lander/LunarLander-v3)
from util import heuristic, report

LANDER = np.array([128, 102, 230], dtype=np.uint8)


def lander_offset(frame, position):
    """Pixels between the centroid of the lander's purple and where the state puts its body."""
    ys, xs = np.nonzero(np.all(frame == LANDER, axis=2))
    return float(np.hypot(xs.mean() + 0.5 - position[0] * 30.0, ys.mean() + 0.5 - (400 - position[1] * 30.0)))


env = gym.make("lander/LunarLander-v3", namespace="/r", render_mode="rgb_array")
obs, info = env.reset(seed=3)
frames, actions, offsets = [env.render()], [], [lander_offset(env.render(), info["position"])]
started = time.monotonic()
while True:
    a = heuristic(obs)
    obs, reward, terminated, truncated, info = env.step(a)
    actions.append(a)
    frames.append(env.render())
    offsets.append(lander_offset(frames[-1], info["position"]))
    if terminated or truncated:
        break
seconds_per_frame = (time.monotonic() - started) / len(actions)
outcome = info["outcome"]
env.reset()
frames.append(env.render())
shapes = sorted({(f.shape, str(f.dtype)) for f in frames})
env.close()

# The camera topic, as rqt_image_view's compressed transport reads it: the same picture.
import io  # noqa: E402

import PIL.Image  # noqa: E402
import rclpy  # noqa: E402
from sensor_msgs.msg import CompressedImage  # noqa: E402

from util import spin_until  # noqa: E402

rclpy.init()
viewer = rclpy.create_node("viewer")
seen = []
viewer.create_subscription(CompressedImage, "/r/image/compressed", seen.append, 10)
spin_until(viewer, lambda: seen, 10.0, "an image on /r/image/compressed")
with PIL.Image.open(io.BytesIO(bytes(seen[0].data))) as picture:
    topic_frame = np.asarray(picture.convert("RGB"))
topic = {"format": seen[0].format, "bytes": len(seen[0].data),
         "equals_last_render": bool(np.array_equal(topic_frame, frames[-1]))}
viewer.destroy_node()
rclpy.shutdown()

vec = gym.make_vec("lander/LunarLander-v3", num_envs=2, namespace="/v", render_mode="rgb_array")
vec.reset(seed=10)
vector_frames = vec.render()
vec.close()
frames.extend(vector_frames)

np.stack(frames).tofile(sys.argv[1])
report({
    "actions": actions,
    "outcome": outcome,
    "frames": len(frames),
    "shapes": [[list(s), d] for s, d in shapes],
    "vector_frames": len(vector_frames),
    "topic": topic,
    "max_lander_offset_px": max(offsets),
    "seconds_per_step_and_frame": seconds_per_frame,
})
