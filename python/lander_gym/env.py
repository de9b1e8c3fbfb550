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


def check_render_mode(render_mode):
    if render_mode is not None:
        raise ValueError(
            f"render_mode {render_mode!r} is not offered: watch the sim's markers in RViz or "
            f"Foxglove, or draw episodes with `lander render`"
        )


class LanderEnv(gym.Env):
    """Gymnasium's `LunarLander-v3` over a `lander sim` node in lock-step.

    `reset(seed=...)` goes through the node's reset service, so a seed gives Gymnasium's
    episode for that seed; `reset()` after an episode ended continues with the episode the sim
    started itself (Gymnasium's next unseeded episode). `step()` publishes the command
    answering the last state and waits for the next, resending a lost command. The sim
    truncates episodes at 1000 steps. `gravity`, `enable_wind`, `wind_power` and
    `turbulence_power` set the node's parameters; `continuous` must match the node's."""

    metadata = {"render_modes": [], "render_fps": 50}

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
        self.render_mode = None
        self.continuous = bool(continuous)
        self.observation_space = observation_space()
        self.action_space = action_space(self.continuous)
        options = Options(continuous=self.continuous, timeout=timeout, resend_after=resend_after)
        physics = {"gravity": gravity, "enable_wind": enable_wind, "wind_power": wind_power,
                   "turbulence_power": turbulence_power}
        self._session = Session.open([namespace], sim_node, options, domain_id, physics)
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

    def close(self):
        self._session.close()
        super().close()
