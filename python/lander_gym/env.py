"""`gymnasium.make("lander/LunarLander-v3")`: one lander of a running `lander sim`, with
Gymnasium's LunarLander-v3 spaces, seeds and episode ends."""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from .link import Options, Session, continuous_action, discrete_action, info, observation

# Gymnasium's LunarLander-v3 observation bounds (the observation is not clipped to them).
_HIGH = np.array([2.5, 2.5, 10.0, 10.0, 2 * math.pi, 10.0, 1.0, 1.0], dtype=np.float32)
_LOW = np.array([-2.5, -2.5, -10.0, -10.0, -2 * math.pi, -10.0, 0.0, 0.0], dtype=np.float32)
# Gymnasium's LunarLander-v3 arguments that are the sim node's parameters of the same names
# (they apply from the next episode on), and reset(options=...) keys.
PHYSICS = ("gravity", "enable_wind", "wind_power", "turbulence_power")


def observation_space() -> spaces.Box:
    return spaces.Box(_LOW, _HIGH, dtype=np.float32)


def action_space(continuous: bool) -> spaces.Space:
    return spaces.Box(-1, 1, (2,), dtype=np.float32) if continuous else spaces.Discrete(4)


def physics_options(options: dict | None) -> dict:
    """The physics parameters a reset's options set; other keys are an error."""
    options = dict(options or {})
    unknown = sorted(set(options) - set(PHYSICS))
    if unknown:
        raise ValueError(f"reset options {unknown} are not known; these are: {list(PHYSICS)}")
    return options


RENDER_MODES = ["rgb_array"]


def check_render_mode(render_mode):
    """Gymnasium's render convention: None or "rgb_array" (gym.make turns "human" into
    "rgb_array" under its HumanRendering wrapper, and "rgb_array_list" into RenderCollection)."""
    if render_mode is not None and render_mode not in RENDER_MODES:
        raise ValueError(
            f"render_mode {render_mode!r} is not offered: use None or 'rgb_array' (Gymnasium's "
            f"600 x 400 picture, from the sim's render service); the sim's markers show in RViz "
            f"or Foxglove, its <ns>/image topic in rqt_image_view"
        )


class LanderEnv(gym.Env):
    """Gymnasium's `LunarLander-v3` over a `lander sim` node in lock-step.

    `reset(seed=...)` goes through the node's reset service, so a seed gives Gymnasium's
    episode for that seed; `reset()` after an episode ended continues with the episode the sim
    started itself (Gymnasium's next unseeded episode). `step()` publishes the command
    answering the last state and waits for the next, resending a lost command. The sim
    truncates episodes at 1000 steps. `gravity`, `enable_wind`, `wind_power` and
    `turbulence_power` set the node's parameters; `continuous` must match the node's.
    `render_mode="rgb_array"`: `render()` returns the sim's picture of the current state.

    The env claims its lander from the sim process at `namespace` (any free one of
    `lander sim --landers N`, or `namespace` itself when it names one, e.g. /lander_3) and
    gives it back on `close()`, so several envs against one sim each fly their own."""

    metadata = {"render_modes": RENDER_MODES, "render_fps": 50}

    def __init__(
        self,
        namespace: str = "/lander",
        continuous: bool = False,
        gravity: float = -10.0,
        enable_wind: bool = False,
        wind_power: float = 15.0,
        turbulence_power: float = 1.5,
        render_mode: str | None = None,
        *,
        sim_node: str = "sim",
        timeout: float = 10.0,
        resend_after: float = 0.05,
        domain_id: int | None = None,
    ):
        check_render_mode(render_mode)
        self.render_mode = render_mode
        self.continuous = bool(continuous)
        self.observation_space = observation_space()
        self.action_space = action_space(self.continuous)
        options = Options(continuous=self.continuous, timeout=timeout, resend_after=resend_after)
        physics = {"gravity": gravity, "enable_wind": enable_wind, "wind_power": wind_power,
                   "turbulence_power": turbulence_power}
        self._session = Session.open(namespace, None, sim_node, options, domain_id, physics)
        self._lander = self._session.landers[0]
        self._started = False
        self._ended = False

    @property
    def episode_id(self) -> int | None:
        """The sim node's id of the current episode (what `LanderState.episode` says)."""
        return None if self._lander.current is None else int(self._lander.current.episode)

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        physics = physics_options(options)
        if physics:
            self._session.set_parameters(physics)
        if seed is None and self._ended and not physics:
            self._session.adopt_auto_resets([0])
        else:
            self._session.reset([0], [seed])
        self._started, self._ended = True, False
        s = self._lander.current
        return observation(s), info(s)

    def step(self, action):
        if not self._started or self._ended:
            raise gym.error.ResetNeeded("call reset() before step(), and again after an episode ends")
        a = continuous_action(action) if self.continuous else discrete_action(action)
        s = self._session.step([0], [a])[0]
        terminated, truncated = bool(s.terminated), bool(s.truncated)
        self._ended = terminated or truncated
        return observation(s), float(s.reward), terminated, truncated, info(s)

    def render(self):
        """The picture of the current state, as Gymnasium's LunarLander-v3 draws it with
        render_mode="rgb_array": (400, 600, 3) uint8 (the frame `lander render` draws)."""
        if self.render_mode is None:
            gym.logger.warn(
                "You are calling render method without specifying any render mode. You can specify "
                'the render_mode at initialization, e.g. gym.make("lander/LunarLander-v3", render_mode="rgb_array")'
            )
            return None
        if not self._started:
            raise gym.error.ResetNeeded("call reset() before render()")
        return self._session.render([0])[0]

    def close(self):
        self._session.close()
        super().close()
