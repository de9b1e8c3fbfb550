"""The Python half of record-video.sh: RecordVideo over lander_gym, one heuristic episode of
seed argv[1], into argv[2]/video; then every frame against argv[2]/render.gif."""
import json
import pathlib
import sys

import gymnasium as gym
import imageio.v3 as iio
import numpy as np
from gymnasium.wrappers import RecordVideo

import lander_gym  # noqa: F401  (registers lander/LunarLander-v3)

seed, folder = int(sys.argv[1]), pathlib.Path(sys.argv[2])
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests" / "interop"))
from util import heuristic  # noqa: E402

env = RecordVideo(gym.make("lander/LunarLander-v3", render_mode="rgb_array"), str(folder / "video"), name_prefix="lander")
frames = []
obs, info = env.reset(seed=seed)
frames.append(env.render())
done = False
while not done:
    obs, reward, terminated, truncated, info = env.step(heuristic(obs))
    frames.append(env.render())
    done = terminated or truncated
env.close()

video = folder / "video" / "lander-episode-0.mp4"
decoded = np.stack(list(iio.imiter(video)))
gif = np.stack([f[..., :3] for f in iio.imiter(folder / "render.gif")])
n = min(len(decoded), len(gif))
print(json.dumps({
    "video": str(video),
    "rgb_array_frames": len(frames),
    "gif_frames": len(gif),
    "video_frames": len(decoded),
    "rgb_array_equal_gif": len(frames) == len(gif) and all(np.array_equal(a, b) for a, b in zip(frames, gif)),
    # H.264 in yuv420p is lossy: the video's frames differ from the GIF's by the codec's error.
    "video_mean_abs_error": round(float(np.abs(decoded[:n].astype(int) - gif[:n].astype(int)).mean()), 3),
    "video_max_frame_mean_abs_error": round(max(float(np.abs(decoded[k].astype(int) - gif[k].astype(int)).mean()) for k in range(n)), 3),
}))
