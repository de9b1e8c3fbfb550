"""`gymnasium.make_vec("lander/LunarLander-v3", num_envs=N)`: the N landers of
`lander sim --landers N`, stepped with one call, autoreset as Gymnasium 1.x does it."""
from __future__ import annotations

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .env import RENDER_MODES, action_space, check_render_mode, observation_space, physics_options
from .link import Options, Session, continuous_action, discrete_action, info, lander_namespaces, observation


class LanderVectorEnv(VectorEnv):
    """N landers of one or more sim nodes as a Gymnasium `VectorEnv`, in lock-step.

    The landers are `NAMESPACE_0` .. `NAMESPACE_{N-1}` (what `lander sim --landers N` hosts;
    `NAMESPACE` itself for N = 1). `reset(seed=S)` gives lander i Gymnasium's episode for seed
    S + i. Autoreset is next-step (Gymnasium's default): the step after a sub-env's episode
    ended returns the first observation of its next episode with reward 0, and its action is
    not flown; that episode is the one the sim started itself (the unseeded next episode)."""

    metadata = {"render_modes": RENDER_MODES, "render_fps": 50, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(
        self,
        num_envs: int,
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
        namespaces = lander_namespaces(namespace, num_envs)
        self.num_envs = num_envs
        self.render_mode = render_mode
        self.continuous = bool(continuous)
        self.single_observation_space = observation_space()
        self.single_action_space = action_space(self.continuous)
        self.observation_space = batch_space(self.single_observation_space, num_envs)
        self.action_space = batch_space(self.single_action_space, num_envs)
        options = Options(continuous=self.continuous, timeout=timeout, resend_after=resend_after)
        physics = {"gravity": gravity, "enable_wind": enable_wind, "wind_power": wind_power,
                   "turbulence_power": turbulence_power}
        self._session = Session.open(namespace, len(namespaces), sim_node, options, domain_id, physics)
        self._started = False
        self._autoreset = np.zeros(num_envs, dtype=bool)

    @property
    def episode_ids(self) -> list[int | None]:
        """The sim nodes' ids of the landers' current episodes."""
        return [None if l.current is None else int(l.current.episode) for l in self._session.landers]

    def reset(self, *, seed: int | list[int | None] | None = None, options: dict | None = None):
        one_seed = isinstance(seed, (int, np.integer))
        super().reset(seed=int(seed) if one_seed else None)
        if seed is None:
            seeds = [None] * self.num_envs
        elif one_seed:
            seeds = [int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"{len(seeds)} seeds for {self.num_envs} envs")
        physics = physics_options(options)
        if physics:
            self._session.set_parameters(physics)
        everyone = list(range(self.num_envs))
        self._session.reset(everyone, seeds)
        self._started = True
        self._autoreset[:] = False
        return self._gather(everyone)

    def step(self, actions):
        if not self._started:
            raise RuntimeError("call reset() before step()")
        actions = np.asarray(actions)
        if len(actions) != self.num_envs:
            raise ValueError(f"{len(actions)} actions for {self.num_envs} envs")
        flying = [i for i in range(self.num_envs) if not self._autoreset[i]]
        starting = [i for i in range(self.num_envs) if self._autoreset[i]]
        checked = []
        for i in flying:
            try:
                checked.append(continuous_action(actions[i]) if self.continuous else discrete_action(actions[i]))
            except ValueError as e:
                raise ValueError(f"env {i}: {e}") from None
        self._session.step(flying, checked)
        self._session.adopt_auto_resets(starting)
        observations, infos = self._gather(range(self.num_envs))
        rewards = np.zeros(self.num_envs, dtype=np.float64)
        terminations = np.zeros(self.num_envs, dtype=bool)
        truncations = np.zeros(self.num_envs, dtype=bool)
        for i in flying:
            s = self._session.landers[i].current
            rewards[i], terminations[i], truncations[i] = s.reward, s.terminated, s.truncated
        self._autoreset = terminations | truncations
        return observations, rewards, terminations, truncations, infos

    def render(self):
        """Every sub-env's picture of its current state (as SyncVectorEnv's render gives)."""
        if self.render_mode is None:
            return None
        if not self._started:
            raise RuntimeError("call reset() before render()")
        return tuple(self._session.render(list(range(self.num_envs))))

    def _gather(self, which):
        landers = self._session.landers
        observations = np.stack([observation(landers[i].current) for i in which])
        infos: dict = {}
        for i in which:
            infos = self._add_info(infos, info(landers[i].current), i)
        return observations, infos

    def close_extras(self, **kwargs):
        self._session.close()
