"""Stable-Baselines3's `VecEnv` over a sim process's batch endpoint: `LanderVecEnv(16)` flies
the 16 landers of `lander sim --landers 16` with one ThrustCommands message and one
LanderStates message per vector step, in one rclpy context. Importing this module imports
SB3; the rest of lander_gym does not need it.

    from stable_baselines3 import PPO
    from lander_gym.sb3 import LanderVecEnv
    model = PPO("MlpPolicy", LanderVecEnv(16)).learn(200_000)
"""
from __future__ import annotations

import numpy as np
from stable_baselines3.common.vec_env import VecEnv

from .batch import BatchLanders
from .env import action_space, check_render_mode, observation_space


class LanderVecEnv(VecEnv):
    """SB3's vector env of `num_envs` landers (`NAMESPACE_0` ..), claimed from the sim
    process at `namespace` and stepped through its batch endpoint, with SB3's same-step
    autoreset: a lander whose episode ended reports `done`, its last observation in
    `info["terminal_observation"]` and `info["TimeLimit.truncated"]`, and the first
    observation of its next episode. `seed(s)` gives lander i Gymnasium's episode for
    seed s + i at the next `reset()`."""

    def __init__(self, num_envs: int, namespace: str = "/lander", continuous: bool = False,
                 render_mode: str | None = None, **link):
        check_render_mode(render_mode)
        self._render_mode = render_mode
        self.continuous = bool(continuous)
        self.namespace = namespace
        self.landers = BatchLanders(num_envs, namespace, continuous, **link)
        self._actions = None
        # The base class asks get_attr("render_mode"), which reads these.
        self.observation_space = observation_space()
        self.action_space = action_space(self.continuous)
        super().__init__(num_envs, self.observation_space, self.action_space)

    def reset(self):
        obs = self.landers.reset(self._seeds)
        self.reset_infos = self.landers.infos()
        self._reset_seeds()
        self._reset_options()
        return obs

    def step_async(self, actions: np.ndarray) -> None:
        self._actions = actions

    def step_wait(self):
        actions, self._actions = self._actions, None
        return self.landers.step(actions)

    def close(self) -> None:
        self.landers.close()

    def get_images(self):
        if self.render_mode != "rgb_array":
            return [None] * self.num_envs
        return self.landers.render()

    # What SB3 asks of its sub-envs: one set of attributes, the same for every lander.
    def _attributes(self) -> dict:
        return {
            "render_mode": self._render_mode,
            "observation_space": self.observation_space,
            "action_space": self.action_space,
            "continuous": self.continuous,
            "metadata": {"render_modes": ["rgb_array"], "render_fps": 50},
            "spec": None,
        }

    def _indices(self, indices) -> list[int]:
        if indices is None:
            return list(range(self.num_envs))
        if isinstance(indices, (int, np.integer)):
            return [int(indices)]
        return list(indices)

    def get_attr(self, attr_name: str, indices=None) -> list:
        attributes = self._attributes()
        if attr_name not in attributes:
            raise AttributeError(f"the landers have no attribute {attr_name!r}; they have {sorted(attributes)}")
        return [attributes[attr_name] for _ in self._indices(indices)]

    def set_attr(self, attr_name: str, value, indices=None) -> None:
        raise AttributeError(f"the landers' {attr_name!r} cannot be set: make a new LanderVecEnv")

    def env_method(self, method_name: str, *method_args, indices=None, **method_kwargs) -> list:
        if method_name == "render":
            frames = self.landers.render()
            return [frames[i] for i in self._indices(indices)]
        if method_name == "get_wrapper_attr":
            return self.get_attr(*method_args, indices=indices)
        raise AttributeError(f"the landers have no method {method_name!r}")

    def env_is_wrapped(self, wrapper_class, indices=None) -> list[bool]:
        return [False for _ in self._indices(indices)]
